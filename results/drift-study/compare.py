"""Does a smaller step size keep the non-emotional reinforcement controller's learning from coming undone?

    .venv/bin/python results/drift-study/compare.py > results/drift-study/compare.md

The baseline is `results/paper-v2/` itself: its non-emotional reinforcement trials 0–19 ran with the default
learner's step size 0.3, on the same robots (robot id = controller stream id × 100,000 + trial, so the same start
poses, noise and initial weights) as the runs here, which change only `controller.learning_rate`. A run here with
step size 0.3 would repeat paper-v2's rows bit for bit (checked on 2 trials × 50,000 steps, README). Every
comparison is therefore paired by trial. Reads each run's `periods.csv` and manifest; the runs here closed a period
every 25,000 steps (the CLI's default for `--steps 1500000`: 60 periods), so each pair of their periods is merged
into one of paper-v2's 50,000 steps (means of equal-length periods; counts summed).
"""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pandas as pd
from scipy import stats

HERE = pathlib.Path(__file__).resolve().parent
CONTROLLER = "nonemotional-reinforcement"
TRIALS = 20
RUNS = {  # step size → periods.csv
    0.3: HERE.parent / "paper-v2" / "periods.csv",
    0.1: HERE / "lr-0.1" / "periods.csv",
    0.03: HERE / "lr-0.03" / "periods.csv",
}
PERIOD = 50_000  # steps per period of every table here, paper-v2's
COUNTS = ("triggers_dominant",)  # columns that are counts per period (summed when periods merge); the rest are means
BLOCK = 6  # periods per block of the table (300,000 steps)
PEAK = range(7, 13)  # paper-v2's peak block for this controller (periods 7–12)
LATE = range(25, 31)  # the last block both reach (periods 25–30)
ROWS = (  # (periods.csv column, label, decimals)
    ("emotion", "emotion", 3),
    ("energy", "energy", 3),
    ("events_pct", "events, % of steps", 2),
    ("triggers_dominant", "dominant-change triggers per period", 0),
    ("dominant_happiness_pct", "happiness dominant, %", 1),
    ("dominant_neutral_pct", "neutral dominant, %", 1),
    ("collisions_pct", "collisions, %", 2),
)


def _load(path: pathlib.Path) -> pd.DataFrame:
    """One run's rows of the controller, trials 0–19, in periods of `PERIOD` steps."""
    periods = pd.read_csv(path)
    periods = periods[(periods.controller == CONTROLLER) & (periods.trial < TRIALS)]
    length = json.loads((path.parent / "manifest.json").read_text())["config"]["period"]
    if PERIOD % length:
        raise ValueError(f"{path}: period {length} steps does not divide {PERIOD}")
    periods = periods.assign(period=(periods.period - 1) // (PERIOD // length) + 1)
    columns = [column for column, _, _ in ROWS]
    how = {column: "sum" if column in COUNTS else "mean" for column in columns}
    return periods.groupby(["trial", "period"], as_index=False)[columns].agg(how)


def _per_trial(periods: pd.DataFrame, column: str, span: range) -> pd.Series:
    """Each trial's mean of `column` over the periods in `span`, indexed by trial."""
    return periods[periods.period.isin(span)].groupby("trial")[column].mean()


def main() -> None:
    """Prints the comparison as Markdown."""
    runs = {lr: _load(path) for lr, path in RUNS.items()}
    reached = min(int(periods.period.max()) for periods in runs.values())
    runs = {lr: periods[periods.period <= reached] for lr, periods in runs.items()}
    blocks = [range(start, min(start + BLOCK, reached + 1)) for start in range(1, reached + 1, BLOCK)]
    print(f"# Drift study: the non-emotional reinforcement controller, {TRIALS} trials, periods 1–{reached}\n")
    print("Means over trials of each block of periods (50,000 steps each); step size 0.3 is paper-v2's.\n")
    header = " | ".join(f"{b.start}–{b.stop - 1}" for b in blocks)
    for column, label, decimals in ROWS:
        print(f"**{label}**\n\n| step size | {header} |\n|---|{'---|' * len(blocks)}")
        for lr, periods in runs.items():
            cells = [periods[periods.period.isin(b)][column].mean() for b in blocks]
            print(
                f"| {lr} | "
                + " | ".join(f"{c:+.{decimals}f}" if column == "emotion" else f"{c:.{decimals}f}" for c in cells)
                + " |"
            )
        print()
    print(
        "**Does the emotion come undone?** Per trial, periods 25–30 minus periods 7–12 (paired t-test over trials), "
        "and periods 25–30 against paper-v2's same trials (paired):\n"
    )
    print("| step size | peak 7–12 | late 25–30 | late − peak | p (late = peak) | late − paper-v2's late | p |")
    print("|---|---|---|---|---|---|---|")
    base_late = _per_trial(runs[0.3], "emotion", LATE)
    for lr, periods in runs.items():
        peak, late = _per_trial(periods, "emotion", PEAK), _per_trial(periods, "emotion", LATE)
        drop = stats.ttest_rel(late, peak)
        versus = stats.ttest_rel(late, base_late) if lr != 0.3 else None
        versus_cells = "— | —" if versus is None else f"{(late - base_late).mean():+.3f} | {versus.pvalue:.3g}"
        print(
            f"| {lr} | {peak.mean():+.3f} | {late.mean():+.3f} | {(late - peak).mean():+.3f} | "
            f"{drop.pvalue:.3g} | {versus_cells} |"
        )
    print()
    spread = {lr: np.std(_per_trial(p, "emotion", LATE), ddof=1) for lr, p in runs.items()}
    print(
        "Standard deviation over trials of the late block's emotion: "
        + ", ".join(f"{lr}: {s:.3f}" for lr, s in spread.items())
        + "."
    )


if __name__ == "__main__":
    main()
