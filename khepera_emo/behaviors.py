"""The three hand-designed behaviours (SPEC §6, the paper's §3.3), batched over robots.

Each behaviour maps the 16 normalised readings of a control step — the 8 proximity values, then the 8 light
values (`np.concatenate([obs.proximity, obs.light], axis=1)`) — to the two wheel commands (left, right) in
[−1, 1]. All are reactive (no state), Braitenberg-style weighted sums of the readings:

- **avoid obstacles**: the proximity readings, weighted by their sensors' axes, point at the obstacles seen; the
  robot spins away while that direction is ahead, drives off on an arc while it is beside, and straight on while
  it is behind. With no obstacle in range (every proximity reading 0) it stands still.
- **seek light**: the same weighted sum of the light readings points at the brightest light; the robot steers
  towards it, driving faster the more it is ahead, and spins round when it is behind. With no light seen it stands
  still. A lamp is an obstacle, so seeking it ends in a bump (which is how a robot feeds, SPEC §2).
- **wall following**: with no wall in sight (no reading on the six front sensors), full speed ahead. Otherwise it
  keeps the wall on the side where it sees more of it (the left on a tie, e.g. a wall straight ahead), holding
  the side sensor at a set reading, veering off when the diagonal sensor sees the wall closing in and spinning
  away from a wall ahead. It can get stuck against a wall; that is expected (SPEC §6).

Every behaviour produces a forward speed `fwd` and a turn `turn` (positive: to the left); the wheels are
`(fwd − turn, fwd + turn)`, scaled down together when one would exceed 1 so that the curve is kept.
"""

from __future__ import annotations

import numpy as np

# The index order of the behaviours, as the learner numbers them (SPEC §6, §7).
BEHAVIOURS = ("avoid_obstacles", "seek_light", "wall_following")
N_READINGS = 16  # 8 proximity readings, then 8 light readings
_N_SENSORS = 8

# Sensor axes in the robot frame (SPEC §1: s0 left … s5 right, s6 and s7 rear), rad.
_SENSOR_ANGLE = np.radians([90.0, 45.0, 0.0, 0.0, -45.0, -90.0, 180.0, 180.0])
# (8, 3) weights of a reading in the direction sum: forward component, leftward component, and the reading itself
# (the total the direction is normalised by).
_DIRECTION_WEIGHTS = np.stack([np.cos(_SENSOR_ANGLE), np.sin(_SENSOR_ANGLE), np.ones(_N_SENSORS)], axis=1)
_DIRECTION_WEIGHTS[np.abs(_DIRECTION_WEIGHTS) < 1e-12] = 0.0  # cos(±90°) is 6e-17, not 0

# Light in the dark is 500 × U(0.95, 1.05) clipped to [50, 500], i.e. normalised light in [0, 0.056]: a reading
# above this is a lamp (seen within about 225 mm of a sensor), below it is noise. Seek light subtracts it from
# every reading, so noise steers nothing and a dark robot stands still.
LIGHT_THRESHOLD = 0.1
# IR sensors read exactly 0 with nothing within 50 mm (the noise multiplies the reading), so any positive reading
# is an obstacle in range.
PROXIMITY_THRESHOLD = 0.0

# Avoid obstacles. `c` is the cosine of the obstacles' direction (1: dead ahead, −1: behind), `s` its sine.
AVOID_FORWARD = 0.5  # fwd = clip(AVOID_FORWARD − c, 0, 1): spin while within ±60° ahead, arc beside, go when behind
AVOID_TURN = 2.0  # turn = −AVOID_TURN · s + AVOID_TIE · max(c, 0): turn away from the side the obstacle is on …
AVOID_TIE = 0.5  # … and left when it is dead ahead: the bias outweighs the IR noise, so the turn does not dither

# Seek light, with `c`, `s` of the light's direction.
SEEK_FORWARD = 1.5  # fwd = clip(SEEK_FORWARD · c − SEEK_FORWARD + 1, 0, 1): full speed within about ±50° …
SEEK_TURN = 2.0  # turn = SEEK_TURN · s + SEEK_TIE · max(−c, 0): steer towards the light's side …
SEEK_TIE = 1.0  # … and spin left when the light is straight behind (the two rear sensors cannot tell sides)

# Wall following, in the frame of the side where the wall is (the mirror image for a wall on the right).
WALL_TARGET = 0.5  # side reading held: the wall about 25 mm from the side sensor, 20 mm from the body
WALL_SIDE = 1.5  # turn towards the wall by WALL_SIDE · (WALL_TARGET − side reading) …
WALL_DIAGONAL = 1.5  # … away from it by WALL_DIAGONAL · the diagonal (±45°) reading, as the wall closes in …
WALL_FRONT = 3.0  # … and by WALL_FRONT · the front reading, a wall ahead (an inner corner)
WALL_SLOW = 1.5  # fwd = clip(1 − WALL_SLOW · front reading, 0, 1): slow down to turn at a wall ahead


def _check_readings(readings: np.ndarray) -> np.ndarray:
    readings = np.asarray(readings, dtype=float)
    if readings.ndim != 2 or readings.shape[1] != N_READINGS:
        raise ValueError(
            f"readings of shape {readings.shape}: expected (N, {N_READINGS}), the 8 proximity then 8 light readings"
        )
    return readings


def _wheels(fwd: np.ndarray, turn: np.ndarray) -> np.ndarray:
    """(N,) forward speeds and turns (positive left) → (N, 2) wheel commands, scaled into [−1, 1] together."""
    scale = np.maximum(1.0, np.abs(fwd) + np.abs(turn))
    return np.stack([fwd - turn, fwd + turn], axis=1) / scale[:, None]


