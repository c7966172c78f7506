"""Table 4 three ways — the paper's, one run's and another's — with each cell's error over the paper's CI (issue 36).

A fitted world is judged on what was not fitted: the rows of Table 4 its fit did not see (`worlds.FITTED_ROWS`
names the rows each world was fitted to). For each controller of the paper's table and each of its five statistics,
the comparison gives the paper's mean ± CI, each run's mean and its error (ours − the paper's) over the paper's scale
(`paper.scales`: its 95 % CI, or a floor where it prints 0); a compact form gives one row per controller. Its summary
is, per run, the root mean square of the held-out errors and how many of them lie within 1 and 2 of the paper's CIs:
does matching one row predict the rest?

The contrasts (`contrasts`) are what the paper's claims are about: each controller's difference from the emotional
controller, the paper's against each run's, and their error over the paper's combined CI of that difference (its two
rows' CIs, or floors, combined in quadrature). A world that moves every row together matches levels without matching
contrasts; their RMS says how far a run's differences between controllers lie from the paper's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from khepera_emo.runs.overrides import run_world  # noqa: F401 (the named world a run ran in; it lived here)
from khepera_emo.runs.paper_table import PAPER_TABLE4, scales
from khepera_emo.runs.periods import LABELS, STATISTICS
from khepera_emo.worlds import FITTED_ROWS


def compare(tables: Sequence[pd.DataFrame], labels: Sequence[str], fitted: Sequence[str] = ()) -> pd.DataFrame:
    """One row per controller of the paper's Table 4 and statistic: the paper's value and each run's, with errors.

    Args:
        tables: each run's Table 4 (`report.table4`), in the order of `labels`.
        labels: a name for each run (its directory, its world).
        fitted: the controllers whose rows a fit saw; every other row of the paper's table is held out.

    Returns:
        Columns controller, statistic, paper, paper_ci, scale, held_out, and per label `<label>` (its mean, NaN
        where the run lacks the controller) and `<label>:error` (over the scale).

    Raises:
        ValueError: labels that are not one per table, or not distinct.
    """
    if len(tables) != len(labels) or len(set(labels)) != len(labels):
        raise ValueError(f"labels={list(labels)!r}: expected one distinct label per table ({len(tables)})")
    rows = []
    for controller, row in PAPER_TABLE4.items():
        scale = scales(controller)
        for statistic in STATISTICS:
            mean, ci = row[statistic]
            entry = {
                "controller": controller,
                "statistic": statistic,
                "paper": mean,
                "paper_ci": ci,
                "scale": scale[statistic],
                "held_out": controller not in fitted,
            }
            for table, label in zip(tables, labels, strict=True):
                ours = table.loc[table.controller == controller, statistic]
                value = float(ours.iloc[0]) if len(ours) else float("nan")
                entry[label], entry[f"{label}:error"] = value, (value - mean) / scale[statistic]
            rows.append(entry)
    return pd.DataFrame(rows)


def summary(comparison: pd.DataFrame, labels: Sequence[str]) -> pd.DataFrame:
    """Per run and per part (held out, fitted): the cells it has, the RMS of their errors over the paper's scales,
    the largest |error|, and the cells within 1 and 2 scales."""
    rows = []
    for label in labels:
        for held_out, part in ((True, "held out"), (False, "fitted")):
            errors = comparison.loc[comparison.held_out == held_out, f"{label}:error"].to_numpy(dtype=float)
            errors = np.abs(errors[np.isfinite(errors)])
            if not len(errors):
                continue
            rows.append(
                {
                    "run": label,
                    "part": part,
                    "cells": len(errors),
                    "rms_error": math.sqrt(float(np.mean(errors**2))),
                    "largest": float(errors.max()),
                    "within_1": int((errors <= 1).sum()),
                    "within_2": int((errors <= 2).sum()),
                }
            )
    return pd.DataFrame(rows)


def _row_name(controller: str, held_out: bool) -> str:
    """A controller's name in both tables, marked where a fit saw its row."""
    return controller + ("" if held_out else " (fitted)")


def markdown(comparison: pd.DataFrame, labels: Sequence[str]) -> str:
    """The comparison as Markdown: the table (each run's mean with its error over the paper's scale), then the
    summary."""
    lines = [
        "| controller | statistic | the paper | " + " | ".join(labels) + " |",
        "|---|---|---|" + "---|" * len(labels),
    ]
    for row in comparison.to_dict("records"):
        cells = [
            _row_name(row["controller"], row["held_out"]),
            LABELS[row["statistic"]],
            f"{row['paper']:g} ± {row['paper_ci']:g}",
        ]
        for label in labels:
            value, error = row[label], row[f"{label}:error"]
            cells.append("—" if math.isnan(value) else f"{value:.3g} ({error:+.1f})")
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "In parentheses: (ours − the paper's) over the paper's 95 % CI, or over half its last digit where it prints "
        "a CI of 0 (`runs/paper_table.py`). Rows marked fitted are those a fit saw; the others are held out.",
        "",
        "| run | part | cells | RMS error | largest | within 1 CI | within 2 CIs |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in summary(comparison, labels).to_dict("records"):
        lines.append(
            f"| {row['run']} | {row['part']} | {row['cells']} | {row['rms_error']:.1f} | {row['largest']:.1f} | "
            f"{row['within_1']} | {row['within_2']} |"
        )
    return "\n".join(lines)


