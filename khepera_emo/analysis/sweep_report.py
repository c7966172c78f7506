"""The report of a sweep (issue 13): for each setting the paper's three verdicts, each from the 95 % CI of a
difference against a stated margin with its p-value, the setting's food budget, and a figure of each statistic
against each swept value.

The verdicts are `claims.claim_verdicts` (their definitions are in `khepera_emo/analysis/claims.py`); an unfinished
setting is judged on the periods every one of its trials has closed.
"""

from __future__ import annotations

import json
import math
import pathlib
import warnings

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from khepera_emo.analysis.claims import LEARN_PARTS, claim_verdicts, p_text
from khepera_emo.run_setup import Setup
from khepera_emo.runs import sweep as sweep_lib
from khepera_emo.runs.periods import STATISTICS


def sweep_table(directory: str | pathlib.Path) -> pd.DataFrame:
    """One row per setting of a (finished or unfinished) sweep: name, overrides, verdicts, budget, means."""
    from khepera_emo.runs.experiment import load_periods
    from khepera_emo.runs.packs import packed_periods

    directory = pathlib.Path(directory)
    sweep, manifest = sweep_lib.read_sweep_dir(directory)
    in_packs = packed_periods(directory)  # an unfinished packed sweep's periods so far
    budgets_path = directory / "budgets.json"
    budgets = json.loads(budgets_path.read_text()) if budgets_path.exists() else {}
    rows = []
    for setting, entry in zip(sweep.settings, manifest["settings"], strict=True):
        row: dict = {"setting": setting.name, "key": setting.key, "value": json.dumps(setting.value)}
        row["overrides"] = ", ".join(f"{k}={json.dumps(v)}" for k, v in setting.overrides if k != setting.key) or ""
        try:
            periods = load_periods(directory / entry["dir"], in_packs.get(entry["dir"], []))
        except FileNotFoundError:
            row["state"] = "not started"
            rows.append(row)
            continue
        run_manifest = json.loads((directory / entry["dir"] / "manifest.json").read_text())
        row["state"] = run_manifest["state"]
        row["periods"] = int(periods.groupby(["controller", "trial"]).period.max().min())
        periods = periods[periods.period <= row["periods"]]  # the periods every trial has closed
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", category=RuntimeWarning)  # a mean of no values (a missing group)
            row.update(claim_verdicts(periods, sweep.margins))
        budget = budgets.get(setting.name, {})
        row.update(
            {name: budget.get(name, math.nan) for name in ("y_bar", "u_bar", "one_lamp_short", "three_lamps_over")}
        )
        rows.append(row)
    return pd.DataFrame(rows)


