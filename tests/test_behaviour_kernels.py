"""The compiled behaviours (`behaviours._avoid_looks`, `behaviours._act`) give what the numpy code they replaced gave.

The functions below are that numpy code (behaviours.py before the kernels), kept as the oracle: over many steps of
many robots with random readings, behaviours and memories, the wheel commands and the memory must match bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from khepera_emo import behaviours as b
from khepera_emo.config import BehaviourConfig

# A tuning away from every default (each value still one the kernels take), so that a kernel reading a default where
# it should read its argument fails.
OTHER_TUNING = BehaviourConfig(
    light_threshold=0.1,
    proximity_threshold=8 / 1023,
    spin_rate=0.25,
    spin_lag=0.05,
    flee_stop=0.4,
    nearest_share=0.6,
    lit_weight=5.0,
    seek_spin_angle=50.0,
    seek_full_angle=5.0,
    seek_turn=3.0,
    seek_avoid=1.5,
    seek_lit=0.7,
    seek_tie=0.5,
    wall_target=0.6,
    wall_side=1.2,
    wall_diagonal=2.5,
    wall_front=2.0,
    wall_slow=1.2,
    wall_tie=2e-3,
)


def _terms(readings: np.ndarray, t: BehaviourConfig) -> np.ndarray:
    """(N, 16) readings → (8, N) linear terms of `_build_weights` under tuning t, exact whatever N."""
    # The readings less their thresholds, floored at 0, in units of b._READING_QUANTUM (whole numbers); the product
    # with the weights is then exact (see b._READING_QUANTUM), and scaling it by a power of 2 is exact too.
    compiled = b.compile_tuning(t)
    units = np.rint(np.maximum(readings - compiled.floor, 0.0) * (1.0 / b._READING_QUANTUM))
    return (compiled.weights @ units.T) * b._READING_QUANTUM


def _forward_and_turn(readings: np.ndarray, terms: np.ndarray, t: BehaviourConfig) -> np.ndarray:
    """(N, 16) readings and their `_terms` → (2, 2, N) forward speeds (row 0) and turns (row 1, positive: left) of
    seek light and wall following.

    Forward speeds are in [0, 1], turns in about [−4, 4], before `_wheels` scales them together.
    """
    n = len(readings)
    plan = np.empty((2, 2, n))
    # Seek light: each term over the total of its readings.
    per_total = 1.0 / np.maximum(terms[3], b._TINY)
    forward, turn, tie = terms[0:3] * per_total
    np.minimum(np.maximum(forward, 0.0), 1.0, out=plan[0, 0])
    np.add(turn, np.maximum(tie, 0.0), out=plan[1, 0])
    # … and, while it drives towards a light, away from the side where an obstacle that is not lit (a brick, not the
    # lamp) is near, so that it slides round a nest's corner instead of pushing against it from outside. In
    # proportion to its forward speed: spinning in place towards a light behind it needs no avoiding (a robot with
    # a brick beside it and the lamp behind it would otherwise dither between the two turns).
    proximity, light = readings[:, : b.N_SENSORS], readings[:, b.N_SENSORS :]
    unlit = np.maximum(proximity - t.proximity_threshold, 0.0) * np.maximum(1.0 - light / t.seek_lit, 0.0)
    sideways = np.zeros(n)
    for sensor in range(b.N_SENSORS):  # sensor by sensor: exact whatever the batch
        sideways += unlit[:, sensor] * b._SIN[sensor]
    plan[1, 0] -= t.seek_avoid * sideways * plan[0, 0]

    # Wall following: side = +1 for a wall on the left, −1 on the right, 0 for none seen by the six front sensors
    # (then the turn is 0 and the forward speed 1: full speed ahead on open floor).
    side = np.sign(terms[6])
    away = terms[4] + side * terms[5]  # u_left or u_right
    np.multiply(side, t.wall_side * t.wall_target - away, out=plan[1, 1])
    np.maximum(1.0 - terms[7], 0.0, out=plan[0, 1])
    return plan


def _nearest_bearing(proximity: np.ndarray, light: np.ndarray, t: BehaviourConfig) -> np.ndarray:
    """(M, 8) proximity and light readings → (M,) bearing of the nearest obstacle, rad off the heading (+: left).

    The readings of at least t.nearest_share of the highest one, each on its sensor's axis, averaged by weight: the
    nearest obstacle's direction, not that of everything in range. Where two obstacles are equally near (a lamp on one
    side, a brick of its nest on the other), the one that also lights its sensors wins: each weight is multiplied by
    1 + t.lit_weight · light. Written out sensor by sensor, so that a robot's bearing does not depend on the robots
    beside it, to the last bit.
    """
    weight = np.maximum(proximity - t.proximity_threshold, 0.0)
    weight = np.where(weight >= t.nearest_share * weight.max(axis=1, keepdims=True), weight, 0.0)
    weight = weight * (1.0 + t.lit_weight * np.maximum(light - t.light_threshold, 0.0))
    c = np.zeros(len(proximity))
    s = np.zeros(len(proximity))
    for sensor in range(b.N_SENSORS):
        c += weight[:, sensor] * b._COS[sensor]
        s += weight[:, sensor] * b._SIN[sensor]
    return np.arctan2(s, c)


def _avoid(readings: np.ndarray, memory: b.BehaviourMemory, rows: np.ndarray, t: BehaviourConfig) -> np.ndarray:
    """Avoid obstacles' wheel commands (len(rows), 2) for the listed robots, advancing their memory by one step.

    Args:
        readings: (N, 16) readings of all robots.
        memory: the memory of all N robots; only `rows` are read and changed.
        rows: indices of the robots driven by avoid obstacles this step.
        t: the behaviours' tuning.
    """
    proximity = readings[rows, : b.N_SENSORS]
    in_range = (proximity > t.proximity_threshold).any(axis=1)
    phase = memory.phase[rows]
    # LOOK with an obstacle in range: commit to the spin that puts its bearing straight behind (the shorter way;
    # left from dead ahead, where the bearing's angle is 0 and the spin ±π).
    commit = (phase == b.Phase.LOOK) & in_range
    bearing = _nearest_bearing(proximity, readings[rows, b.N_SENSORS :], t)
    spin = np.where(bearing > 0.0, bearing - np.pi, bearing + np.pi)  # in (−π, π]: left when positive
    steps = np.rint((np.abs(spin) + t.spin_lag) / t.spin_rate).astype(np.int64)
    steps = np.where(np.abs(spin) * 2.0 < t.spin_rate, 0, steps)  # already behind, within half a step's turn
    memory.spin_steps[rows] = np.where(commit, steps, memory.spin_steps[rows])
    memory.spin_direction[rows] = np.where(commit, np.where(spin >= 0.0, 1, -1), memory.spin_direction[rows])
    phase = np.where(commit, b.Phase.SPIN, phase)
    # A spin of 0 steps left becomes the flee; a flee out of range, or close to something ahead, is done.
    spin_steps = memory.spin_steps[rows]
    phase = np.where((phase == b.Phase.SPIN) & (spin_steps <= 0), b.Phase.FLEE, phase)
    blocked = (proximity[:, b._FLEE_STOP_SENSORS] >= t.flee_stop).any(axis=1)
    phase = np.where((phase == b.Phase.FLEE) & (~in_range | blocked), b.Phase.DONE, phase)

    wheels = np.zeros((len(rows), 2))
    spinning = phase == b.Phase.SPIN
    direction = memory.spin_direction[rows].astype(float)
    wheels[spinning, 0] = -direction[spinning]
    wheels[spinning, 1] = direction[spinning]
    wheels[phase == b.Phase.FLEE] = 1.0
    memory.spin_steps[rows] = spin_steps - spinning
    memory.phase[rows] = phase
    return wheels


def _wheels(plan: np.ndarray) -> np.ndarray:
    """(2, N) forward speeds (row 0) and turns (row 1, positive: left) → (N, 2) left and right wheel commands.

    Both are divided by max(1, |fwd| + |turn|), which keeps the wheels in [−1, 1] and their ratio (the curve). The
    sum and difference come first, then one division each: rounding cannot then take a wheel past ±1.
    """
    forward, turn = plan
    size = np.abs(plan)
    size = np.maximum(size[0] + size[1], 1.0)
    wheels = np.empty((len(forward), 2))
    np.divide(forward - turn, size, out=wheels[:, 0])
    np.divide(forward + turn, size, out=wheels[:, 1])
    return wheels


def reference_act(behaviour, readings, memory, t):
    """`behaviours.act` before the kernels (no selection: the memory is reset by the caller), under tuning t."""
    n = len(readings)
    terms = _terms(readings, t)
    plan = _forward_and_turn(readings, terms, t).reshape(2, 2 * n)
    reactive = behaviour != b.AVOID_OBSTACLES
    rows = np.flatnonzero(reactive)
    wheels = np.empty((n, 2))
    wheels[rows] = _wheels(np.take(plan, (behaviour[rows] - 1) * n + rows, axis=1))
    avoiding = np.flatnonzero(~reactive)
    if len(avoiding):
        wheels[avoiding] = _avoid(readings, memory, avoiding, t)
    return wheels


def random_readings(rng: np.random.Generator, n: int) -> np.ndarray:
    """Readings as the world gives them: mostly noise and dark, some obstacles and lamps, a few touching."""
    proximity = rng.integers(0, 7, (n, 8)) / 1023.0
    near = rng.random((n, 8)) < 0.3
    proximity[near] = rng.choice([rng.random(), 1.0, 0.5, 40 / 1023], near.sum())
    proximity[near] = np.where(rng.random(near.sum()) < 0.5, rng.random(near.sum()), proximity[near])
    light = rng.uniform(0.0, 0.056, (n, 8))
    lit = rng.random((n, 8)) < 0.3
    light[lit] = rng.random(lit.sum())
    return np.concatenate([proximity, light], axis=1)


@pytest.mark.parametrize("tuning", [b.DEFAULT_TUNING, OTHER_TUNING], ids=["default", "other"])
def test_the_kernels_act_as_the_numpy_code_did(tuning):
    rng = np.random.default_rng(3)
    n = 3000
    kernel_memory, numpy_memory = b.BehaviourMemory.fresh(n), b.BehaviourMemory.fresh(n)
    behaviour = rng.integers(0, 3, n)
    phases_seen = set()
    for step in range(40):
        readings = random_readings(rng, n)
        if step % 7 == 0:  # new selections now and then: a fresh memory, sometimes another behaviour
            selected = rng.random(n) < 0.3
            behaviour = np.where(selected & (rng.random(n) < 0.5), rng.integers(0, 3, n), behaviour)
        else:
            selected = np.zeros(n, dtype=bool)
        numpy_memory.reset(selected)
        expected = reference_act(behaviour, readings, numpy_memory, tuning)
        got = b.act(behaviour, readings, kernel_memory, selected, tuning)
        np.testing.assert_array_equal(got, expected, err_msg=f"wheels at step {step}")
        for name in ("phase", "spin_steps", "spin_direction"):
            np.testing.assert_array_equal(
                getattr(kernel_memory, name), getattr(numpy_memory, name), err_msg=f"{name} at step {step}"
            )
        phases_seen |= set(kernel_memory.phase[behaviour == b.AVOID_OBSTACLES].tolist())
    assert phases_seen == {b.Phase.LOOK, b.Phase.SPIN, b.Phase.FLEE, b.Phase.DONE}


def test_another_tuning_changes_the_commands():
    rng = np.random.default_rng(4)
    n = 500
    readings = random_readings(rng, n)
    behaviour = rng.integers(0, 3, n)
    default = b.act(behaviour, readings, b.BehaviourMemory.fresh(n))
    other = b.act(behaviour, readings, b.BehaviourMemory.fresh(n), tuning=OTHER_TUNING)
    for index in range(3):  # every behaviour reads its tuning
        rows = behaviour == index
        assert not np.array_equal(default[rows], other[rows]), b.BEHAVIOURS[index]


def test_a_tuning_the_kernels_cannot_take_is_refused_by_name():
    with pytest.raises(ValueError, match="steering weight of .* expected below 8"):
        b.compile_tuning(BehaviourConfig(seek_spin_angle=10.0))
    with pytest.raises(ValueError, match="expected a BehaviourConfig"):
        b.compile_tuning({"wall_target": 0.5})
