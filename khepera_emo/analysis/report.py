"""Table 4 beside the paper's, Figure 11, and a verdict per claim, from a run directory (SPEC §10).

Table 4: per controller, the mean over trials of each trial's mean over the last half of the periods, with a
95 % confidence interval over trials (Student's t). Figure 11: each statistic per period, mean over trials
with 95 % error bars. The ledger: every claim of the paper judged on the run, on the paper's own Table 4 and on
the null control (`ledger`), then our two criteria beside them (`claims`); the contrasts: each controller's
difference from the emotional controller beside the paper's, in the paper's combined CIs
(`worlds_compared.contrasts`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure  # a bare Figure draws to files without touching pyplot's backend
from scipy import stats

from khepera_emo.analysis import claims, ledger, worlds_compared
from khepera_emo.runs.paper_table import PAPER_TABLE4
from khepera_emo.runs.periods import EXTRA, LABELS, STATISTICS, last_half
from khepera_emo.runs.sweep import Margins


def confidence_interval(values: np.ndarray, level: float = 0.95) -> tuple[float, float]:
    """Mean and half-width of the Student-t confidence interval of the mean.

    Args:
        values: the sample (non-finite values are left out).
        level: the interval's confidence level.

    Returns:
        (mean, half-width); the half-width is NaN for fewer than two values, both are NaN for none.
    """
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if len(values) == 0:
        return float("nan"), float("nan")
    mean = float(values.mean())
    if len(values) < 2:
        return mean, float("nan")
    half = stats.t.ppf(0.5 + level / 2, len(values) - 1) * values.std(ddof=1) / np.sqrt(len(values))
    return mean, float(half)


def last_half_means(periods: pd.DataFrame) -> pd.DataFrame:
    """Per controller: the mean over trials of `last_half`, with deaths summed over the last half (not averaged
    per period) — the short table `khepera-emo trial` prints."""
    per_trial = last_half(periods)
    n_periods = int(periods["period"].max())
    per_trial["deaths"] *= n_periods - n_periods // 2  # periods in the last half
    return per_trial.drop(columns="trial").groupby("controller").mean()


def table4(periods: pd.DataFrame) -> pd.DataFrame:
    """One row per controller: mean and 95 % CI half-width of each statistic, and the paper's values."""
    per_trial = last_half(periods)
    rows = []
    for controller, group in per_trial.groupby("controller", sort=False):
        row = {"controller": controller, "trials": len(group)}
        for column in (*STATISTICS, *EXTRA):
            row[column], row[f"{column}_ci"] = confidence_interval(group[column].to_numpy())
            paper = PAPER_TABLE4.get(controller, {}).get(column)
            row[f"{column}_paper"], row[f"{column}_paper_ci"] = paper if paper else (np.nan, np.nan)
        rows.append(row)
    return pd.DataFrame(rows)