def _direction(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(N, 8) non-negative per-sensor values → (N,) cosine-like and sine-like components and a mask.

    The values weight their sensors' axes; the sum, divided by the total of the values, points where they are
    strongest. `c`, `s` are the forward and leftward components (each in [−1, 1]); the mask says which robots had
    any value above 0 (the others' c, s are 0).
    """
    sums = values @ _DIRECTION_WEIGHTS  # (N, 3)
    seen = sums[:, 2] > 0.0
    total = np.where(seen, sums[:, 2], 1.0)
    return sums[:, 0] / total, sums[:, 1] / total, seen


def _avoid(proximity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 8) proximity readings → (N,) fwd, turn of avoid obstacles (see the module docstring)."""
    c, s, seen = _direction(np.where(proximity > PROXIMITY_THRESHOLD, proximity, 0.0))
    fwd = np.clip(AVOID_FORWARD - c, 0.0, 1.0) * seen
    turn = -AVOID_TURN * s + AVOID_TIE * np.maximum(c, 0.0)
    return fwd, turn * seen


def _seek(light: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 8) light readings → (N,) fwd, turn of seek light (see the module docstring)."""
    c, s, seen = _direction(np.maximum(light - LIGHT_THRESHOLD, 0.0))
    fwd = np.clip(SEEK_FORWARD * (c - 1.0) + 1.0, 0.0, 1.0) * seen
    turn = SEEK_TURN * s + SEEK_TIE * np.maximum(-c, 0.0)
    return fwd, turn * seen


def _wall(proximity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 8) proximity readings → (N,) fwd, turn of wall following (see the module docstring)."""
    left = proximity[:, 0] + proximity[:, 1]
    right = proximity[:, 5] + proximity[:, 4]
    on_left = left >= right
    side = np.where(on_left, proximity[:, 0], proximity[:, 5])
    diagonal = np.where(on_left, proximity[:, 1], proximity[:, 4])
    front = np.maximum(proximity[:, 2], proximity[:, 3])
    seen = (left + right + front) > PROXIMITY_THRESHOLD
    towards_wall = WALL_SIDE * (WALL_TARGET - side) - WALL_DIAGONAL * diagonal - WALL_FRONT * front
    turn = np.where(on_left, towards_wall, -towards_wall) * seen
    fwd = np.where(seen, np.clip(1.0 - WALL_SLOW * front, 0.0, 1.0), 1.0)
    return fwd, turn


def avoid_obstacles(readings: np.ndarray) -> np.ndarray:
    """Avoid obstacles (SPEC §6): turn away from the nearest obstacle and move away; none in range: stand still.

    Args:
        readings: (N, 16) the 8 normalised proximity readings then the 8 normalised light readings, in [0, 1].

    Returns:
        (N, 2) left and right wheel commands in [−1, 1] (1: full speed, 5 mm per control step).

    Raises:
        ValueError: readings not of shape (N, 16).
    """
    readings = _check_readings(readings)
    return _wheels(*_avoid(readings[:, :_N_SENSORS]))


def seek_light(readings: np.ndarray) -> np.ndarray:
    """Seek light (SPEC §6): head for the brightest light; with no light seen (all below LIGHT_THRESHOLD), stand still.

    Args:
        readings: (N, 16) the 8 normalised proximity readings then the 8 normalised light readings, in [0, 1].

    Returns:
        (N, 2) left and right wheel commands in [−1, 1].

    Raises:
        ValueError: readings not of shape (N, 16).
    """
    readings = _check_readings(readings)
    return _wheels(*_seek(readings[:, _N_SENSORS:]))


def wall_following(readings: np.ndarray) -> np.ndarray:
    """Wall following (SPEC §6): no wall in sight, full speed ahead; along a wall, follow it on the side it is seen.

    Args:
        readings: (N, 16) the 8 normalised proximity readings then the 8 normalised light readings, in [0, 1].

    Returns:
        (N, 2) left and right wheel commands in [−1, 1].

    Raises:
        ValueError: readings not of shape (N, 16).
    """
    readings = _check_readings(readings)
    return _wheels(*_wall(readings[:, :_N_SENSORS]))


def act(behaviour: np.ndarray, readings: np.ndarray) -> np.ndarray:
    """Each robot's wheel commands under its chosen behaviour (the learner's action, every control step).

    Args:
        behaviour: (N,) integer indices into BEHAVIOURS.
        readings: (N, 16) the 8 normalised proximity readings then the 8 normalised light readings, in [0, 1].

    Returns:
        (N, 2) left and right wheel commands in [−1, 1].

    Raises:
        ValueError: readings not of shape (N, 16); behaviour not of shape (N,), not integers, or out of range.
    """
    readings = _check_readings(readings)
    behaviour = np.asarray(behaviour)
    if behaviour.shape != (len(readings),) or behaviour.dtype.kind not in "iu":
        raise ValueError(
            f"behaviour of shape {behaviour.shape} and dtype {behaviour.dtype}: expected ({len(readings)},) integers"
        )
    if len(behaviour) and (behaviour.min() < 0 or behaviour.max() >= len(BEHAVIOURS)):
        bad = behaviour[(behaviour < 0) | (behaviour >= len(BEHAVIOURS))]
        raise ValueError(f"behaviour indices {np.unique(bad)}: expected 0 … {len(BEHAVIOURS) - 1} (BEHAVIOURS)")
    proximity, light = readings[:, :_N_SENSORS], readings[:, _N_SENSORS:]
    fwd_turn = np.stack([np.stack(_avoid(proximity)), np.stack(_seek(light)), np.stack(_wall(proximity))])
    rows = np.arange(len(readings))
    return _wheels(fwd_turn[behaviour, 0, rows], fwd_turn[behaviour, 1, rows])
