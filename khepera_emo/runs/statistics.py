"""Per-period statistics of learning trials (SPEC §10), accumulated for a batch of robots every step.

Per period of `period` steps and per robot:
    emotion: mean R_e; energy: mean E; deaths;
    distance: mean over 100-step intervals of (1/100)·√((x_max − x_min)² + (y_max − y_min)²), x, y in mm
        (an interval in which the robot was teleported after a death is left out);
    collisions_pct: % of steps in contact; collision_onsets: steps in contact after a step without;
    events_pct: % of steps on which the controller was triggered;
and the diagnostics the paper discusses: per behaviour the selections and the steps it drove; per dominant
emotion (neutral included) the steps; triggers by cause, and by the dominant emotion at the trigger and its cause
(§3.7: "triggered more often in adverse situations").

Every step's accounting is one compiled kernel (`_record`), robot by robot: it does the operations the numpy code
before it did, in the same order, so the statistics are the same bits; at a batch of one robot it took a tenth of a
step's time as numpy.
"""

from __future__ import annotations

import numba
import numpy as np

from khepera_emo.action_control import ACTIONS
from khepera_emo.behaviours import BEHAVIOURS
from khepera_emo.config import DOMINANT_NAMES
from khepera_emo.runs.periods import DISTANCE_INTERVAL
from khepera_emo.triggering import TriggerCause

MM_PER_M = 1000.0
CAUSE_NAMES = tuple(cause.name.lower() for cause in TriggerCause if cause != TriggerCause.NONE)
# The running sums, one row each, in this order (the rows of PeriodStatistics._sums).
SUMS = ("emotion", "energy", "collisions", "onsets", "events", "deaths")
_EMOTION, _ENERGY, _COLLISIONS, _ONSETS, _EVENTS, _DEATHS = range(len(SUMS))
_NEUTRAL = len(DOMINANT_NAMES) - 1  # the column of "no dominant emotion"


def trigger_kind_column(dominant: str, cause: str) -> str:
    """The periods column counting triggers with this dominant emotion at the trigger and this cause."""
    return f"triggers_by_{cause}_in_{dominant}"


@numba.njit(cache=True, nogil=True)
def _record(  # pragma: no cover - compiled
    energy,
    collision,
    emotion_reward,
    triggered,
    cause,
    behaviour,
    dominant,
    dead,
    xy,
    sums,
    was_colliding,
    behaviour_steps,
    selections,
    dominant_steps,
    causes,
    trigger_kinds,
    box_min,
    box_max,
    teleported,
):
    """One step's accounting of every robot (see `PeriodStatistics.record`), into the arrays given."""
    for r in range(energy.shape[0]):
        sums[_EMOTION, r] += emotion_reward[r]
        sums[_ENERGY, r] += energy[r]
        sums[_COLLISIONS, r] += 1.0 if collision[r] else 0.0
        sums[_ONSETS, r] += 1.0 if collision[r] and not was_colliding[r] else 0.0
        was_colliding[r] = collision[r]
        sums[_EVENTS, r] += 1.0 if triggered[r] else 0.0
        sums[_DEATHS, r] += 1.0 if dead[r] else 0.0
        behaviour_steps[r, behaviour[r]] += 1.0
        state = dominant[r] if dominant[r] >= 0 else _NEUTRAL
        dominant_steps[r, state] += 1.0
        if triggered[r]:
            selections[r, behaviour[r]] += 1.0
            causes[r, cause[r] - 1] += 1.0
            trigger_kinds[r, state, cause[r] - 1] += 1.0
        for axis in range(2):
            box_min[r, axis] = min(box_min[r, axis], xy[r, axis])
            box_max[r, axis] = max(box_max[r, axis], xy[r, axis])
        teleported[r] = teleported[r] or dead[r]


