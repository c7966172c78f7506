"""What a claim of the ledger is judged on (docs/model.md §10): a run's periods, the paper's own Table 4, or the null
control, a run's periods with a random coordinator in every learner's place.

Every judge reads the same `Evidence`: each controller's trials' last-half means (`late`) and, where the source has
them, every period (`periods`, for the tests that need a trial's start, its trend or its trigger counts). Table 4
gives last-half means only, as means and 95 % CIs over 30 trials; its trials here are 30 values per cell with
exactly that mean and the standard deviation its CI implies, so that every test of Welch's kind gives on them what it
gives on the paper's summary numbers.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np
import pandas as pd
from scipy import stats

from khepera_emo.compared_controllers import CONTROLLERS, random_baseline
from khepera_emo.runs.paper_table import FLOORS, PAPER_TABLE4
from khepera_emo.runs.periods import STATISTICS, last_half

PAPER_TRIALS = 30  # the paper's trials per controller (§3.5)
RUN, PAPER, NULL = "run", "Table 4", "null control"  # the three sources of the ledger's three columns


@dataclasses.dataclass(frozen=True)
class Evidence:
    """The data one column of the ledger judges.

    Attributes:
        source: RUN, PAPER or NULL.
        late: controller → one row per trial: its mean of every statistic over the last half of its periods.
        periods: every period of every trial (one row per controller, trial and period), or None where the source
            has the last half's means only (Table 4).
    """

    source: str
    late: Mapping[str, pd.DataFrame]
    periods: pd.DataFrame | None = None

    def missing(self, *controllers: str) -> list[str]:
        """The named controllers this evidence lacks."""
        return [c for c in controllers if c not in self.late]

    def paper_controllers(self) -> list[str]:
        """The paper's five controllers (Table 3) that this evidence holds, in its order."""
        return [c for c in self.late if c in CONTROLLERS and CONTROLLERS[c].paper]

    def controller_periods(self, controller: str, last_half_only: bool = False) -> pd.DataFrame:
        """A controller's periods (its last half's only, if asked); raises a ValueError without periods."""
        if self.periods is None:
            raise ValueError(f"{self.source} holds no periods")
        rows = self.periods[self.periods.controller == controller]
        return rows[rows.period > int(self.periods.period.max()) // 2] if last_half_only else rows

    def start(self, controller: str) -> pd.DataFrame:
        """Each trial's mean of every statistic over the first tenth of its periods (at least one), in the order of
        `late[controller]`'s trials."""
        rows = self.controller_periods(controller)
        first = rows[rows.period <= max(1, int(self.periods.period.max()) // 10)]
        means = first.groupby("trial", sort=False)[list(STATISTICS)].mean()
        return means.loc[self.late[controller].trial.to_numpy()].reset_index()


def baseline_of(controller: str, present: list[str]) -> str | None:
    """The random coordinator a controller is judged against: the one at its own triggers and level, or `random`
    where the run has none there (a run made before `random-interval` existed); None without either."""
    return random_baseline(controller, present) or ("random" if "random" in present else None)


def from_periods(periods: pd.DataFrame) -> Evidence:
    """A run's evidence: its periods and each trial's last-half means."""
    late = last_half(periods)
    return Evidence(RUN, {c: late[late.controller == c] for c in late.controller.unique()}, periods)


def null_control(periods: pd.DataFrame) -> Evidence:
    """The null control: every controller that learns replaced by the random coordinator at its own triggers and
    level (`controllers.random_baseline`), relabelled as that controller's. The trials of each random coordinator
    are dealt out in turn (trial by trial, in order) among itself and every learner it stands in for, so that no two
    controllers of the null control share a trial: a comparison of two learners there is one of two independent
    samples of the same non-learner, never of a sample with itself. A learner whose random coordinator the run lacks
    is left out (its claims are then undecided here, or judged on the rest where they are about each learner)."""
    present = list(periods.controller.unique())
    stands_in: dict[str, list[str]] = {}  # a random coordinator → itself, then the learners it replaces
    for controller in present:
        spec = CONTROLLERS.get(controller)
        if spec is None or not spec.learning:
            stands_in.setdefault(controller, []).insert(0, controller)
        elif baseline := random_baseline(controller, present):
            stands_in.setdefault(baseline, []).append(controller)
    tables = []
    for source, takers in stands_in.items():
        rows = periods[periods.controller == source]
        trials = sorted(rows.trial.unique())
        for k, taker in enumerate(takers):
            mine = trials[k :: len(takers)]
            tables.append(rows[rows.trial.isin(mine)].assign(controller=taker))
    if not tables:  # no controller with a random coordinator: nothing to judge
        return Evidence(NULL, {}, periods.iloc[:0])
    return dataclasses.replace(from_periods(pd.concat(tables, ignore_index=True)), source=NULL)


def _standard_sample(n: int) -> np.ndarray:
    """n values of mean 0 and sample standard deviation 1 (the normal's quantiles at (i + ½)/n, standardised)."""
    z = stats.norm.ppf((np.arange(n) + 0.5) / n)
    return (z - z.mean()) / z.std(ddof=1)


def table4(table: Mapping[str, Mapping[str, tuple[float, float]]] = PAPER_TABLE4, n: int = PAPER_TRIALS) -> Evidence:
    """The paper's own Table 4 as evidence: per controller and statistic, n trial values with the cell's mean and the
    standard deviation its 95 % CI implies (CI × √n / t₀.₉₇₅(n − 1); a CI printed 0.0 taken at its floor, half the
    table's last digit, `paper_table.FLOORS`: the widest it can be). Deaths are not in the table (NaN)."""
    z, t = _standard_sample(n), stats.t.ppf(0.975, n - 1)
    late = {}
    for controller, cells in table.items():
        columns = {s: mean + z * max(ci, FLOORS[s]) * math.sqrt(n) / t for s, (mean, ci) in cells.items()}
        late[controller] = pd.DataFrame(
            {"controller": controller, "trial": np.arange(n), **columns, "deaths": np.full(n, np.nan)}
        )
    return Evidence(PAPER, late)
