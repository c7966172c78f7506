"""Does a smaller step size keep the non-emotional reinforcement controller's learning from coming undone?

    .venv/bin/python results/drift-study/compare.py > results/drift-study/compare.md

The baseline is `results/paper-v2/` itself: its non-emotional reinforcement trials 0–19 ran with the default
learner's step size 0.3, on the same robots (robot id = controller stream id × 100,000 + trial, so the same start
poses, noise and initial weights) as the runs here, which change only `controller.learning_rate`. A run here with
step size 0.3 would repeat paper-v2's rows bit for bit (checked on 2 trials × 50,000 steps, README). Every
comparison is therefore paired by trial. Reads each run's `periods.csv` and manifest; the two 1,500,000-step runs
closed a period every 25,000 steps (the CLI's default for `--steps` without `--period`: steps / 60), so each pair of
their periods is merged into one of 50,000 (means of equal-length periods; counts summed).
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
RUNS = {  # label → (step size, periods.csv)
    "0.3 (paper-v2)": (0.3, HERE.parent / "paper-v2" / "periods.csv"),
    "0.1": (0.1, HERE / "lr-0.1-3m" / "periods.csv"),
    "0.03": (0.03, HERE / "lr-0.03" / "periods.csv"),
}
REPEAT = ("0.1", HERE / "lr-0.1" / "periods.csv")  # the same trials to 1,500,000 steps, periods of 25,000
PERIOD = 50_000  # steps per period of every table here, paper-v2's
COUNTS = ("triggers_dominant",)  # columns that are counts per period (summed when periods merge); the rest are means
BLOCK = 6  # periods per block of the table (300,000 steps)
PEAK = range(7, 13)  # paper-v2's peak block for this controller (periods 7–12)
LATE = range(25, 31)  # the last block every run reaches (periods 25–30)
START = range(1, 7)  # the first tenth of a 60-period run, as the verdicts' "start"
LAST_HALF = range(31, 61)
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


def _cells(values: list[float], decimals: int, signed: bool) -> str:
    return " | ".join("—" if np.isnan(v) else f"{v:+.{decimals}f}" if signed else f"{v:.{decimals}f}" for v in values)


def main() -> None:
    """Prints the comparison as Markdown."""
    runs = {label: _load(path) for label, (_, path) in RUNS.items()}
    longest = max(int(periods.period.max()) for periods in runs.values())
    blocks = [range(start, start + BLOCK) for start in range(1, longest + 1, BLOCK)]
    print(f"# Drift study: the non-emotional reinforcement controller, {TRIALS} trials, by step size\n")
    print(
        "Means over trials of each block of six periods of 50,000 steps (— where a run did not reach it); "
        "0.3 is the default learner's step size, and its rows are paper-v2's same trials.\n"
    )
    header = " | ".join(f"{b.start}–{b.stop - 1}" for b in blocks)
    for column, label, decimals in ROWS:
        print(f"**{label}**\n\n| step size | {header} |\n|---|{'---|' * len(blocks)}")
        for name, periods in runs.items():
            means = [periods[periods.period.isin(b)][column].mean() for b in blocks]
            print(f"| {name} | {_cells(means, decimals, column == 'emotion')} |")
        print()
    base = runs["0.3 (paper-v2)"]
    print(
        "**Does the emotion come undone?** Per trial, periods 25–30 minus periods 7–12 (paper-v2's peak; paired "
        "t-test over trials), and periods 25–30 against paper-v2's same trials (paired):\n"
    )
    print("| step size | 7–12 | 25–30 | 25–30 − 7–12 | p | 25–30 − paper-v2's | p |")
    print("|---|---|---|---|---|---|---|")
    for name, periods in runs.items():
        peak, late = _per_trial(periods, "emotion", PEAK), _per_trial(periods, "emotion", LATE)
        versus = "— | —"
        if periods is not base:
            other = _per_trial(base, "emotion", LATE)
            versus = f"{(late - other).mean():+.3f} | {stats.ttest_rel(late, other).pvalue:.2g}"
        print(
            f"| {name} | {peak.mean():+.3f} | {late.mean():+.3f} | {(late - peak).mean():+.3f} | "
            f"{stats.ttest_rel(late, peak).pvalue:.2g} | {versus} |"
        )
    print(
        "\n**The verdict's test at 3,000,000 steps** (runs that reached period 60): the last half (periods 31–60) "
        "against the first tenth (1–6), Welch one-sided as in `learns its objective`, and against paper-v2's "
        "same trials (paired, two-sided):\n"
    )
    print("| step size | first tenth | last half | last half − first tenth | p | last half − paper-v2's | p |")
    print("|---|---|---|---|---|---|---|")
    for name, periods in runs.items():
        if periods.period.max() < LAST_HALF.stop - 1:
            continue
        start, half = _per_trial(periods, "emotion", START), _per_trial(periods, "emotion", LAST_HALF)
        welch = stats.ttest_ind(half, start, equal_var=False, alternative="greater")
        versus = "— | —"
        if periods is not base:
            other = _per_trial(base, "emotion", LAST_HALF)
            versus = f"{(half - other).mean():+.3f} | {stats.ttest_rel(half, other).pvalue:.2g}"
        print(
            f"| {name} | {start.mean():+.3f} | {half.mean():+.3f} | {half.mean() - start.mean():+.3f} | "
            f"{welch.pvalue:.2g} | {versus} |"
        )
    repeat = _load(REPEAT[1])
    again = runs[REPEAT[0]]
    joined = repeat.merge(again, on=["trial", "period"], suffixes=("", "_3m"))
    gap = max(float((joined[c] - joined[c + "_3m"]).abs().max()) for c, _, _ in ROWS)
    print(
        f"\nThe 1,500,000-step run at 0.1 (`lr-0.1/`, periods of 25,000 merged in pairs) against the first "
        f"{int(joined.period.max())} periods of the 3,000,000-step one, the same robots: the largest difference in "
        f"any column above is {gap:.2g} (the same trajectories; a difference is rounding in the merge)."
    )


if __name__ == "__main__":
    main()
