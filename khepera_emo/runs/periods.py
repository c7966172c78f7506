"""A run's periods table (SPEC §10): the statistics it holds and the last half that Table 4 and the verdicts read.

One row per (controller, trial, period), as `experiment.load_periods` gives it. The report (`report`), the claims
(`claims`) and the sweep's table (`sweep_report`) all read it through these names.
"""

from __future__ import annotations

import numbers

import pandas as pd

STATISTICS = ("emotion", "events_pct", "energy", "collisions_pct", "distance")
"""The paper's five statistics (Table 4's columns)."""
EXTRA = ("deaths",)
"""Ours, reported beside them: deaths per period (a recharged robot's energy is not the paper's)."""
LABELS = {
    "emotion": "emotion",
    "events_pct": "events %",
    "energy": "energy",
    "collisions_pct": "collisions %",
    "distance": "distance",
    "deaths": "deaths",
}


def last_half(periods: pd.DataFrame) -> pd.DataFrame:
    """Each trial's mean of every statistic over the last half of its periods (periods 31–60 of 60)."""
    n_periods = int(periods["period"].max())
    half = periods[periods["period"] > n_periods // 2]
    columns = [c for c in (*STATISTICS, *EXTRA) if c in half]
    return half.groupby(["controller", "trial"], sort=False)[columns].mean().reset_index()


DISTANCE_INTERVAL = 100  # steps per bounding-box interval of the distance statistic (§3.5)


def check_period(period: int, steps: int) -> None:
    """The one rule for statistics periods: a positive multiple of the distance interval that divides the steps.

    Raises:
        ValueError: naming the period and what was expected.
    """
    whole = isinstance(period, numbers.Integral) and not isinstance(period, bool) and period > 0
    if not whole or period % DISTANCE_INTERVAL or steps % period:
        raise ValueError(f"period={period!r}: expected a multiple of {DISTANCE_INTERVAL} that divides steps={steps}")
