"""Per-period statistics of learning trials (SPEC §10), accumulated for a batch of robots every step.

Per period of `period` steps and per robot:
    emotion: mean R_e; energy: mean E; deaths;
    distance: mean over 100-step intervals of (1/100)·√((x_max − x_min)² + (y_max − y_min)²), x, y in mm
        (an interval in which the robot was teleported after a death is left out);
    collisions_pct: % of steps in contact; collision_onsets: steps in contact after a step without;
    events_pct: % of steps on which the controller was triggered;
and the diagnostics the paper discusses: per behaviour the selections and the steps it drove; per dominant
emotion (neutral included) the steps; triggers by cause.
"""

from __future__ import annotations

import numpy as np

from khepera_emo.behaviors import BEHAVIOURS
from khepera_emo.config import DOMINANT_NAMES
from khepera_emo.runs.periods import DISTANCE_INTERVAL
from khepera_emo.triggering import TriggerCause

MM_PER_M = 1000.0
CAUSE_NAMES = tuple(cause.name.lower() for cause in TriggerCause if cause != TriggerCause.NONE)


class PeriodStatistics:
    """Accumulates one period's statistics for N robots; `close()` returns them and starts the next period.

    Args:
        n_robots: N.
        period: steps per period (a multiple of 100, the distance interval).
    """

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
        self._sums = {name: np.zeros(n) for name in ("emotion", "energy", "collisions", "onsets", "events", "deaths")}
        self._distance_sum = np.zeros(n)
        self._distance_count = np.zeros(n)
        self._selections = np.zeros((n, len(BEHAVIOURS)))
        self._behaviour_steps = np.zeros((n, len(BEHAVIOURS)))
        self._dominant_steps = np.zeros((n, len(DOMINANT_NAMES)))
        self._causes = np.zeros((n, len(CAUSE_NAMES)))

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
        rows = np.arange(self.n_robots)
        sums = self._sums
        sums["emotion"] += emotion_reward
        sums["energy"] += energy
        sums["collisions"] += collision
        sums["onsets"] += collision & ~self._was_colliding
        self._was_colliding = collision.copy()
        sums["events"] += triggered
        sums["deaths"] += dead
        self._behaviour_steps[rows, behaviour] += 1
        self._selections[rows[triggered], behaviour[triggered]] += 1
        self._dominant_steps[rows, np.where(dominant >= 0, dominant, len(DOMINANT_NAMES) - 1)] += 1
        fired = cause[triggered].astype(int) - 1
        np.add.at(self._causes, (rows[triggered], fired), 1)

        np.minimum(self._box_min, xy, out=self._box_min)
        np.maximum(self._box_max, xy, out=self._box_max)
        self._teleported |= dead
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
        steps, sums = self.steps, self._sums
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
        for b, name in enumerate(BEHAVIOURS):
            selections = self._selections[:, b]
            columns[f"selections_{name}"] = selections.copy()
            columns[f"run_length_{name}"] = np.divide(
                self._behaviour_steps[:, b], selections, out=np.full(self.n_robots, np.nan), where=selections > 0
            )
        for e, name in enumerate(DOMINANT_NAMES):
            columns[f"dominant_{name}_pct"] = 100.0 * self._dominant_steps[:, e] / steps
        for c, name in enumerate(CAUSE_NAMES):
            columns[f"triggers_{name}"] = self._causes[:, c].copy()
        self._clear()
        return columns
