"""A run's periods table (SPEC §10): the statistics it holds and the last half that Table 4 and the verdicts read.

One row per (controller, trial, period), as `experiment.load_periods` gives it. The report (`report`), the claims
(`claims`) and the sweep's table (`sweep_report`) all read it through these names.
"""

from __future__ import annotations

import math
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
PERIODS = 60  # the paper's periods per trial (§3.5: 60 of 50,000 steps)


def check_period(period: int, steps: int) -> None:
    """The one rule for statistics periods: a positive multiple of the distance interval that divides the steps.

    Raises:
        ValueError: naming the period and what was expected.
    """
    whole = isinstance(period, numbers.Integral) and not isinstance(period, bool) and period > 0
    if not whole or period % DISTANCE_INTERVAL or steps % period:
        raise ValueError(f"period={period!r}: expected a multiple of {DISTANCE_INTERVAL} that divides steps={steps}")


def default_period(steps: int, option: str = "--steps") -> int:
    """The period a run of `steps` steps takes when none is given: the multiple of 100 that divides the steps and
    makes the number of periods closest to the paper's 60 (the more periods on a tie).

    1,000,000 steps: 20,000 (50 periods; 16,600, a 60th rounded down, does not divide them); 300,000: 5,000 (60).

    Args:
        steps: control steps per trial.
        option: how the caller's user names the steps in an error message ("--steps" on the command line).

    Raises:
        ValueError: the steps are not a positive multiple of 100, naming `option`.
    """
    whole = isinstance(steps, numbers.Integral) and not isinstance(steps, bool) and steps > 0
    if not whole or steps % DISTANCE_INTERVAL:
        raise ValueError(
            f"{option}={steps!r}: expected a positive multiple of {DISTANCE_INTERVAL} (the distance statistic's "
            f"{DISTANCE_INTERVAL}-step intervals)"
        )
    intervals = steps // DISTANCE_INTERVAL
    roots = [n for n in range(1, math.isqrt(intervals) + 1) if intervals % n == 0]
    counts = {*roots, *(intervals // n for n in roots)}  # the period counts that divide the intervals evenly
    best = min(counts, key=lambda n: (abs(n - PERIODS), -n))
    return steps // best
