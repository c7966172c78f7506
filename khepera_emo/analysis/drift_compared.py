"""The drift study's tables: does a smaller step size keep learning from coming undone where paper-v2 drifts?

The baseline is `results/paper-v2/` itself: its trials 0–19 of the controller studied (non-emotional reinforcement,
or perception) ran with the default learner's step size 0.3, on the same robots (robot id = controller stream id ×
100,000 + trial, so the same start poses, noise and initial weights) as the study's runs, which change only
`controller.learning_rate`. A run with step size 0.3 would repeat paper-v2's rows bit for bit (checked on 2 trials ×
50,000 steps, results/drift-study/README.md), so every comparison is paired by trial. The two 1,500,000-step runs
closed a period every 25,000 steps (the CLI's default for `--steps` without `--period`: steps / 60), so each pair of
their periods is merged into one of 50,000 (means of equal-length periods; counts summed).

    python -m khepera_emo.analysis.drift_compared results/drift-study results/paper-v2

writes `compare.md` (non-emotional reinforcement) and `compare-perception.md` (perception) into the study's directory.
"""

from __future__ import annotations

import argparse
import json
import pathlib

import numpy as np
import pandas as pd
from scipy import stats

from khepera_emo.runs.experiment import load_periods

TRIALS = 20
BASELINE = "0.3 (paper-v2)"  # the label of paper-v2's rows
STUDIES = {  # controller → the file it writes, its runs (label → run directory in the study) and the late block
    "nonemotional-reinforcement": {
        "file": "compare.md",
        "runs": {"0.1": "lr-0.1-3m", "0.03": "lr-0.03"},
        "late": range(25, 31),  # the last block every run reaches
        "repeat": ("0.1", "lr-0.1"),  # the same trials to 1,500,000 steps, periods of 25,000
    },
    "nonemotional-perception": {  # it drifts later: below zero only from periods 37–42 in paper-v2
        "file": "compare-perception.md",
        "runs": {"0.1": "perception-lr-0.1-3m"},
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


def _load(run: pathlib.Path, controller: str) -> pd.DataFrame:
    """One run's rows of `controller`, trials 0–19, in periods of `PERIOD` steps."""
    periods = load_periods(run)
    periods = periods[(periods.controller == controller) & (periods.trial < TRIALS)]
    length = json.loads((run / "manifest.json").read_text())["config"]["period"]
    if PERIOD % length:
        raise ValueError(f"{run}: period {length} steps does not divide {PERIOD}")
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


def drift_markdown(study_dir: pathlib.Path, paper_v2: pathlib.Path, controller: str) -> str:
    """One controller's comparison of step sizes as Markdown.

    Args:
        study_dir: the drift study's directory (its runs, by the names in `STUDIES`).
        paper_v2: paper-v2's run directory, the step size 0.3's rows.
        controller: a key of `STUDIES`.

    Returns:
        The tables, each line ending in a newline.
    """
    study = STUDIES[controller]
    late_span = study["late"]
    runs = {BASELINE: _load(paper_v2, controller)}
    runs |= {label: _load(study_dir / name, controller) for label, name in study["runs"].items()}
    longest = max(int(periods.period.max()) for periods in runs.values())
    blocks = [range(start, start + BLOCK) for start in range(1, longest + 1, BLOCK)]
    lines = [
        f"# Drift study: {controller}, {TRIALS} trials, by step size\n",
        "Means over trials of each block of six periods of 50,000 steps (— where a run did not reach it); "
        "0.3 is the default learner's step size, and its rows are paper-v2's same trials.\n",
    ]
    header = " | ".join(f"{b.start}–{b.stop - 1}" for b in blocks)
    for column, label, decimals in ROWS:
        lines.append(f"**{label}**\n\n| step size | {header} |\n|---|{'---|' * len(blocks)}")
        for name, periods in runs.items():
            means = [periods[periods.period.isin(b)][column].mean() for b in blocks]
            lines.append(f"| {name} | {_cells(means, decimals, column == 'emotion')} |")
        lines.append("")
    base = runs[BASELINE]
    late = f"{late_span.start}–{late_span.stop - 1}"
    lines += [
        f"**Does the emotion come undone?** Per trial, periods {late} minus periods 7–12 (paper-v2's peak; paired "
        f"t-test over trials), and periods {late} against paper-v2's same trials (paired):\n",
        f"| step size | 7–12 | {late} | {late} − 7–12 | p | {late} − paper-v2's | p |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, periods in runs.items():
        peak, after = _per_trial(periods, "emotion", PEAK), _per_trial(periods, "emotion", late_span)
        lines.append(
            f"| {name} | {peak.mean():+.3f} | {after.mean():+.3f} | {(after - peak).mean():+.3f} | "
            f"{stats.ttest_rel(after, peak).pvalue:.2g} | {_versus(periods, base, late_span)} |"
        )
    lines += [
        "\n**The verdict's test at 3,000,000 steps** (runs that reached period 60): the last half (periods 31–60) "
        "against the first tenth (1–6), Welch one-sided as in `learns its objective`, and against paper-v2's "
        "same trials (paired, two-sided):\n",
        "| step size | first tenth | last half | last half − first tenth | p | last half − paper-v2's | p |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, periods in runs.items():
        if periods.period.max() < LAST_HALF.stop - 1:
            continue
        start, half = _per_trial(periods, "emotion", START), _per_trial(periods, "emotion", LAST_HALF)
        welch = stats.ttest_ind(half, start, equal_var=False, alternative="greater")
        lines.append(
            f"| {name} | {start.mean():+.3f} | {half.mean():+.3f} | {half.mean() - start.mean():+.3f} | "
            f"{welch.pvalue:.2g} | {_versus(periods, base, LAST_HALF)} |"
        )
    if study["repeat"] is not None:
        # The shorter run of the same robots should repeat the longer one's first periods: a check on the merge.
        label, name = study["repeat"]
        repeat, again = _load(study_dir / name, controller), runs[label]
        joined = repeat.merge(again, on=["trial", "period"], suffixes=("", "_3m"))
        gap = max(float((joined[c] - joined[c + "_3m"]).abs().max()) for c, _, _ in ROWS)
        lines.append(
            f"\nThe 1,500,000-step run at {label} (`{name}/`, periods of 25,000 merged in pairs) against the "
            f"first {int(joined.period.max())} periods of the 3,000,000-step one, the same robots: the largest "
            f"difference in any column above is {gap:.2g} (the same trajectories; a difference is rounding in the "
            "merge)."
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    """Writes the drift study's comparison of each controller (or of those named) into its directory."""
    parser = argparse.ArgumentParser(prog="python -m khepera_emo.analysis.drift_compared", description=main.__doc__)
    parser.add_argument("study", nargs="?", default="results/drift-study", help="the drift study's directory")
    parser.add_argument("paper_v2", nargs="?", default="results/paper-v2", help="paper-v2's run (step size 0.3)")
    parser.add_argument("--controller", action="append", choices=list(STUDIES), help="only this one (repeatable)")
    parser.add_argument("--out", help="the directory to write the files into (default: STUDY)")
    args = parser.parse_args(argv)
    study, paper_v2 = pathlib.Path(args.study), pathlib.Path(args.paper_v2)
    out = pathlib.Path(args.out) if args.out else study
    for controller in args.controller or STUDIES:
        (out / STUDIES[controller]["file"]).write_text(drift_markdown(study, paper_v2, controller), encoding="utf-8")


if __name__ == "__main__":
    main()
