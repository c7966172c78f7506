"""The report of a sweep (issue 13): for each setting the paper's three verdicts, each from the 95 % CI of a
difference against a stated margin with its p-value, the setting's food budget, and a figure of each statistic
against each swept value.

The verdicts, from each trial's last-half means (`report.last_half`) — "start" is each trial's first tenth of
its periods (at least one):
    event: event triggering cuts controller iterations without loss — the paper's event-triggered controllers
        trigger less often than its interval-triggered ones (Welch, one-sided) and their energy is not lower by
        more than the margin (non-inferiority: the CI's lower end ≥ −margin; Welch, one-sided, shifted).
        The ratio of the triggering rates is reported beside it (paper: ≈ 6).
    collisions: the emotional controller has the fewest collisions — fewer than each other paper controller
        (Welch, one-sided, each; the largest p counts).
    learn: all learn — every paper controller's energy is higher and its collisions lower in the last half than
        at the start (paired over trials) and than the random coordinator's in the last half (Welch); needs the
        `random` controller in the sweep. Its four parts (energy or collisions, against the start or against
        random) are reported apart, as `learn_<part>_p`.
A verdict holds when its p-value (the largest of its one-sided tests) is < 0.025 — each difference's 95 % CI then
lies on the claimed side — and is "undecided" when a test has too few trials to say (NaN). Beside the pooled event
test, `event_pair_*` compares the two controllers that differ only in triggering (emotional − nonemotional-
triggering energy), for a reader who wants triggering alone. An unfinished setting is judged on the periods
every one of its trials has closed.
"""

from __future__ import annotations

import json
import math
import pathlib
import warnings

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from scipy import stats

from khepera_emo import sweep as sweep_lib
from khepera_emo.config import CONTROLLERS, section_configs
from khepera_emo.report import STATISTICS, last_half

LEVEL = 0.95
# Each claim is one-sided; at 0.025 a test passes exactly when the two-sided 95 % CI of its difference excludes
# the claimed side (beyond the margin, for non-inferiority), so the p-values and the CIs in the table agree.
ALPHA = 0.025