def _cell(value: float, digits: int = 2) -> str:
    return "—" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def sweep_markdown(table: pd.DataFrame, sweep: sweep_lib.Sweep, command: str) -> str:
    """The sweep's table as Markdown, with how to read it."""
    scale = sweep.experiment
    lines = [
        f"# Sweep: {len(table)} settings, each {len(scale.controllers)} controllers × {scale.trials} trials × "
        f"{scale.steps:,} steps (periods of {scale.period:,})",
        "",
        f"Reproduce: `{command}`",
        "",
        "Verdicts from each trial's last-half means; each holds when every one-sided test has p < 0.025, i.e. the",
        "95 % CI of each difference is on the claimed side (see `khepera_emo/analysis/claims.py`): **event** —",
        f"event triggering fewer triggers and energy not lower by more than {sweep.margins.energy} (ratio of the",
        "triggering rates [its 95 % CI; the paper's ≈ 6], Δ = event − interval, 95 % CI); **collisions** — the",
        "emotional controller fewer than each other paper controller (Δ = emotional − the closest, CI); **learn** —",
        "every paper controller better in the last half than at the start and than random, in energy and in",
        "collisions (each part's p in brackets: the largest over the paper",
        "controllers; the start is each trial's first tenth of periods, which holds the robot's full charge at the",
        "beginning). Budget: ȳ, ū and SPEC §2's margins (one lamp short of feeding a robot standing by it; three",
        "lamps over a moving robot's spend). **feeds** (the learning issue's criterion, with `emotional` and",
        f"`random`): the emotional controller's energy more than {sweep.margins.feeds_energy} above random's and its",
        f"deaths below {sweep.margins.feeds_deaths} of random's, each Welch p < 0.01 (Δ energy, deaths × random's).",
        "",
        "| setting | periods | event: ratio, Δ energy ± CI, p | collisions: Δ % ± CI, p | learn: p "
        "| feeds: Δ energy ± CI, deaths ×, p | ȳ | ū | one lamp short | three lamps over |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in table.to_dict("records"):
        if row.get("state") == "not started":
            lines.append(f"| {row['setting']} | not started | | | | | | | | |")
            continue
        event = (
            f"{row['event']}: {_cell(row['event_ratio'], 1)}× [{_cell(row.get('event_ratio_low', math.nan), 1)}–"
            f"{_cell(row.get('event_ratio_high', math.nan), 1)}], {_cell(row['event_energy_diff'], 3)} ± "
            f"{_cell(row['event_energy_ci'], 3)}, {p_text(row['event_p'])}"
        )
        collisions = (
            f"{row['collisions']}: {_cell(row['collisions_diff'])} ± {_cell(row['collisions_ci'])}, "
            f"{p_text(row['collisions_p'])}"
        )
        learn = f"{row['learn']}, {p_text(row['learn_p'])}"
        if row["learn"] != "needs random":
            learn += " ({})".format(
                ", ".join(f"{label} {p_text(row[f'learn_{part}_p'])}" for part, label in LEARN_PARTS.items())
            )
        budget = [_cell(row.get("y_bar", math.nan), 3), _cell(row.get("u_bar", math.nan), 3)]
        budget += [_cell(row.get("one_lamp_short", math.nan)), _cell(row.get("three_lamps_over", math.nan))]
        periods = f"{int(row['periods'])}" + ("" if row["state"] == "finished" else f" ({row['state']})")
        feeds = row.get("feeds", "")
        if feeds and "needs" not in feeds:
            feeds = (
                f"{feeds}: {_cell(row['feeds_energy_diff'], 3)} ± {_cell(row['feeds_energy_ci'], 3)}, "
                f"{_cell(row['feeds_deaths_ratio'])}×, {p_text(row['feeds_p'])}"
            )
        lines.append(
            f"| {row['setting']} | {periods} | {event} | {collisions} | {learn} | {feeds} | {' | '.join(budget)} |"
        )
    return "\n".join(lines)


def _base_value(sweep: sweep_lib.Sweep, key: str):
    """The baseline's value of a varied key (an element key reads its element)."""
    field_key = key.split("[")[0]
    section, field = field_key.split(".")
    baseline = sweep_lib.setting_config(sweep, sweep.settings[0])
    value = getattr(getattr(Setup.resolve(baseline.overrides, baseline.learner, baseline.world), section), field)
    for index in [int(i) for i in key[len(field_key) :].strip("[]").split("][") if i]:
        value = value[index]
    return value


def sweep_figure(table: pd.DataFrame, sweep: sweep_lib.Sweep, path: pathlib.Path) -> None:
    """Each statistic (rows) against each swept key's values (columns), one line per controller, the baseline
    included at its value; explicit settings are a last column of their own."""
    keys = list(dict.fromkeys(k for k in table.key.fillna("") if k))
    explicit = table[(table.key.fillna("") == "") & (table.setting != "baseline")]
    columns = keys + (["settings"] if len(explicit) else [])
    if not columns:
        columns = ["settings"]
    controllers = [c for c in sweep.experiment.controllers]
    figure = Figure(figsize=(3.2 * len(columns), 2.2 * len(STATISTICS)), layout="constrained")
    axes = figure.subplots(len(STATISTICS), len(columns), squeeze=False)
    baseline = table[table.setting == "baseline"]
    for col, key in enumerate(columns):
        if key == "settings":
            rows = pd.concat([baseline, explicit])
            xs, labels = list(range(len(rows))), list(rows.setting)
        else:
            rows = pd.concat([baseline, table[table.key == key]])  # the baseline only when it has periods
            pairs = zip(rows.setting, rows.value, strict=True)
            values = [_base_value(sweep, key) if name == "baseline" else json.loads(v) for name, v in pairs]
            numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
            xs = values if numeric else list(range(len(values)))
            labels = None if numeric else [str(v) for v in values]
            order = np.argsort(xs, kind="stable")
            rows, xs = rows.iloc[order], [xs[i] for i in order]
            labels = None if labels is None else [labels[i] for i in order]
        for r, statistic in enumerate(STATISTICS):
            ax = axes[r, col]
            for controller in controllers:
                column = f"{controller}/{statistic}"
                if column in rows:
                    ax.plot(xs, rows[column].to_numpy(dtype=float), marker="o", label=controller)
            if labels is not None:
                ax.set_xticks(xs, labels, rotation=30, fontsize=7)
            else:  # ticks at the swept values, written short: 7.5e-05, not 0.000075 running into its neighbour
                ax.set_xticks(xs, [f"{x:g}" for x in xs], fontsize=7)
            if r == len(STATISTICS) - 1:
                ax.set_xlabel(key, fontsize=8)
            if col == 0:
                ax.set_ylabel(statistic, fontsize=8)
    axes[0, 0].legend(fontsize=6)
    figure.savefig(path, dpi=110)


def write_sweep_report(directory: str | pathlib.Path) -> str:
    """Writes sweep.md, sweep.csv and sweep.png into a sweep directory; returns the Markdown."""
    directory = pathlib.Path(directory)
    sweep, manifest = sweep_lib.read_sweep_dir(directory)
    table = sweep_table(directory)
    table.to_csv(directory / "sweep.csv", index=False)
    command = manifest.get("command", f"khepera-emo sweep SWEEP.toml --out {directory}")
    text = sweep_markdown(table, sweep, command)
    (directory / "sweep.md").write_text(text + "\n")
    if "periods" in table and table["periods"].notna().any():
        sweep_figure(table[table.state != "not started"], sweep, directory / "sweep.png")
    return text
