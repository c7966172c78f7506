"""The three hand-designed behaviours (SPEC §6, the paper's §3.3), batched over robots.

Each behaviour maps the 16 normalised readings of a control step — the 8 proximity values, then the 8 light values
(`np.concatenate([obs.proximity, obs.light], axis=1)`) — to the two wheel commands (left, right) in [−1, 1]. They are
reactive (no state) and Braitenberg-style: weighted sums of the readings, with a few clips.

Every behaviour makes a forward speed `fwd` and a turn `turn` (positive: to the left, counter-clockwise); the wheels
are `(fwd − turn, fwd + turn)`, both divided by `max(1, |fwd| + |turn|)` so that they stay in [−1, 1] and the
curve is kept. Full speed (1) covers 5 mm per control step; opposite wheels spin the robot in place.

- **avoid obstacles** heads *away from* the obstacles seen. The proximity readings, each on its sensor's axis θ_i,
  average to a direction `(c, s) = Σ p_i (cos θ_i, sin θ_i) / Σ p_i` that points at the obstacles, the nearest
  (highest readings) weighing most; the robot steers towards `(−c, −s)`: it spins in place while the obstacle is
  ahead, drives off on an arc while it is beside, and straight on at full speed once it is behind (the rear
  sensors). It turns left from an obstacle dead ahead (`AVOID_TIE`). With no obstacle in range (every proximity
  reading 0) it stands still, so it stops as soon as it has moved out of the sensors' 50 mm.
- **seek light** heads *towards* the direction of the light readings (each less `LIGHT_THRESHOLD`, so the dark's
  noise steers nothing; the brightest weigh most) with the same steering law: it spins towards a light beside or
  behind it and drives at one ahead, faster the straighter ahead it is. A lamp is an obstacle, so seeking one ends in
  a bump against it (which is how a robot feeds, SPEC §2) — from a nest's opening, or from inside it with the robot's
  back to the lamp; from beside a nest it may instead end pushing against the nest's bricks. With no light seen it
  stands still; that includes a few bearings of a lamp very near (see LIGHT_THRESHOLD).
- **wall following** keeps the wall on the side where the side and diagonal sensors see more of it, left or right
  (a wall met head-on, which the front sensors alone see, on the left: `WALL_TIE`; the turn that follows confirms
  the choice). It holds the side sensor at `WALL_TARGET` (the body about 20 mm from the wall) by turning towards the
  wall in proportion to the shortfall, turns away as the diagonal sensor sees the wall closing in, and spins away
  from a wall ahead (an inner corner), slowing down for it; it rounds the end of a thin wall (the inner walls). With
  no wall in sight on the six front sensors it drives straight on at full speed. It can get stuck against a wall;
  that is expected (SPEC §6: avoid obstacles gets it out).

All three are computed together, for every robot, by one weighted sum of the readings and a few element-wise
operations (`_forward_and_turn`); `act` then picks each robot's chosen one. Every robot's commands are computed alike
whatever the batch, to the last bit (SPEC §2: a robot's trajectory does not depend on the robots beside it).
"""

from __future__ import annotations

import numpy as np

# The index order of the behaviours, as the learner numbers them (SPEC §6, §7).
BEHAVIOURS = ("avoid_obstacles", "seek_light", "wall_following")
AVOID_OBSTACLES, SEEK_LIGHT, WALL_FOLLOWING = range(len(BEHAVIOURS))
N_SENSORS = 8
N_READINGS = 2 * N_SENSORS  # 8 proximity readings, then 8 light readings

# Sensor axes in the robot frame (SPEC §1: s0 left, s1 front-left, s2 and s3 front, s4 front-right, s5 right, s6
# and s7 rear), rad.
SENSOR_ANGLES = np.radians([90.0, 45.0, 0.0, 0.0, -45.0, -90.0, 180.0, 180.0])

# Light in the dark reads 500 × U(0.95, 1.05), clipped to [50, 500]: normalised light in [0, 25/450 = 0.056]. A
# reading above this threshold (≈ 11 raw units above the noise's ceiling) is a lamp, seen within about 230 mm of the
# sensor; seek light subtracts it from every light reading, so noise neither steers the robot nor moves it in the
# dark. Lower is better: a lamp's light falls to 0 at 60° off a sensor's axis, so at some bearings (about 130° off the
# heading, between a side and a rear sensor) a near lamp reads little on every sensor.
LIGHT_THRESHOLD = 0.08
# An IR sensor reads exactly 0 with nothing within its 50 mm (the noise multiplies the reading): any reading above
# this is an obstacle in range. Avoid obstacles subtracts it from every proximity reading.
PROXIMITY_THRESHOLD = 0.0