def table4_markdown(table: pd.DataFrame) -> str:
    """Table 4 as Markdown: ours (mean ± CI) beside the paper's."""
    header = "| controller | trials | " + " | ".join(f"{LABELS[c]} (ours) | {LABELS[c]} (paper)" for c in STATISTICS)
    header += " | deaths per period (ours) |"
    lines = [header, "|" + "---|" * (2 + 2 * len(STATISTICS) + 1)]
    for _, row in table.iterrows():
        cells = [row["controller"], str(row["trials"])]
        for column in STATISTICS:
            cells.append(f"{row[column]:.2f} ± {row[f'{column}_ci']:.2f}")
            paper = row[f"{column}_paper"]
            cells.append("—" if np.isnan(paper) else f"{paper:.2f} ± {row[f'{column}_paper_ci']:.2f}")
        cells.append(f"{row['deaths']:.1f} ± {row['deaths_ci']:.1f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def verdicts(periods: pd.DataFrame, margins: Margins | None = None) -> list[str]:
    """The report's verdicts, as sentences: every claim of the ledger, then our two criteria beside them.

    Args:
        periods: one row per controller, trial and period.
        margins: the claims' margins (`sweep.Margins`); the defaults (from Table 4, docs/model.md §10) when None.
    """
    margins = margins or Margins()
    return [claim.line for claim in ledger.ledger(periods, margins)] + claims.claim_lines(periods, margins)


# Each statistic's range, to which its 95 % band is clipped (a rate below 0 % or an energy above 1 is no value).
RANGES = {
    "emotion": (-1.0, 1.0),
    "events_pct": (0.0, 100.0),
    "energy": (0.0, 1.0),
    "collisions_pct": (0.0, 100.0),
    "distance": (0.0, math.inf),
    "deaths": (0.0, math.inf),
}
# Figure 11 of the paper draws the emotional controller against the plain non-emotional one.
FIGURE11_PAIR = ("emotional", "nonemotional")


def figure11(
    periods: pd.DataFrame,
    path: str | os.PathLike,
    all_path: str | os.PathLike | None = None,
    subtitle: str = "",
) -> dict[pathlib.Path, str]:
    """Figure 11 as the paper draws it: each statistic per period, the emotional controller against the
    non-emotional one, the mean over trials with its 95 % CI as a band clipped to the statistic's range.

    Args:
        periods: one row per controller, trial and period.
        path: the PNG of the paper's pair; a run without both of them draws every controller it has here.
        all_path: where to draw every controller of the run as well (skipped when None, or when `path` already
            holds them all).
        subtitle: added to each figure's title (e.g. `Progress.title`'s "partial: 11 of 60 periods"); none when
            empty.

    Returns:
        Each PNG written and its title (also in the PNG's "Title" metadata).
    """
    present = list(dict.fromkeys(periods.controller))
    pair = [c for c in FIGURE11_PAIR if c in present]
    if len(pair) == len(FIGURE11_PAIR):
        figures = [(path, periods[periods.controller.isin(pair)], "Figure 11: emotional vs non-emotional")]
        if all_path is not None and len(present) > len(pair):
            figures.append((all_path, periods, "Figure 11, every controller"))
    else:
        figures = [(path, periods, "Figure 11, every controller of this run")]
    titles = {}
    for where, shown, title in figures:
        # Two lines: at 8 inches wide one line cuts off a title that carries the subtitle.
        full = f"{title}{f' — {subtitle}' if subtitle else ''}\n(mean over trials, shaded: 95 % CI)"
        _draw_periods(shown, where, full)
        titles[pathlib.Path(where)] = full
    return titles


def _draw_periods(periods: pd.DataFrame, path: str | os.PathLike, title: str) -> None:
    columns = [c for c in (*STATISTICS, *EXTRA) if c in periods]
    fig = Figure(figsize=(8, 2.1 * len(columns)))
    axes = np.atleast_1d(fig.subplots(len(columns), 1, sharex=True))
    for ax, column in zip(axes, columns, strict=True):
        low, high = RANGES[column]
        for controller, group in periods.groupby("controller", sort=False):
            by_period = group.groupby("period")[column]
            means = by_period.mean()
            half = np.nan_to_num(by_period.apply(lambda v: confidence_interval(v.to_numpy())[1]).to_numpy())
            (line,) = ax.plot(means.index, means.to_numpy(), label=controller, linewidth=1.2)
            band = np.clip(means.to_numpy() - half, low, high), np.clip(means.to_numpy() + half, low, high)
            ax.fill_between(means.index, *band, color=line.get_color(), alpha=0.2, linewidth=0)
        ax.set_ylabel(LABELS[column])
        if low == 0.0:  # rates, energy, distance: the axis starts at 0 (emotion is left to its data)
            ax.set_ylim(bottom=0.0)
    axes[-1].set_xlabel("period")
    axes[0].legend(fontsize=7, ncol=3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100, metadata={"Title": title})


@dataclasses.dataclass(frozen=True)
class Progress:
    """How far an unfinished run got: the periods every trial has closed, of those planned, of `period` steps."""

    closed: int
    planned: int
    period: int

    @property
    def note(self) -> str:
        """Table 4's line on it."""
        return (
            f"**Partial: {100 * self.closed / self.planned:.0f} % done.** This run is unfinished: every trial has "
            f"closed {self.closed} of its {self.planned} periods of {self.period:,} steps; this table is over the last "
            "half of those, not over the last half of the planned run."
        )

    @property
    def title(self) -> str:
        """Figure 11's subtitle."""
        return f"partial: {self.closed} of {self.planned} periods"


def closed_by_all(run: pathlib.Path, periods: pd.DataFrame) -> tuple[pd.DataFrame, Progress | None]:
    """For an unfinished run: the periods every trial has closed, and how far it got.

    A finished run (or a trial directory) comes back whole, with None.
    """
    manifest_path = run / "manifest.json"
    if not manifest_path.exists():
        return periods, None
    manifest = json.loads(manifest_path.read_text())
    # A trial directory is written whole (older ones recorded no state).
    if manifest.get("state", "finished") == "finished" or manifest.get("kind") == "trial":
        return periods, None
    config = manifest.get("config") or manifest["settings"]  # an experiment's, or a baseline's
    planned = config["steps"] // config["period"]
    common = int(periods.groupby(["controller", "trial"]).period.max().min())
    return periods[periods.period <= common], Progress(common, planned, config["period"])


def learner_line(run: pathlib.Path) -> str:
    """Which learner a run's controllers used (its manifest's), as a sentence; empty for a run that does not say
    (a baseline's, whose agent is Stable-Baselines3's)."""
    manifest_path = run / "manifest.json"
    if not manifest_path.exists():
        return ""
    from khepera_emo.runs.overrides import directory_setup

    manifest = json.loads(manifest_path.read_text())
    if "algo" in manifest.get("settings", {}):
        return ""
    setup = directory_setup(run)
    controller = setup.controller
    return (
        f"Learner: **{setup.learner}** (output {controller.output_unit}, replay {controller.replay} per trigger, "
        f"test (b) from a record of {controller.min_record}, a re-selected behaviour keeps its memory: "
        f"{str(controller.keep_memory).lower()})."
    )


def scale_line(run: pathlib.Path) -> str:
    """For an experiment smaller than the paper's (SPEC §10: 30 trials × 3,000,000 steps of each controller), what its
    scale can and cannot show and where the full-scale runs are, as one paragraph; empty at the paper's scale or
    for a run that is not an experiment's."""
    manifest_path = run / "manifest.json"
    manifest = json.loads(manifest_path.read_text()) if manifest_path.exists() else {}
    if "config" not in manifest:
        return ""
    from khepera_emo.runs.experiment_config import PRESETS, config_from_manifest

    config, paper = config_from_manifest(manifest), PRESETS["paper"]
    if config.trials >= paper.trials and config.steps >= paper.steps:
        return ""
    share = (
        len(config.controllers) * config.trials * config.steps / (len(paper.controllers) * paper.trials * paper.steps)
    )
    return (
        f"Scale: {len(config.controllers)} controllers × {config.trials} trials × {config.steps:,} steps, "
        f"{100 * share:.1f} % of the paper's robot-steps. A run this short can show whether a learner beats the random "
        "coordinator at its own triggers and whether event triggering costs energy; it cannot show the paper's "
        "magnitudes, the ranking of its five controllers or convergence. The paper's scale is "
        "`khepera-emo experiment --preset paper` (5–8 h on 2 cores); its runs with both learners are committed in "
        "the repository's results/paper-v2/ and results/paper/ (README, Results)."
    )


def _joined(run: pathlib.Path, periods: pd.DataFrame, beside: Sequence[str | os.PathLike]) -> pd.DataFrame:
    """The run's periods with those of the `beside` runs, which must have as many periods of the same length.

    Raises:
        ValueError: a beside run with another number of periods or another period length, or a controller
            that is in both.
    """
    from khepera_emo.runs.experiment import load_periods

    def period_steps(directory: pathlib.Path) -> int | None:
        path = directory / "manifest.json"
        if not path.exists():
            return None
        manifest = json.loads(path.read_text())
        return (manifest.get("config") or manifest.get("settings") or {}).get("period")

    tables = [periods]
    for other in map(pathlib.Path, beside):
        table = load_periods(other)
        mine, theirs = int(periods.period.max()), int(table.period.max())
        lengths = {period_steps(run), period_steps(other)} - {None}  # None: a manifest that does not say
        if mine != theirs or len(lengths) > 1:
            raise ValueError(
                f"--beside {str(other)!r}: {theirs} periods of {period_steps(other)} steps, expected the "
                f"{mine} periods of {period_steps(run)} steps of {str(run)!r}"
            )
        shared = sorted(set(table.controller) & set(pd.concat(tables).controller))
        if shared:
            raise ValueError(f"--beside {str(other)!r}: controller(s) {shared} are already in the table")
        tables.append(table)
    return pd.concat(tables, ignore_index=True)


def _against(run: pathlib.Path, table: pd.DataFrame, against: Sequence[str | os.PathLike]) -> str:
    """Writes worlds.md and worlds.csv (Table 4 three ways: the paper, the run, each `against` run; held-out
    errors) into the run directory; returns the Markdown section."""
    from khepera_emo.runs.experiment import load_periods

    runs = [run, *map(pathlib.Path, against)]
    tables = [table, *(table4(closed_by_all(other, load_periods(other))[0]) for other in runs[1:])]
    worlds = [worlds_compared.run_world(r) for r in runs]
    labels = [f"{r.name} ({world})" for r, world in zip(runs, worlds, strict=True)]
    comparison = worlds_compared.compare(tables, labels, worlds_compared.fitted_rows(worlds))
    comparison.to_csv(run / "worlds.csv", index=False)
    differences = worlds_compared.contrasts(tables, labels)
    differences.to_csv(run / "contrasts.csv", index=False)
    text = "\n\n".join(
        [
            worlds_compared.compact(comparison, labels),
            worlds_compared.markdown(comparison, labels),
            "### The contrasts: each controller's difference from the emotional controller",
            worlds_compared.contrasts_markdown(differences, labels),
        ]
    )
    (run / "worlds.md").write_text(f"# Table 4 three ways: the paper, {', '.join(labels)}\n\n{text}\n")
    return text


def write_report(
    run_dir: str | os.PathLike,
    beside: Sequence[str | os.PathLike] = (),
    against: Sequence[str | os.PathLike] = (),
) -> str:
    """Writes table4.md, table4.csv, figure11.png and verdicts into the run directory; returns the text.

    Args:
        run_dir: a run directory (an experiment's, a trial's or a baseline's).
        beside: other finished run directories whose controllers join the table, the figure and the verdicts
            (the same number and length of periods).
        against: other run directories (another world's, usually) whose Table 4 is set beside this run's and the
            paper's, each cell with its error over the paper's CI: worlds.md and worlds.csv, and a section of
            table4.md.

    Raises:
        FileNotFoundError: no run there.
        ValueError: a beside run that does not match (see `_joined`).
    """
    from khepera_emo.runs.experiment import load_periods  # here: the experiment imports torch and MuJoCo

    run = pathlib.Path(run_dir)
    periods, progress = closed_by_all(run, load_periods(run))
    if beside:
        periods = _joined(run, periods, beside)
    table = table4(periods)
    table.to_csv(run / "table4.csv", index=False)
    judged = ledger.ledger(periods, Margins())
    ledger.frame(judged).to_csv(run / "claims.csv", index=False)
    contrasts = worlds_compared.contrasts([table], [run.name])
    sources = f" beside {', '.join(pathlib.Path(b).name for b in beside)}" if beside else ""
    text = "\n".join(
        [
            f"# Table 4 ({run.name}{sources}): last half of {int(periods.period.max())} periods, "
            "mean ± 95 % CI over trials",
            "",
            *([progress.note, ""] if progress else []),
            *([learned, ""] if (learned := learner_line(run)) else []),
            table4_markdown(table),
            "",
            "## Every claim of the paper (the ledger, docs/model.md §10)",
            "",
            "Each claim judged on this run, on the paper's own Table 4 (standard deviations from its 95 % CIs, 30 "
            "trials) and on the null control (the random coordinator at each learner's triggers in its place: a "
            "claim it passes is about the mechanism, not about learning).",
            "",
            ledger.markdown(judged),
            "",
            *[f"- {claim.line}" for claim in judged],
            "",
            "## Our criteria beside the paper's",
            "",
            *[f"- {line}" for line in claims.claim_lines(periods, Margins())],
            "",
            "## The contrasts: each controller's difference from the emotional controller",
            "",
            worlds_compared.contrasts_markdown(contrasts, [run.name]),
            "",
            *(["## Table 4 three ways (worlds.md)", "", _against(run, table, against), ""] if against else []),
            "Figure 11: figure11.png (emotional vs non-emotional, as the paper's; every controller in "
            "figure11_all.png when the run has more)",
            *(["", scaled] if (scaled := scale_line(run)) else []),
        ]
    )
    (run / "table4.md").write_text(text + "\n")
    figure11(periods, run / "figure11.png", run / "figure11_all.png", progress.title if progress else "")
    return text
