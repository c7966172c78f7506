"""Control triggering (SPEC §8): when the adaptive controller runs — at emotion events or at fixed intervals.

Batched over robots like the emotion model it listens to: `EventDetector.update` takes each robot's dominant
emotion and its intensity (`emotion.EmotionState`) once per control step and says which robots trigger, and why
(`TriggerCause`). The controller (`controller.Coordinator`) and Coordinate-v0 (`gym.CoordinateEnv`) use it.

    det = EventDetector(N, mode="event")            # or "interval", or one mode per robot
    triggered, cause = det.update(state.dominant, state.dominant_intensity)
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numba
import numpy as np

from khepera_emo import config as _config
from khepera_emo.config import ControllerConfig
from khepera_emo.emotion import NONE

__all__ = ["EventDetector", "TriggerCause"]


class TriggerCause(enum.IntEnum):
    """Why ``EventDetector.update`` triggered a robot (0 when it did not).

    When several hold on one step the first in this order is reported: START, FORCED, DOMINANT, INTENSITY,
    LIMIT (INTERVAL is the only cause of an interval-triggered robot besides START and FORCED).
    """

    NONE = 0
    DOMINANT = 1  # (a) the dominant emotion changed, neutral included
    INTENSITY = 2  # (b) the dominant emotion's intensity left its record's mean by > tolerance and > α·σ
    LIMIT = 3  # (c) max_interval steps since the last trigger
    INTERVAL = 4  # interval-triggered: fixed_interval steps since the last trigger
    START = 5  # the first update of a trial (after construction or reset)
    FORCED = 6  # the caller forced it (e.g. after a death)


def _parse_mode(mode: Any, n: int) -> np.ndarray:
    """'event' / 'interval' / bool (True = event), one for all or one per robot → (n,) bool (True = event)."""
    names = {"event": True, "interval": False}
    if isinstance(mode, str):
        if mode not in names:
            raise ValueError(f"mode={mode!r}: expected 'event' or 'interval'")
        return np.full(n, names[mode])
    array = np.asarray(mode)
    if array.dtype == np.bool_:
        flags = array
    elif array.dtype.kind in "UO":
        flat = [str(m) for m in array.ravel()]
        unknown = sorted(set(flat) - set(names))
        if unknown:
            raise ValueError(f"mode: unknown value(s) {unknown}; expected 'event' or 'interval'")
        flags = np.array([names[m] for m in flat], dtype=bool).reshape(array.shape)
    else:
        raise ValueError(f"mode={mode!r}: expected 'event'/'interval', a bool, or one of those per robot")
    if flags.ndim == 0:
        return np.full(n, bool(flags))
    if flags.shape != (n,):
        raise ValueError(f"mode: expected one value or {n} (one per robot), got shape {flags.shape}")
    return flags.copy()


class DetectorParams(NamedTuple):
    """The controller's constants the detector's kernel reads (ControllerConfig's event_tolerance, event_sigmas,
    max_interval, fixed_interval and min_record)."""

    tol: float
    alpha: float
    max_interval: int
    every: int
    min_record: float

    @classmethod
    def of(cls, config: ControllerConfig) -> DetectorParams:
        """The record of a ControllerConfig, typed for the compiled kernel."""
        return cls(
            float(config.event_tolerance),
            float(config.event_sigmas),
            int(config.max_interval),
            int(config.fixed_interval),
            float(config.min_record),
        )


class EventDetector:
    """Decides, every control step and for every robot, whether the adaptive controller runs (SPEC §8).

    ``update`` is called once per control step. Per robot, with k the number of updates since its last
    trigger (k = 0 on the trigger's own step):

    - **start**: the first update after construction or ``reset`` always triggers (cause START): the
      controller needs a trigger on step 1 of a trial to choose its first behaviour (SPEC §7: no learning
      update at that trigger). So a trial's first trigger is on its step 1.
    - **forced**: a robot whose ``force`` entry is True triggers (cause FORCED). This is the one to use after
      a death (SPEC §2: a new behaviour is selected at once, but it is not a new trial, so the controller
      still learns); it restarts the robot exactly as a reset would, but reports FORCED, not START. Use
      ``reset`` for a new trial.
    - **event mode** triggers when
      (a) the dominant emotion differs from the previous step's, neutral (-1) included (DOMINANT);
      (b) the robot is not neutral, the dominant emotion did not change, and the current intensity x
      satisfies ``|x − μ| > event_tolerance`` and ``|x − μ| > event_sigmas · σ``, where μ and σ (population,
      ddof = 0) are over the record: the dominant intensities from the last trigger's step (included) to the
      previous step (included). The current value joins the record after the test. With one value in the
      record, σ = 0 and only the tolerance matters (INTENSITY); with ``min_record`` = m > 1, (b) waits until the
      record holds m values;
      (c) k reaches ``max_interval`` (10,000): the trigger after one on step t is at step t + 10,000 at the
      latest (LIMIT).
    - **interval mode** triggers when k reaches ``fixed_interval`` (35): steps t, t + 35, t + 70, ... after
      a trigger on step t (INTERVAL). Dominant emotion and intensity are ignored.
    - Any trigger restarts the robot: k = 0 and the record becomes this step's value alone.

    The record is kept as running moments (Welford: count, mean, sum of squared deviations), so an update
    costs the same whatever the record's length.

    With ``event_test`` "trend" (beyond the paper), test (b) measures x against the record's least-squares line
    over its steps 0 … n − 1 extrapolated to step n, and σ is the residuals' (ddof = 0): a record that rises or
    falls steadily is expected, a value off its course is an event. The line needs one more running sum,
    Σ t · x (the others follow from the count, the mean and the squared deviations).

    Args:
        n_robots: batch size N.
        mode: 'event' or 'interval' for every robot, or one per robot (a sequence of those names, or a
            boolean array with True for event-triggered).
        config: thresholds and intervals (``event_tolerance``, ``event_sigmas``, ``max_interval``,
            ``fixed_interval``); None for the defaults.
        **overrides: replace fields of ``config``.

    Raises:
        ValueError: bad n_robots, mode or parameters.
    """

    def __init__(
        self,
        n_robots: int,
        mode: str | bool | Sequence[str] | np.ndarray = "event",
        config: ControllerConfig | None = None,
        **overrides: Any,
    ):
        if not isinstance(n_robots, (int, np.integer)) or isinstance(n_robots, bool) or n_robots < 1:
            raise ValueError(f"n_robots={n_robots!r}: expected an integer >= 1")
        base = ControllerConfig() if config is None else config
        if not isinstance(base, ControllerConfig):
            raise ValueError(f"config={base!r}: expected a ControllerConfig or None")
        self.config: ControllerConfig = _config.replace_checked(base, overrides) if overrides else base
        self._n = int(n_robots)
        self._event = _parse_mode(mode, self._n)
        self._event.flags.writeable = False
        self._params = DetectorParams.of(self.config)
        n = self._n
        self._started = np.zeros(n, dtype=bool)
        self._prev_dominant = np.full(n, NONE, dtype=np.int64)
        self._since = np.zeros(n, dtype=np.int64)  # k
        self._count = np.ones(n)  # record length, as float for the divisions
        self._mean = np.zeros(n)
        self._m2 = np.zeros(n)  # Σ (x − mean)², Welford
        # Σ t · x over the record, t = 0 … n − 1 (event_test "trend" only; None keeps the paper's state as it was).
        self._sum_tx = np.zeros(n) if self.config.event_test == "trend" else None

    @property
    def n_robots(self) -> int:
        """Batch size N."""
        return self._n

    @property
    def event_mode(self) -> np.ndarray:
        """(N,) bool, True where the robot is event-triggered, False where interval-triggered (read-only)."""
        return self._event

    @property
    def steps_since_trigger(self) -> np.ndarray:
        """(N,) int, k: updates since each robot's last trigger (0 right after one)."""
        return self._since.copy()

    @property
    def record_count(self) -> np.ndarray:
        """(N,) int, how many values the record holds (the trigger step's value and those after it)."""
        return self._count.astype(np.int64)

    @property
    def record_mean(self) -> np.ndarray:
        """(N,) float, μ of the record."""
        return self._mean.copy()

    @property
    def record_std(self) -> np.ndarray:
        """(N,) float, σ of the record (population, ddof = 0)."""
        return np.sqrt(self._m2 / self._count)

    def reset(self, mask: Any = None) -> None:
        """Restarts robots (a new trial, or a death): their next update triggers with cause START.

        Args:
            mask: None for every robot, else a boolean array of shape (N,).
        """
        if mask is None:
            mask = np.ones(self._n, dtype=bool)
        mask = self._check_mask("mask", mask)
        self._started = self._started & ~mask
        self._prev_dominant = np.where(mask, NONE, self._prev_dominant)
        self._since = np.where(mask, 0, self._since)
        self._count = np.where(mask, 1.0, self._count)
        self._mean = np.where(mask, 0.0, self._mean)
        self._m2 = np.where(mask, 0.0, self._m2)
        if self._sum_tx is not None:
            self._sum_tx = np.where(mask, 0.0, self._sum_tx)

    def _check_mask(self, name: str, mask: Any) -> np.ndarray:
        mask = np.asarray(mask)
        if mask.dtype != np.bool_ or mask.shape != (self._n,):
            raise ValueError(
                f"{name}: expected a boolean array of shape ({self._n},), got dtype {mask.dtype}, shape {mask.shape}"
            )
        return mask

    def update(
        self, dominant: Any, intensity: Any, *, force: Any = None, validate: bool = True
    ) -> tuple[np.ndarray, np.ndarray]:
        """Takes one control step's dominant emotion and its intensity; says which robots trigger and why.

        Args:
            dominant: (N,) int, the dominant emotion per robot, -1 for none (``EmotionState.dominant``).
            intensity: (N,) float, the dominant emotion's intensity (``EmotionState.dominant_intensity``);
                ignored where ``dominant`` is -1 (it may be anything there, NaN included).
            force: None, or (N,) bool: True triggers that robot now (cause FORCED), e.g. after a death.
            validate: check that ``intensity`` is finite where a robot has a dominant emotion.

        Returns:
            ``(triggered, cause)``: (N,) bool, and (N,) int8 holding ``TriggerCause`` values (0 = none).

        Raises:
            ValueError: wrong shapes or dtypes, or (with validate) a non-finite intensity.
        """
        n = self._n
        d = np.asarray(dominant)
        x = np.asarray(intensity, dtype=np.float64)
        if n == 1:
            d, x = d.reshape(-1), x.reshape(-1)
        if d.shape != (n,) or d.dtype.kind not in "iu":
            raise ValueError(f"dominant: expected integers of shape ({n},), got dtype {d.dtype}, shape {d.shape}")
        if x.shape != (n,):
            raise ValueError(f"intensity: expected shape ({n},), got {x.shape}")
        neutral = d < 0
        x = np.where(neutral, 0.0, x)  # a neutral robot's value is never tested (b) nor kept past (a)
        if validate and not np.isfinite(x).all():
            raise ValueError(f"intensity: not finite at robot(s) {np.flatnonzero(~np.isfinite(x))[:5].tolist()}")

        cause = np.empty(n, dtype=np.int8)
        forced = self._check_mask("force", force) if force is not None else np.zeros(n, dtype=bool)
        _update(
            d,
            x,
            forced,
            self._event,
            self._params,
            self._started,
            self._prev_dominant,
            self._since,
            self._count,
            self._mean,
            self._m2,
            self._sum_tx is not None,
            _NO_TREND if self._sum_tx is None else self._sum_tx,
            cause,
        )
        triggered = cause != 0
        return triggered, cause


@numba.njit(cache=True, nogil=True)
def _update(  # pragma: no cover - compiled
    dominant,
    intensity,
    forced,
    event,
    params,
    started,
    prev_dominant,
    since,
    count,
    mean,
    m2,
    trend,
    sum_tx,
    cause,
):
    """`EventDetector.update` robot by robot: writes each robot's cause and advances its record in place (the
    arithmetic of the numpy code it replaced, in its order: tests/test_detector_kernel.py). With `trend` (event_test
    "trend", beyond the paper) test (b) measures against the record's line, and `sum_tx` holds each Σ t · x.
    `params`: the controller's constants (`DetectorParams`)."""
    tol, alpha, max_interval, every, min_record = params
    for r in range(dominant.shape[0]):
        neutral = dominant[r] < 0
        x = intensity[r]  # 0 where neutral (`update` sets it)
        k = since[r] + 1
        changed = dominant[r] != prev_dominant[r]  # (a)
        n = count[r]
        if trend:
            # The least-squares line x ≈ mean + slope · (t − t̄) over t = 0 … n − 1: Σ (t − t̄)² = n (n² − 1) / 12,
            # Σ (t − t̄)(x − mean) = Σ t x − n t̄ mean; σ is the residuals' (ddof = 0).
            t_bar = 0.5 * (n - 1.0)
            s_tx = sum_tx[r] - n * t_bar * mean[r]
            slope = s_tx / (n * (n * n - 1.0) / 12.0) if n > 1.0 else 0.0
            sigma = math.sqrt(max(m2[r] - slope * s_tx, 0.0) / n)
            deviation = abs(x - (mean[r] + slope * (n - t_bar)))  # against the line at step n
        else:
            deviation = abs(x - mean[r])
            sigma = math.sqrt(m2[r] / count[r])  # ddof = 0
        jump = deviation > tol and deviation > alpha * sigma and not neutral and not changed  # (b)
        jump = jump and n >= min_record  # a record too short to tell a jump from its noise: no (b)
        if event[r]:
            c = DOMINANT if changed else (INTENSITY if jump else (LIMIT if k >= max_interval else 0))  # (c)
        else:
            c = INTERVAL if k >= every else 0
        if forced[r]:
            c = FORCED
        if not started[r]:
            c = START
        cause[r] = c
        # The record: restart at a trigger with this step's value, else add the value (Welford).
        triggered = c != 0
        new_n = 1.0 if triggered else count[r] + 1.0
        delta = x - mean[r]
        new_mean = x if triggered else mean[r] + delta / new_n
        m2[r] = 0.0 if triggered else m2[r] + delta * (x - new_mean)
        if trend:
            sum_tx[r] = 0.0 if triggered else sum_tx[r] + n * x  # x is the record's value at t = n
        count[r], mean[r] = new_n, new_mean
        since[r] = 0 if triggered else k
        prev_dominant[r] = dominant[r]
        started[r] = True


_NO_TREND = np.zeros(0)  # the kernel's Σ t · x when test (b) is the paper's (never read)

DOMINANT, INTENSITY, LIMIT, INTERVAL, START, FORCED = (
    int(TriggerCause.DOMINANT),
    int(TriggerCause.INTENSITY),
    int(TriggerCause.LIMIT),
    int(TriggerCause.INTERVAL),
    int(TriggerCause.START),
    int(TriggerCause.FORCED),
)