# The steering law of avoid obstacles and seek light, towards a direction (c, s) (cosine and sine of its angle off
# the heading, as averaged over the sensors):
#   fwd  = clip((c − cos SPIN) / (cos FULL − cos SPIN), 0, 1)   stop at SPIN degrees off, full speed within FULL,
#   turn = TURN · s + TIE · max(−c, 0)                          turn towards its side; straight behind: left.
AVOID_SPIN_ANGLE = 120.0  # spin in place while an obstacle is within about ±60° ahead …
AVOID_FULL_ANGLE = 60.0  # … and flee at full speed from one within about ±60° behind; arc away from one beside
AVOID_TURN = 2.0  # turn 1 (the wheels at full speed, opposite) once the escape direction is 30° to a side
AVOID_TIE = 1.0  # spin left at full speed from an obstacle dead ahead (the quickest way to turn a back to a lamp)
SEEK_SPIN_ANGLE = 45.0  # spin towards a light more than 45° off the heading (a side or rear sensor's) …
SEEK_FULL_ANGLE = 0.0  # … and drive faster the nearer it is ahead: the robot turns as it goes and enters a nest
SEEK_TURN = 4.0  # turn 1 at 15° off: steering hard lines the robot up with a nest's opening before the bricks
SEEK_TIE = 1.0  # the two rear sensors cannot tell the sides apart: a light straight behind is sought to the left

# Wall following, for a wall on the left (the mirror image for a wall on the right):
#   turn = WALL_SIDE · (WALL_TARGET − p0) − WALL_DIAGONAL · p1 − WALL_FRONT · front,   front = (p2 + p3) / 2,
#   fwd  = max(1 − WALL_SLOW · front, 0).
WALL_TARGET = 0.5  # side reading held: the wall 25 mm from the side sensor, 20 mm from the body
WALL_SIDE = 1.5  # turn towards a receding wall, away from one too near
WALL_DIAGONAL = 3.0  # turn away as the wall ahead on that side closes in (less and it often hits corners)
WALL_FRONT = 3.0  # spin away from a wall ahead (an inner corner) …
WALL_SLOW = 1.5  # … slowing down to stop when it is 17 mm from the front sensors
# A wall seen by the front sensors only (met head-on, beyond the diagonal sensors' reach) is kept on the left, so
# that the robot turns right rather than stopping against it; any reading of a side or diagonal sensor outweighs it.
WALL_TIE = 1e-3


def _steering_weights(sign: float, spin_angle: float, full_angle: float, turn: float, tie: float) -> np.ndarray:
    """(4, 8) weights of the steering law (above) for a direction `sign` × the readings' direction.

    The rows, applied to non-negative per-sensor values v and divided by Σ v, give the forward speed before its
    clip, the turn towards the direction's side, the tie term before its max(·, 0), and (row 3) Σ v itself.
    Dividing by Σ v once makes the law depend on where the values are, not on how strong they are.
    """
    cos, sin = np.cos(SENSOR_ANGLES), np.sin(SENSOR_ANGLES)
    cos_spin, cos_full = np.cos(np.radians(spin_angle)), np.cos(np.radians(full_angle))
    forward = (sign * cos - cos_spin) / (cos_full - cos_spin)
    return np.stack([forward, turn * sign * sin, -tie * sign * cos, np.ones(N_SENSORS)])