def _welch(a: np.ndarray, b: np.ndarray, shift: float = 0.0) -> tuple[float, float, float]:
    """mean(a) − mean(b), the half-width of its Welch CI, and the one-sided p of H0: a − b ≤ −shift."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    difference = float(a.mean() - b.mean()) if len(a) and len(b) else math.nan
    if len(a) < 2 or len(b) < 2:
        return difference, math.nan, math.nan
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    se = math.sqrt(va + vb)
    if se == 0:
        return difference, 0.0, 0.0 if difference + shift > 0 else 1.0
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    half = float(stats.t.ppf(0.5 + LEVEL / 2, df) * se)
    p = float(stats.t.sf((difference + shift) / se, df))
    return difference, half, p


def _paired(after: np.ndarray, before: np.ndarray) -> tuple[float, float, float]:
    """mean(after − before) over trials, its CI half-width, and the one-sided p of H0: after − before ≤ 0."""
    differences = np.asarray(after, dtype=float) - np.asarray(before, dtype=float)
    mean = float(differences.mean()) if len(differences) else math.nan
    if len(differences) < 2:
        return mean, math.nan, math.nan
    sd = differences.std(ddof=1)
    if sd == 0:
        return mean, 0.0, 0.0 if mean > 0 else 1.0
    se = sd / math.sqrt(len(differences))
    half = float(stats.t.ppf(0.5 + LEVEL / 2, len(differences) - 1) * se)
    return mean, half, float(stats.t.sf(mean / se, len(differences) - 1))


def _start(periods: pd.DataFrame) -> pd.DataFrame:
    """Each trial's mean of every statistic over the first tenth of its periods (at least one)."""
    n_periods = int(periods["period"].max())
    first = periods[periods["period"] <= max(1, n_periods // 10)]
    return first.groupby(["controller", "trial"], sort=False)[list(STATISTICS)].mean().reset_index()


# The parts of the learn verdict, (statistic)_(against what): the trial's own start, or the random coordinator;
# each with the label the Markdown table gives it.
LEARN_PARTS = {
    "energy_start": "energy vs start",
    "energy_random": "vs random",
    "collisions_start": "collisions vs start",
    "collisions_random": "vs random",
}


def _largest(ps: list[float]) -> float:
    """The largest of some p-values: NaN when there are none or one is NaN (a test could not be made)."""
    return math.nan if not ps or any(math.isnan(p) for p in ps) else max(ps)


def _verdict(p: float) -> str:
    if math.isnan(p):
        return "undecided"
    return "holds" if p < ALPHA else "does not hold"


def setting_verdicts(periods: pd.DataFrame, margins: sweep_lib.Margins) -> dict[str, float | str]:
    """The three verdicts of one setting's periods (see the module's docstring), as one table row."""
    late = last_half(periods)
    paper = [c for c in late.controller.unique() if c in CONTROLLERS and CONTROLLERS[c].paper]
    of = {c: late[late.controller == c] for c in late.controller.unique()}
    row: dict[str, float | str] = {}

    event = pd.concat([of[c] for c in paper if CONTROLLERS[c].triggering == "event"] or [late.iloc[:0]])
    interval = pd.concat([of[c] for c in paper if CONTROLLERS[c].triggering == "interval"] or [late.iloc[:0]])
    fewer = _welch(interval.events_pct, event.events_pct)[2]
    energy, energy_ci, no_loss = _welch(event.energy, interval.energy, shift=margins.energy)
    row["event_ratio"] = float(interval.events_pct.mean() / event.events_pct.mean()) if len(event) else math.nan
    row["event_energy_diff"], row["event_energy_ci"] = energy, energy_ci
    row["event_p"] = max(fewer, no_loss) if not (math.isnan(fewer) or math.isnan(no_loss)) else math.nan
    row["event"] = _verdict(row["event_p"])
    if "emotional" in of and "nonemotional-triggering" in of:
        pair = _welch(of["emotional"].energy, of["nonemotional-triggering"].energy, shift=margins.energy)
        row["event_pair_energy_diff"], row["event_pair_energy_ci"], row["event_pair_p"] = pair

    others = [c for c in paper if c != "emotional"]
    tests = [_welch(of[c].collisions_pct, of["emotional"].collisions_pct) for c in others if "emotional" in of]
    if tests:
        worst = max(tests, key=lambda t: (math.isnan(t[2]), t[2]))
        row["collisions_diff"], row["collisions_ci"] = -worst[0], worst[1]  # emotional − the closest other
        ps = [t[2] for t in tests]
        row["collisions_p"] = math.nan if any(math.isnan(p) for p in ps) else max(ps)
    else:
        row["collisions_diff"] = row["collisions_ci"] = row["collisions_p"] = math.nan
    row["collisions"] = _verdict(row["collisions_p"])

    # The learn verdict's four parts, each the largest p over the paper controllers, reported apart so that a
    # reader sees which part fails: energy or collisions, against the start or against random.
    start = _start(periods).set_index(["controller", "trial"])
    parts: dict[str, list[float]] = {part: [] for part in LEARN_PARTS}
    if "random" in of:
        random = of["random"]
        for c in paper:
            trials = of[c].set_index(["controller", "trial"])
            before = start.loc[trials.index]
            parts["energy_start"].append(_paired(trials.energy, before.energy)[2])
            parts["energy_random"].append(_welch(of[c].energy, random.energy)[2])
            parts["collisions_start"].append(_paired(before.collisions_pct, trials.collisions_pct)[2])
            parts["collisions_random"].append(_welch(random.collisions_pct, of[c].collisions_pct)[2])
    for part, ps in parts.items():
        row[f"learn_{part}_p"] = _largest(ps)
    row["learn_p"] = _largest([row[f"learn_{part}_p"] for part in LEARN_PARTS])
    row["learn"] = _verdict(row["learn_p"]) if "random" in of else "needs random"
    for statistic in STATISTICS:
        for c in of:
            row[f"{c}/{statistic}"] = float(of[c][statistic].mean())
    return row


def sweep_table(directory: str | pathlib.Path) -> pd.DataFrame:
    """One row per setting of a (finished or unfinished) sweep: name, overrides, verdicts, budget, means."""
    from khepera_emo.experiment import load_periods

    directory = pathlib.Path(directory)
    sweep, manifest = sweep_lib.read_sweep_dir(directory)
    budgets_path = directory / "budgets.json"
    budgets = json.loads(budgets_path.read_text()) if budgets_path.exists() else {}
    rows = []
    for setting, entry in zip(sweep.settings, manifest["settings"], strict=True):
        row: dict = {"setting": setting.name, "key": setting.key, "value": json.dumps(setting.value)}
        row["overrides"] = ", ".join(f"{k}={json.dumps(v)}" for k, v in setting.overrides if k != setting.key) or ""
        try:
            periods = load_periods(directory / entry["dir"])
        except FileNotFoundError:
            row["state"] = "not started"
            rows.append(row)
            continue
        run_manifest = json.loads((directory / entry["dir"] / "manifest.json").read_text())
        row["state"] = run_manifest["state"]
        row["periods"] = int(periods.groupby(["controller", "trial"]).period.max().min())
        periods = periods[periods.period <= row["periods"]]  # the periods every trial has closed
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", category=RuntimeWarning)  # a constant sample: its p is NaN
            row.update(setting_verdicts(periods, sweep.margins))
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
        "95 % CI of each difference is on the claimed side (see `khepera_emo/sweep_report.py`): **event** —",
        f"event triggering fewer triggers and energy not lower by more than {sweep.margins.energy} (Δ = event −",
        "interval, 95 % CI); **collisions** — the emotional controller fewer than each other paper controller (Δ =",
        "emotional − the closest, CI); **learn** — every paper controller better in the last half than at the start",
        "and than random, in energy and in collisions (each part's p in brackets: the largest over the paper",
        "controllers; the start is each trial's first tenth of periods, which holds the robot's full charge at the",
        "beginning). Budget: ȳ, ū and SPEC §2's margins (one lamp short of feeding a robot standing by it; three",
        "lamps over a moving robot's spend).",
        "",
        "| setting | periods | event: ratio, Δ energy ± CI, p | collisions: Δ % ± CI, p | learn: p "
        "| ȳ | ū | one lamp short | three lamps over |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in table.to_dict("records"):
        if row.get("state") == "not started":
            lines.append(f"| {row['setting']} | not started | | | | | | | |")
            continue
        event = (
            f"{row['event']}: {_cell(row['event_ratio'], 1)}×, {_cell(row['event_energy_diff'], 3)} ± "
            f"{_cell(row['event_energy_ci'], 3)}, p = {_cell(row['event_p'], 3)}"
        )
        collisions = (
            f"{row['collisions']}: {_cell(row['collisions_diff'])} ± {_cell(row['collisions_ci'])}, "
            f"p = {_cell(row['collisions_p'], 3)}"
        )
        learn = f"{row['learn']}, p = {_cell(row['learn_p'], 3)}"
        if row["learn"] != "needs random":
            learn += " ({})".format(
                ", ".join(f"{label} {_cell(row[f'learn_{part}_p'], 3)}" for part, label in LEARN_PARTS.items())
            )
        budget = [_cell(row.get("y_bar", math.nan), 3), _cell(row.get("u_bar", math.nan), 3)]
        budget += [_cell(row.get("one_lamp_short", math.nan)), _cell(row.get("three_lamps_over", math.nan))]
        periods = f"{int(row['periods'])}" + ("" if row["state"] == "finished" else f" ({row['state']})")
        lines.append(f"| {row['setting']} | {periods} | {event} | {collisions} | {learn} | {' | '.join(budget)} |")
    return "\n".join(lines)


def _base_value(sweep: sweep_lib.Sweep, key: str):
    """The baseline's value of a varied key (an element key reads its element)."""
    field_key = key.split("[")[0]
    section, field = field_key.split(".")
    value = getattr(section_configs(sweep.settings[0].overrides)[section], field)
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
