"""The best fits' predictions (issue 36): Table 4 in each of a fit's best worlds, on robots the fit never ran.

`fit.predictions_sweep_text` writes the sweep (the paper's five controllers and the two random choosers in each best
fit's world and in the fit's base alone, today's world); this module reads it back as Table 4 each way
(`worlds_compared.compare`, the emotional row the fitted one), asks whether fits that score alike on the fitted row
predict alike on the four others, and sets each learner's deaths beside its random chooser's (`starvation`).
"""

from __future__ import annotations

import pathlib
from collections.abc import Sequence

import numpy as np
import pandas as pd

from khepera_emo.analysis.report import closed_by_all, table4
from khepera_emo.analysis.worlds_compared import compare, markdown
from khepera_emo.compared_controllers import CONTROLLERS, random_baseline
from khepera_emo.runs import results
from khepera_emo.runs.periods import LABELS

# A learner whose deaths are at least this share of random's at its triggers starves "about as often as random" (the
# fourth hypothesis of results/world-fit/README.md), judged in each fitted world on full runs at steady state, with
# the CIs beside it. A quarter off: the hypothesis was stated that loosely before it was tested.
AS_OFTEN_AS_RANDOM = 0.75


def sweep_tables(directory: str | pathlib.Path) -> tuple[list[pd.DataFrame], list[str], int]:
    """Each started setting's Table 4 (`report.table4`, over the periods all its trials have closed) and name, and the
    sweep's period (steps)."""
    from khepera_emo.runs import sweep as sweep_lib
    from khepera_emo.runs.experiment import load_periods

    directory = pathlib.Path(directory)
    sweep, manifest = sweep_lib.read_sweep_dir(directory)
    tables, labels = [], []
    for setting, entry in zip(sweep.settings, manifest["settings"], strict=True):
        run = directory / entry["dir"]
        try:
            periods = load_periods(run)
        except FileNotFoundError:
            continue  # not started
        tables.append(table4(closed_by_all(run, periods)[0]))
        labels.append(setting.name)
    return tables, labels, sweep.experiment.period


def starvation(tables: Sequence[pd.DataFrame], labels: Sequence[str], period: int) -> pd.DataFrame:
    """Per world and learner with a random chooser at its triggers in the same run: both one's deaths per robot per
    100,000 steps (over the last half, with the 95 % CI) and the learner's as a share of random's. Empty for runs
    without the random choosers (a predictions sweep from before they were added)."""
    rows = []
    for table, label in zip(tables, labels, strict=True):
        by = table.set_index("controller")
        per_100k = by.deaths * 100_000 / period  # deaths per period → per 100,000 steps
        ci_100k = by.deaths_ci * 100_000 / period
        for controller in by.index:
            chooser = random_baseline(controller, list(by.index))
            if not CONTROLLERS[controller].learning or chooser is None:
                continue
            rows.append(
                {
                    "world": label,
                    "controller": controller,
                    "deaths_per_100k": per_100k[controller],
                    "deaths_per_100k_ci": ci_100k[controller],
                    "random": chooser,
                    "random_deaths_per_100k": per_100k[chooser],
                    "random_deaths_per_100k_ci": ci_100k[chooser],
                    "ratio": per_100k[controller] / per_100k[chooser] if per_100k[chooser] > 0 else np.nan,
                }
            )
    return pd.DataFrame(rows)


def starvation_lines(table: pd.DataFrame, fits: Sequence[str]) -> list[str]:
    """predictions.md's test of results/world-fit/README.md's fourth hypothesis: in the fitted worlds the emotional
    controller starves about as often as random does at its triggers (at least `AS_OFTEN_AS_RANDOM` of random's
    deaths), which would hold its energy below the paper's whatever the world. A table of every learner's deaths
    beside its random chooser's, and the verdict on the emotional controller's."""
    if not len(table):
        return []
    learners, choosers = list(dict.fromkeys(table.controller)), list(dict.fromkeys(table.random))
    lines = [
        "Deaths per robot per 100,000 steps (last half, ± 95 % CI), and in parentheses each learner's as a share of "
        "the random chooser's at its triggers (`random` at emotion events, `random-interval` every 35 steps):",
        "",
        "| world | " + " | ".join([*learners, *choosers]) + " |",
        "|---" * (1 + len(learners) + len(choosers)) + "|",
    ]
    for world, rows in table.groupby("world", sort=False):
        cells = []
        for learner in learners:  # by the header's columns: a world without a learner leaves its cell empty
            of = rows[rows.controller == learner]
            if not len(of):
                cells.append("")
                continue
            ratio = of.ratio.iloc[0]
            cells.append(
                f"{of.deaths_per_100k.iloc[0]:.1f} ± {of.deaths_per_100k_ci.iloc[0]:.1f} "
                + ("(random did not die)" if np.isnan(ratio) else f"({ratio:.2f}×)")
            )
        for chooser in choosers:
            of = rows[rows.random == chooser]
            cells.append(
                f"{of.random_deaths_per_100k.iloc[0]:.1f} ± {of.random_deaths_per_100k_ci.iloc[0]:.1f}"
                if len(of)
                else ""
            )
        lines.append(f"| {world} | " + " | ".join(cells) + " |")
    hypothesis = (
        "The fourth hypothesis (results/world-fit/README.md: the learner starves about as often as random, at least "
        f"{AS_OFTEN_AS_RANDOM:g} of its deaths)"
    )
    emotional = table[(table.controller == "emotional") & table.world.isin(fits)]
    judged = emotional.dropna(subset=["ratio"])
    if len(judged):
        holds = judged.ratio >= AS_OFTEN_AS_RANDOM
        # Which worlds fail it, by name: a ratio printed as 0.75× may lie on either side of the bar.
        failed = ", ".join(f"{w} ({r:.3f}×)" for w, r in zip(judged.world[~holds], judged.ratio[~holds], strict=True))
        lines += [
            "",
            f"{hypothesis}: the emotional controller dies {judged.ratio.min():.2f}–{judged.ratio.max():.2f}× as often "
            f"as random in the {len(judged)} fitted world(s) where random died: "
            + (
                "**supported**."
                if holds.all()
                else f"**not supported**: it holds in {int(holds.sum())} of {len(judged)}, and fails in {failed}."
            ),
        ]
    elif len(emotional):
        lines += ["", f"{hypothesis}: random did not die in any fitted world, so these runs cannot test it."]
    return lines