def _build_weights() -> np.ndarray:
    """(12, 16) weights of every linear term of the three behaviours, one row each; see `_forward_and_turn`.

    Rows 0–7 interleave avoid obstacles (even rows, on the proximity readings) and seek light (odd rows, on the light
    readings), so that each term of both is one contiguous (2, N) block: forward, turn, tie, total.
    Rows 8–11 are wall following's, on the proximity readings. With u_left = WALL_SIDE · p0 + WALL_DIAGONAL · p1 +
    WALL_FRONT · front (all that turns it from a wall on the left) and u_right its mirror image:
        8: (u_left + u_right) / 2,  9: (u_left − u_right) / 2,
        10: (p0 + p1) − (p4 + p5) + WALL_TIE · front (which side sees more),
        11: WALL_SLOW · front.
    """
    weights = np.zeros((12, N_READINGS))
    proximity, light = slice(0, N_SENSORS), slice(N_SENSORS, N_READINGS)
    weights[0:8:2, proximity] = _steering_weights(-1.0, AVOID_SPIN_ANGLE, AVOID_FULL_ANGLE, AVOID_TURN, AVOID_TIE)
    weights[1:8:2, light] = _steering_weights(+1.0, SEEK_SPIN_ANGLE, SEEK_FULL_ANGLE, SEEK_TURN, SEEK_TIE)
    u_left, u_right = np.zeros(N_SENSORS), np.zeros(N_SENSORS)
    u_left[[0, 1, 2, 3]] = WALL_SIDE, WALL_DIAGONAL, WALL_FRONT / 2, WALL_FRONT / 2
    u_right[[5, 4, 2, 3]] = WALL_SIDE, WALL_DIAGONAL, WALL_FRONT / 2, WALL_FRONT / 2
    weights[8, proximity] = (u_left + u_right) / 2
    weights[9, proximity] = (u_left - u_right) / 2
    weights[10, proximity] = [1.0, 1.0, WALL_TIE / 2, WALL_TIE / 2, -1.0, -1.0, 0.0, 0.0]
    weights[11, proximity] = [0.0, 0.0, WALL_SLOW / 2, WALL_SLOW / 2, 0.0, 0.0, 0.0, 0.0]
    # On the grid of _WEIGHT_QUANTUM (this also makes cos(±90°) = 6e-17 exactly 0); see _READING_QUANTUM.
    weights = np.rint(weights / _WEIGHT_QUANTUM) * _WEIGHT_QUANTUM
    if np.abs(weights).max() >= _WEIGHT_BOUND:
        raise ValueError(f"a behaviour weight of {np.abs(weights).max()}: expected below {_WEIGHT_BOUND}")
    return weights


# A robot's commands must not depend on the robots beside it, to the last bit (SPEC §2: nor, then, its trajectory).
# A matrix product adds its terms in an order that depends on N (BLAS blocks the work), so the sums are made exact:
# the readings are rounded to multiples of _READING_QUANTUM and the weights to multiples of _WEIGHT_QUANTUM (both far
# below the sensors' noise). A product of a reading in [0, 1] and a weight below _WEIGHT_BOUND is then an integer
# multiple of 2^-40 below 2^3, and a sum of 16 of them needs at most 47 of a double's 53 bits: every partial sum is
# exact, in whatever order.
_READING_QUANTUM = 2.0**-24
_WEIGHT_QUANTUM = 2.0**-16
_WEIGHT_BOUND = 8.0
_WEIGHTS = _build_weights()
# Subtracted from the readings before the weights (and the result floored at 0): the thresholds above.
_FLOOR = np.repeat([PROXIMITY_THRESHOLD, LIGHT_THRESHOLD], N_SENSORS)
# Totals are divided by max(total, _TINY): a robot that sees nothing (total 0, numerators 0) gets 0, and since a
# numerator is at most a weight × its total, every quotient stays bounded.
_TINY = 1e-300


def _check_readings(readings: np.ndarray) -> np.ndarray:
    readings = np.asarray(readings, dtype=float)
    if readings.ndim != 2 or readings.shape[1] != N_READINGS:
        raise ValueError(
            f"readings of shape {readings.shape}: expected (N, {N_READINGS}), the 8 proximity then the 8 light "
            "readings of each robot"
        )
    return readings


