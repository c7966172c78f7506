"""Does a smaller step size keep learning from coming undone in the two controllers of paper-v2 that drift?

    .venv/bin/python results/drift-study/compare.py > results/drift-study/compare.md
    .venv/bin/python results/drift-study/compare.py nonemotional-perception > results/drift-study/compare-perception.md

The baseline is `results/paper-v2/` itself: its trials 0–19 of the controller studied (non-emotional reinforcement,
or perception when named) ran with the default learner's step size 0.3, on the same robots (robot id = controller
stream id × 100,000 + trial, so the same start poses, noise and initial weights) as the runs here, which change only
`controller.learning_rate`. A run here with step size 0.3 would repeat paper-v2's rows bit for bit (checked on 2
trials × 50,000 steps, README). Every comparison is therefore paired by trial. Reads each run's `periods.csv` and
manifest; the two 1,500,000-step runs closed a period every 25,000 steps (the CLI's default for `--steps` without
`--period`: steps / 60), so each pair of their periods is merged into one of 50,000 (means of equal-length periods;
counts summed).
"""

from __future__ import annotations

import json
import pathlib
import sys

import numpy as np
import pandas as pd
from scipy import stats

HERE = pathlib.Path(__file__).resolve().parent
TRIALS = 20
PAPER_V2 = HERE.parent / "paper-v2" / "periods.csv"
STUDIES = {  # controller → its runs (label → periods.csv) and the block its "late" test reads
    "nonemotional-reinforcement": {
        "runs": {
            "0.3 (paper-v2)": PAPER_V2,
            "0.1": HERE / "lr-0.1-3m" / "periods.csv",
            "0.03": HERE / "lr-0.03" / "periods.csv",
        },
        "late": range(25, 31),  # the last block every run reaches
        "repeat": ("0.1", HERE / "lr-0.1" / "periods.csv"),  # the same trials to 1,500,000 steps, periods of 25,000
    },
    "nonemotional-perception": {  # it drifts later: below zero only from periods 37–42 in paper-v2
        "runs": {"0.3 (paper-v2)": PAPER_V2, "0.1": HERE / "perception-lr-0.1-3m" / "periods.csv"},
        "late": range(55, 61),
        "repeat": None,
    },
}
PERIOD = 50_000  # steps per period of every table here, paper-v2's
COUNTS = ("triggers_dominant",)  # columns that are counts per period (summed when periods merge); the rest are means
BLOCK = 6  # periods per block of the table (300,000 steps)
PEAK = range(7, 13)  # paper-v2's peak block for both controllers (periods 7–12)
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


def _load(path: pathlib.Path, controller: str) -> pd.DataFrame:
    """One run's rows of `controller`, trials 0–19, in periods of `PERIOD` steps."""
    periods = pd.read_csv(path)
    periods = periods[(periods.controller == controller) & (periods.trial < TRIALS)]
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


def _versus(periods: pd.DataFrame, base: pd.DataFrame, span: range) -> str:
    """The "Δ | p" cells of a run's per-trial emotion over `span` against paper-v2's same trials (paired t-test)."""
    if periods is base:
        return "— | —"
    mine, theirs = _per_trial(periods, "emotion", span), _per_trial(base, "emotion", span)
    return f"{(mine - theirs).mean():+.3f} | {stats.ttest_rel(mine, theirs).pvalue:.2g}"


def _cells(values: list[float], decimals: int, signed: bool) -> str:
    return " | ".join("—" if np.isnan(v) else f"{v:+.{decimals}f}" if signed else f"{v:.{decimals}f}" for v in values)


def main(controller: str = "nonemotional-reinforcement") -> None:
    """Prints the comparison of one controller's runs as Markdown."""
    if controller not in STUDIES:
        raise SystemExit(f"controller {controller!r}: expected one of {', '.join(STUDIES)}")
    study = STUDIES[controller]
    late_span = study["late"]
    runs = {label: _load(path, controller) for label, path in study["runs"].items()}
    longest = max(int(periods.period.max()) for periods in runs.values())
    blocks = [range(start, start + BLOCK) for start in range(1, longest + 1, BLOCK)]
    print(f"# Drift study: {controller}, {TRIALS} trials, by step size\n")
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
    late = f"{late_span.start}–{late_span.stop - 1}"
    print(
        f"**Does the emotion come undone?** Per trial, periods {late} minus periods 7–12 (paper-v2's peak; paired "
        f"t-test over trials), and periods {late} against paper-v2's same trials (paired):\n"
    )
    print(f"| step size | 7–12 | {late} | {late} − 7–12 | p | {late} − paper-v2's | p |")
    print("|---|---|---|---|---|---|---|")
    for name, periods in runs.items():
        peak, after = _per_trial(periods, "emotion", PEAK), _per_trial(periods, "emotion", late_span)
        print(
            f"| {name} | {peak.mean():+.3f} | {after.mean():+.3f} | {(after - peak).mean():+.3f} | "
            f"{stats.ttest_rel(after, peak).pvalue:.2g} | {_versus(periods, base, late_span)} |"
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
        print(
            f"| {name} | {start.mean():+.3f} | {half.mean():+.3f} | {half.mean() - start.mean():+.3f} | "
            f"{welch.pvalue:.2g} | {_versus(periods, base, LAST_HALF)} |"
        )
    if study["repeat"] is None:
        return
    label, path = study["repeat"]
    repeat, again = _load(path, controller), runs[label]
    joined = repeat.merge(again, on=["trial", "period"], suffixes=("", "_3m"))
    gap = max(float((joined[c] - joined[c + "_3m"]).abs().max()) for c, _, _ in ROWS)
    print(
        f"\nThe 1,500,000-step run at {label} (`{path.parent.name}/`, periods of 25,000 merged in pairs) against the "
        f"first {int(joined.period.max())} periods of the 3,000,000-step one, the same robots: the largest difference "
        f"in any column above is {gap:.2g} (the same trajectories; a difference is rounding in the merge)."
    )


if __name__ == "__main__":
    main(*sys.argv[1:2])