def prediction_spread(comparison: pd.DataFrame, labels: Sequence[str]) -> pd.DataFrame:
    """Per held-out cell, how far the runs `labels` predict apart: the range of their errors, in the paper's scales
    (its CIs), beside the cell."""
    held = comparison[comparison.held_out]
    errors = held[[f"{label}:error" for label in labels]].to_numpy(dtype=float)
    return held[["controller", "statistic"]].assign(spread=errors.max(axis=1) - errors.min(axis=1))


def chosen_fit(comparison: pd.DataFrame, fits: Sequence[str]) -> tuple[str, float]:
    """The fit the full run should test: the one whose fitted rows, measured again, lie nearest the paper's (the
    RMS of their errors over the paper's scales), and that RMS. The held-out rows play no part."""
    fitted = comparison[~comparison.held_out]
    rms = {label: float(np.sqrt(np.nanmean(fitted[f"{label}:error"].to_numpy(dtype=float) ** 2))) for label in fits}
    chosen = min(rms, key=rms.get)
    return chosen, rms[chosen]


def write_predictions(fit_dir: str | pathlib.Path) -> str:
    """Writes predictions.md and predictions.csv into a fit's directory from the sweep of its best fits' predictions
    (`fit.predictions_sweep_text`, run in `fit.PREDICTIONS_DIR`); returns the Markdown.

    Table 4 each way: the paper's, each best fit's world and the fit's base alone (today's world, the sweep's
    baseline), every cell with its error over the paper's CI; the emotional row is the fitted one. Then: do the fits
    agree on what they predict (the spread of their errors over the held-out cells)?

    Raises:
        FileNotFoundError: the predictions have not run (no sweep there).
        ValueError: no setting has started.
    """
    from khepera_emo.runs.fit import PREDICTIONS_DIR, PREDICTIONS_FILE

    fit_dir = pathlib.Path(fit_dir)
    directory = fit_dir / PREDICTIONS_DIR
    if not (directory / "sweep.json").is_file():
        raise FileNotFoundError(
            f"{str(directory)!r}: no predictions there: "
            f"khepera-emo sweep {fit_dir / PREDICTIONS_FILE} --out {directory}"
        )
    tables, labels, period = sweep_tables(directory)
    if not tables:
        raise ValueError(f"{str(directory)!r}: no setting of the predictions has started")
    labels = ["today's world" if label == "baseline" else label for label in labels]
    comparison = compare(tables, labels, fitted=("emotional",))
    results.write_atomic(fit_dir / "predictions.csv", comparison.to_csv(index=False).encode())
    fits = [label for label in labels if label != "today's world"]
    lines = [
        f"# The best fits' predictions: Table 4 in {len(fits)} fitted world(s) and today's, "
        "on robots the fit never ran",
        "",
        markdown(comparison, labels),
    ]
    if len(fits) > 1:
        spread = prediction_spread(comparison, fits)
        widest = spread.sort_values("spread").iloc[-1]
        lines += [
            "",
            f"Do the fits agree on what they predict? Over the {len(spread)} held-out cells, their errors lie within "
            f"{spread.spread.median():.1f} of the paper's CIs of each other (median; the widest, "
            f"{widest.controller}'s {LABELS[widest.statistic]}, {widest.spread:.1f}).",
        ]
    if fits:
        chosen, rms = chosen_fit(comparison, fits)
        lines += [
            "",
            f"The fit for the full run: {chosen}, whose emotional row on these new robots lies nearest the paper's "
            f"({rms:.1f} of its CIs, RMS). Only the fitted row chooses; the held-out rows stay held out.",
        ]
    starving = starvation(tables, labels, period)
    if len(starving):
        results.write_atomic(fit_dir / "starvation.csv", starving.to_csv(index=False).encode())
        lines += ["", *starvation_lines(starving, fits)]
    text = "\n".join(lines)
    results.write_atomic(fit_dir / "predictions.md", (text + "\n").encode())
    return text
