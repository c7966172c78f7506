"""The compiled `EventDetector.update` gives what the numpy code it replaced gave, bit for bit.

`reference_update` below is that numpy code (triggering.py before the kernel), kept as the oracle.
"""

from __future__ import annotations

import types

import numpy as np

from khepera_emo.config import LITERAL_LEARNER, learner_config
from khepera_emo.triggering import EventDetector


def reference_update(det, d, x, force=None):
    """The numpy update on a plain copy `det` of a detector's record; returns (triggered, cause)."""
    neutral = d < 0
    x = np.where(neutral, 0.0, x)
    start = ~det._started
    since = det._since + 1  # k
    changed = d != det._prev_dominant  # (a)
    deviation = np.abs(x - det._mean)
    sigma = np.sqrt(det._m2 / det._count)  # ddof = 0
    jump = (deviation > det._tol) & (deviation > det._alpha * sigma) & ~neutral & ~changed  # (b)
    limit = since >= det._max  # (c)
    interval = since >= det._every  # interval-triggered
    cause = np.where(
        det._event,
        np.where(changed, 1, np.where(jump, 2, np.where(limit, 3, 0))),
        np.where(interval, 4, 0),
    )
    if force is not None:
        cause = np.where(det._check_mask("force", force), 6, cause)
    cause = np.where(start, 5, cause).astype(np.int8)
    triggered = cause != 0

    # The record: restart at a trigger with this step's value, else add the value (Welford).
    count = np.where(triggered, 1.0, det._count + 1.0)
    delta = x - det._mean
    mean = np.where(triggered, x, det._mean + delta / count)
    det._m2 = np.where(triggered, 0.0, det._m2 + delta * (x - mean))
    det._count, det._mean = count, mean
    det._since = np.where(triggered, 0, since)
    det._prev_dominant = d.astype(np.int64)
    det._started = np.ones(len(d), dtype=bool)
    return triggered, cause


def test_the_kernel_updates_as_the_numpy_code_did():
    rng = np.random.default_rng(4)
    n = 2000
    modes = np.where(rng.random(n) < 0.7, "event", "interval")
    # The numpy code predates test (b)'s minimum record: the paper-literal learner's record of 1 is its behaviour.
    detector = EventDetector(n, modes, config=learner_config(LITERAL_LEARNER), max_interval=60, fixed_interval=35)
    fields = ("_started", "_prev_dominant", "_since", "_count", "_mean", "_m2")
    copy = types.SimpleNamespace(
        **{name: getattr(detector, name).copy() for name in fields},
        _event=detector._event,
        _tol=detector._params.tol,
        _alpha=detector._params.alpha,
        _max=detector._params.max_interval,
        _every=detector._params.every,
        _check_mask=lambda name, mask: mask,
    )
    dominant = rng.integers(-1, 4, n)
    causes = set()
    for step in range(300):
        # Mostly steady emotions with small noise, now and then a change, a jump or a death (force).
        switch = rng.random(n) < 0.02
        dominant = np.where(switch, rng.integers(-1, 4, n), dominant)
        intensity = np.clip(0.5 + 0.02 * rng.standard_normal(n) + (rng.random(n) < 0.01) * 0.3, 0.0, 1.0)
        force = rng.random(n) < 0.005 if step % 2 else None
        if step % 50 == 49:
            mask = rng.random(n) < 0.1
            detector.reset(mask)
            copy._started = copy._started & ~mask
            for name, value in (("_prev_dominant", -1), ("_since", 0), ("_count", 1.0), ("_mean", 0.0), ("_m2", 0.0)):
                setattr(copy, name, np.where(mask, value, getattr(copy, name)))
        got = detector.update(dominant, intensity, force=force)
        expected = reference_update(copy, dominant, intensity, force)
        np.testing.assert_array_equal(got[0], expected[0], err_msg=f"triggered at step {step}")
        np.testing.assert_array_equal(got[1], expected[1], err_msg=f"cause at step {step}")
        for name in fields:
            np.testing.assert_array_equal(getattr(detector, name), getattr(copy, name), err_msg=f"{name}, step {step}")
        causes |= set(got[1].tolist())
    assert causes == {0, 1, 2, 3, 4, 5, 6}
