"""The period statistics' compiled accounting (`statistics._record`) against the numpy code it replaced, bit for bit,
and the triggers counted by the dominant emotion at the trigger and its cause (§3.7's "adverse situations")."""

from __future__ import annotations

import numpy as np

from khepera_emo.config import DOMINANT_NAMES
from khepera_emo.runs.statistics import CAUSE_NAMES, PeriodStatistics, trigger_kind_column


class NumpyPeriodStatistics(PeriodStatistics):
    """The numpy accounting of before the kernel (commit 2096dad), kept as the kernel's reference."""

    def record(self, xy, energy, collision, emotion_reward, triggered, cause, behaviour, dominant, dead):
        rows = np.arange(self.n_robots)
        sums = self._sums  # rows: emotion, energy, collisions, onsets, events, deaths
        sums[0] += emotion_reward
        sums[1] += energy
        sums[2] += collision
        sums[3] += collision & ~self._was_colliding
        self._was_colliding = collision.copy()
        sums[4] += triggered
        sums[5] += dead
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
        if self._step_in_interval == 100:
            extent = (self._box_max - self._box_min) * 1000.0
            distance = np.hypot(extent[:, 0], extent[:, 1]) / 100
            keep = ~self._teleported
            self._distance_sum[keep] += distance[keep]
            self._distance_count[keep] += 1
            self._box_min[:] = np.inf
            self._box_max[:] = -np.inf
            self._teleported[:] = False
            self._step_in_interval = 0


def _step(rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    return {
        "xy": rng.normal(size=(n, 2)),
        "energy": rng.random(n),
        "collision": rng.random(n) < 0.3,
        "emotion_reward": rng.normal(size=n),
        "triggered": rng.random(n) < 0.2,
        "cause": rng.integers(1, len(CAUSE_NAMES) + 1, n),
        "behaviour": rng.integers(0, 3, n),
        "dominant": rng.integers(-1, 4, n),
        "dead": rng.random(n) < 0.01,
    }


def test_the_kernel_accounts_as_the_numpy_code_did():
    rng = np.random.default_rng(0)
    kernel, numpy = PeriodStatistics(7, 200), NumpyPeriodStatistics(7, 200)
    for _ in range(3):
        for _ in range(200):
            step = _step(rng, 7)
            kernel.record(**step)
            numpy.record(**step)
        got, expected = kernel.close(), numpy.close()
        for name, value in expected.items():
            if not name.startswith("triggers_by_"):  # new with the kernel: the numpy code did not count them
                np.testing.assert_array_equal(got[name], value, err_msg=name)


def test_triggers_are_counted_by_the_dominant_emotion_at_them_and_their_cause():
    rng = np.random.default_rng(1)
    statistics = PeriodStatistics(5, 100)
    steps = [_step(rng, 5) for _ in range(100)]
    for step in steps:
        statistics.record(**step)
    columns = statistics.close()
    for cause in CAUSE_NAMES:  # over the dominant emotions, each cause's own count
        total = sum(columns[trigger_kind_column(e, cause)] for e in DOMINANT_NAMES)
        np.testing.assert_array_equal(total, columns[f"triggers_{cause}"])
    fear = DOMINANT_NAMES.index("fear")
    expected = sum(
        ((s["dominant"] == fear) & s["triggered"] & (s["cause"] == CAUSE_NAMES.index("dominant") + 1)) for s in steps
    )
    np.testing.assert_array_equal(columns[trigger_kind_column("fear", "dominant")], expected)
    neutral = sum((s["dominant"] < 0) & s["triggered"] for s in steps)
    in_neutral = sum(columns[trigger_kind_column("neutral", cause)] for cause in CAUSE_NAMES)
    np.testing.assert_array_equal(in_neutral, neutral)