def compact(comparison: pd.DataFrame, labels: Sequence[str]) -> str:
    """The comparison as one Markdown row per controller: each statistic's cell is the paper's mean, then each run's,
    separated by " / " (two decimals; "—" where a run lacks the controller). Its errors are `markdown`'s."""
    header = " / ".join(["the paper", *labels])
    lines = [
        f"| controller ({header}) | " + " | ".join(LABELS[s] for s in STATISTICS) + " |",
        "|---|" + "---|" * len(STATISTICS),
    ]
    for controller, rows in comparison.groupby("controller", sort=False):
        by_statistic = rows.set_index("statistic")
        cells = []
        for statistic in STATISTICS:
            row = by_statistic.loc[statistic]
            values = [row["paper"], *(row[label] for label in labels)]
            cells.append(" / ".join("—" if math.isnan(v) else f"{v:.2f}" for v in values))
        lines.append(f"| {_row_name(controller, rows.held_out.all())} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def fitted_rows(worlds: Sequence[str]) -> tuple[str, ...]:
    """The rows of Table 4 that the fits of these worlds saw (`worlds.FITTED_ROWS`)."""
    return tuple(dict.fromkeys(row for world in worlds for row in FITTED_ROWS.get(world, ())))


REFERENCE = "emotional"  # the row every contrast is taken from


def contrasts(tables: Sequence[pd.DataFrame], labels: Sequence[str]) -> pd.DataFrame:
    """One row per other controller of the paper's Table 4 and statistic: the paper's difference from the emotional
    controller and each run's, with each run's error over the paper's combined CI.

    Args:
        tables: each run's Table 4 (`report.table4`), in the order of `labels`.
        labels: a name for each run.

    Returns:
        Columns controller, statistic, paper (its difference), scale (√(CI² + CI_emotional²), each CI at least its
        floor), and per label `<label>` (the run's difference; NaN where it lacks either row) and `<label>:error`.

    Raises:
        ValueError: labels that are not one per table, or not distinct.
    """
    if len(tables) != len(labels) or len(set(labels)) != len(labels):
        raise ValueError(f"labels={list(labels)!r}: expected one distinct label per table ({len(tables)})")
    reference, reference_scale = PAPER_TABLE4[REFERENCE], scales(REFERENCE)
    rows = []
    for controller, row in PAPER_TABLE4.items():
        if controller == REFERENCE:
            continue
        scale = scales(controller)
        for statistic in STATISTICS:
            entry = {
                "controller": controller,
                "statistic": statistic,
                "paper": row[statistic][0] - reference[statistic][0],
                "scale": math.hypot(scale[statistic], reference_scale[statistic]),
            }
            for table, label in zip(tables, labels, strict=True):
                mine = table.set_index("controller")[statistic] if len(table) else pd.Series(dtype=float)
                value = (
                    float(mine[controller] - mine[REFERENCE])
                    if {controller, REFERENCE} <= set(mine.index)
                    else math.nan
                )
                entry[label], entry[f"{label}:error"] = value, (value - entry["paper"]) / entry["scale"]
            rows.append(entry)
    return pd.DataFrame(rows)


def contrasts_rms(table: pd.DataFrame, label: str) -> tuple[float, int]:
    """The RMS of a run's contrast errors over the paper's combined CIs, and how many contrasts it has."""
    errors = table[f"{label}:error"].to_numpy(dtype=float)
    errors = errors[np.isfinite(errors)]
    return (math.sqrt(float(np.mean(errors**2))) if len(errors) else math.nan), len(errors)


def contrasts_markdown(table: pd.DataFrame, labels: Sequence[str]) -> str:
    """The contrasts as Markdown: one row per controller, each statistic's cell the paper's difference, then each
    run's with its error in combined CIs; then each run's RMS."""
    lines = [
        "| controller − emotional | " + " | ".join(LABELS[s] for s in STATISTICS) + " |",
        "|---|" + "---|" * len(STATISTICS),
    ]
    for controller, rows in table.groupby("controller", sort=False):
        cells = []
        for row in rows.to_dict("records"):
            ours = [
                "—" if math.isnan(row[label]) else f"{row[label]:+.2f} ({row[f'{label}:error']:+.1f})"
                for label in labels
            ]
            cells.append(" / ".join([f"{row['paper']:+.2f}", *ours]))
        lines.append(f"| {controller} | " + " | ".join(cells) + " |")
    rms = "; ".join(
        f"{label} {contrasts_rms(table, label)[0]:.1f} over {contrasts_rms(table, label)[1]}" for label in labels
    )
    lines += [
        "",
        f"Each cell: the paper's difference / {' / '.join(labels)} (in parentheses: (ours − the paper's) over the "
        f"paper's combined CI of the difference). RMS of the errors, in combined CIs: {rms}.",
    ]
    return "\n".join(lines)