def _forward_and_turn(readings: np.ndarray) -> np.ndarray:
    """(N, 16) readings → (2, 3, N) forward speeds (row 0) and turns (row 1) of the three behaviours, BEHAVIOURS order.

    Forward speeds are in [0, 1], turns in about [−4, 4] (positive: left), before `_wheels` scales them together.
    """
    n = len(readings)
    # The readings less their thresholds, floored at 0, in units of _READING_QUANTUM (whole numbers); the product
    # with the weights is then exact (see _READING_QUANTUM), and scaling it by a power of 2 is exact too.
    units = np.rint(np.maximum(readings - _FLOOR, 0.0) * (1.0 / _READING_QUANTUM))
    terms = (_WEIGHTS @ units.T) * _READING_QUANTUM  # (12, N), see _build_weights
    plan = np.empty((2, len(BEHAVIOURS), n))

    # Avoid obstacles and seek light, side by side in (2, N) blocks: each term over the total of its readings.
    per_total = 1.0 / np.maximum(terms[6:8], _TINY)
    forward, turn, tie = terms[0:6].reshape(3, 2, n) * per_total
    np.minimum(np.maximum(forward, 0.0), 1.0, out=plan[0, :2])
    np.add(turn, np.maximum(tie, 0.0), out=plan[1, :2])

    # Wall following: side = +1 for a wall on the left, −1 on the right, 0 for none seen by the six front sensors
    # (then the turn is 0 and the forward speed 1: full speed ahead on open floor).
    side = np.sign(terms[10])
    away = terms[8] + side * terms[9]  # u_left or u_right
    np.multiply(side, WALL_SIDE * WALL_TARGET - away, out=plan[1, 2])
    np.maximum(1.0 - terms[11], 0.0, out=plan[0, 2])
    return plan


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


def _behaviour(readings: np.ndarray, index: int) -> np.ndarray:
    return _wheels(_forward_and_turn(_check_readings(readings))[:, index])


def avoid_obstacles(readings: np.ndarray) -> np.ndarray:
    """Avoid obstacles (SPEC §6): turn away from the nearest obstacle and move away; none in range: stand still.

    Args:
        readings: (N, 16) the 8 normalised proximity readings then the 8 normalised light readings, in [0, 1].

    Returns:
        (N, 2) left and right wheel commands in [−1, 1] (1: full speed, 5 mm per control step).

    Raises:
        ValueError: readings not of shape (N, 16).
    """
    return _behaviour(readings, AVOID_OBSTACLES)


def seek_light(readings: np.ndarray) -> np.ndarray:
    """Seek light (SPEC §6): head for the brightest light; none seen (all below LIGHT_THRESHOLD): stand still.

    Args:
        readings: (N, 16) the 8 normalised proximity readings then the 8 normalised light readings, in [0, 1].

    Returns:
        (N, 2) left and right wheel commands in [−1, 1].

    Raises:
        ValueError: readings not of shape (N, 16).
    """
    return _behaviour(readings, SEEK_LIGHT)


def wall_following(readings: np.ndarray) -> np.ndarray:
    """Wall following (SPEC §6): no wall in sight, full speed ahead; along a wall, follow it on the side it is seen.

    Args:
        readings: (N, 16) the 8 normalised proximity readings then the 8 normalised light readings, in [0, 1].

    Returns:
        (N, 2) left and right wheel commands in [−1, 1].

    Raises:
        ValueError: readings not of shape (N, 16).
    """
    return _behaviour(readings, WALL_FOLLOWING)


def act(behaviour: np.ndarray, readings: np.ndarray) -> np.ndarray:
    """Each robot's wheel commands under its chosen behaviour: the learner's action, every control step (SPEC §7).

    Args:
        behaviour: (N,) integer indices into BEHAVIOURS.
        readings: (N, 16) the 8 normalised proximity readings then the 8 normalised light readings, in [0, 1].

    Returns:
        (N, 2) left and right wheel commands in [−1, 1]; row i is `BEHAVIOURS[behaviour[i]]` of row i of readings.

    Raises:
        ValueError: readings not of shape (N, 16); behaviour not of shape (N,), not integers, or out of range.
    """
    readings = _check_readings(readings)
    n = len(readings)
    behaviour = np.asarray(behaviour)
    if behaviour.shape != (n,) or behaviour.dtype.kind not in "iu":
        raise ValueError(f"behaviour of shape {behaviour.shape} and dtype {behaviour.dtype}: expected ({n},) integers")
    behaviour = behaviour.astype(np.intp, copy=False)
    # One reduction checks both ends: a negative index is a huge unsigned one.
    if n and behaviour.view(np.uintp).max() >= len(BEHAVIOURS):
        bad = np.unique(behaviour[(behaviour < 0) | (behaviour >= len(BEHAVIOURS))])
        raise ValueError(f"behaviour indices {bad}: expected 0 … {len(BEHAVIOURS) - 1} (the indices of BEHAVIOURS)")
    plan = _forward_and_turn(readings).reshape(2, len(BEHAVIOURS) * n)
    return _wheels(np.take(plan, behaviour * n + np.arange(n), axis=1))