class PeriodStatistics:
    """Accumulates one period's statistics for N robots; `close()` returns them and starts the next period.

    Args:
        n_robots: N.
        period: steps per period (a multiple of 100, the distance interval).
    """

    CHOICES: tuple[str, ...] = BEHAVIOURS  # what a decision chooses among: its selections' and runs' columns

    def __init__(self, n_robots: int, period: int):
        if period < DISTANCE_INTERVAL or period % DISTANCE_INTERVAL:
            raise ValueError(f"period={period!r}: expected a positive multiple of {DISTANCE_INTERVAL} steps")
        self.n_robots = n_robots
        self.period = period
        self._step_in_interval = 0
        self._box_min = np.full((n_robots, 2), np.inf)
        self._box_max = np.full((n_robots, 2), -np.inf)
        self._teleported = np.zeros(n_robots, dtype=bool)
        self._was_colliding = np.zeros(n_robots, dtype=bool)
        self._clear()

    def _clear(self) -> None:
        n = self.n_robots
        self.steps = 0
        self._sums = np.zeros((len(SUMS), n))
        self._distance_sum = np.zeros(n)
        self._distance_count = np.zeros(n)
        self._selections = np.zeros((n, len(self.CHOICES)))
        self._behaviour_steps = np.zeros((n, len(self.CHOICES)))
        self._dominant_steps = np.zeros((n, len(DOMINANT_NAMES)))
        self._causes = np.zeros((n, len(CAUSE_NAMES)))
        self._trigger_kinds = np.zeros((n, len(DOMINANT_NAMES), len(CAUSE_NAMES)))

    def record(
        self,
        xy: np.ndarray,
        energy: np.ndarray,
        collision: np.ndarray,
        emotion_reward: np.ndarray,
        triggered: np.ndarray,
        cause: np.ndarray,
        behaviour: np.ndarray,
        dominant: np.ndarray,
        dead: np.ndarray,
    ) -> None:
        """Adds one control step of every robot.

        Args:
            xy: (N, 2) position at the end of the step, m.
            energy: (N,) E at the end of the step.
            collision: (N,) in contact on this step.
            emotion_reward: (N,) R_e on this step.
            triggered: (N,) the controller ran on this step.
            cause: (N,) TriggerCause of each trigger.
            behaviour: (N,) the behaviour that drove this step.
            dominant: (N,) the dominant emotion, −1 for none.
            dead: (N,) energy ran out on this step (the robot is teleported before the next).
        """
        _record(
            np.asarray(energy, dtype=float),
            np.asarray(collision, dtype=bool),
            np.asarray(emotion_reward, dtype=float),
            np.asarray(triggered, dtype=bool),
            np.asarray(cause, dtype=np.int64),
            np.asarray(behaviour, dtype=np.int64),
            np.asarray(dominant, dtype=np.int64),
            np.asarray(dead, dtype=bool),
            np.asarray(xy, dtype=float),
            self._sums,
            self._was_colliding,
            self._behaviour_steps,
            self._selections,
            self._dominant_steps,
            self._causes,
            self._trigger_kinds,
            self._box_min,
            self._box_max,
            self._teleported,
        )
        self._step_in_interval += 1
        self.steps += 1
        if self._step_in_interval == DISTANCE_INTERVAL:
            extent = (self._box_max - self._box_min) * MM_PER_M
            distance = np.hypot(extent[:, 0], extent[:, 1]) / DISTANCE_INTERVAL
            keep = ~self._teleported
            self._distance_sum[keep] += distance[keep]
            self._distance_count[keep] += 1
            self._box_min[:] = np.inf
            self._box_max[:] = -np.inf
            self._teleported[:] = False
            self._step_in_interval = 0

    def close(self) -> dict[str, np.ndarray]:
        """The period's statistics, one value per robot, then starts a new period.

        Returns:
            Columns of equal length N: emotion, events_pct, energy, collisions_pct, collision_onsets,
            distance, deaths, and diagnostics (selections_<behaviour>, run_length_<behaviour> in steps,
            dominant_<emotion>_pct, triggers_<cause>).
        """
        if self.steps == 0:
            raise RuntimeError("close() on a period without steps")
        steps, sums = self.steps, dict(zip(SUMS, self._sums, strict=True))
        columns = {
            "emotion": sums["emotion"] / steps,
            "events_pct": 100.0 * sums["events"] / steps,
            "energy": sums["energy"] / steps,
            "collisions_pct": 100.0 * sums["collisions"] / steps,
            "collision_onsets": sums["onsets"].copy(),
            "distance": np.divide(
                self._distance_sum,
                self._distance_count,
                out=np.full(self.n_robots, np.nan),
                where=self._distance_count > 0,
            ),
            "deaths": sums["deaths"].copy(),
        }
        for b, name in enumerate(self.CHOICES):
            selections = self._selections[:, b]
            columns[f"selections_{name}"] = selections.copy()
            columns[f"run_length_{name}"] = np.divide(
                self._behaviour_steps[:, b], selections, out=np.full(self.n_robots, np.nan), where=selections > 0
            )
        for e, name in enumerate(DOMINANT_NAMES):
            columns[f"dominant_{name}_pct"] = 100.0 * self._dominant_steps[:, e] / steps
        for c, name in enumerate(CAUSE_NAMES):
            columns[f"triggers_{name}"] = self._causes[:, c].copy()
        for e, emotion in enumerate(DOMINANT_NAMES):
            for c, name in enumerate(CAUSE_NAMES):
                columns[trigger_kind_column(emotion, name)] = self._trigger_kinds[:, e, c].copy()
        self._clear()
        return columns


class ActionPeriodStatistics(PeriodStatistics):
    """The same statistics for action-level controllers (`action_control`): selections and runs per action."""

    CHOICES = ACTIONS
