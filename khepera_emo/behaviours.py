"""The three hand-designed behaviours (SPEC §6, the paper's §3.3), batched over robots.

Each behaviour maps the 16 normalised readings of a control step — the 8 proximity values, then the 8 light values —
to the two wheel commands (left, right) in [−1, 1]: a forward speed `fwd` and a turn `turn` (positive: left), the
wheels `(fwd − turn, fwd + turn)` divided by `max(1, |fwd| + |turn|)`.

- **avoid obstacles** takes the nearest obstacle's bearing, spins until it is straight behind (a committed number
  of steps, kept in `BehaviourMemory`, which a selection resets) and flees; with nothing in range it stands still;
- **seek light** steers towards the light, turning away from unlit obstacles (a nest's bricks) as it goes; in the
  dark it stands still;
- **wall following** holds the wall seen on one side at a set distance; with no wall in sight, full speed ahead.

Their thresholds and gains are a `config.BehaviourConfig` (the run's "behaviour" section; why each default has its
value: the notes on DEFAULT_TUNING below and the README's departures, item 13), compiled by `compile_tuning`.
`act` runs every robot in two compiled kernels (`_avoid_looks`, `_act`), robot by robot, so that a robot's commands do
not depend on the robots beside it, to the last bit (SPEC §2).
"""

from __future__ import annotations

import dataclasses
import functools

import numba
import numpy as np

from khepera_emo.arena import model as model_lib
from khepera_emo.config import BEHAVIOURS, N_SENSORS, BehaviourConfig, RobotConfigs

AVOID_OBSTACLES, SEEK_LIGHT, WALL_FOLLOWING = range(len(BEHAVIOURS))
N_READINGS = 2 * N_SENSORS  # 8 proximity readings, then 8 light readings

# Sensor axes in the robot frame (SPEC §1: s0 left, s1 front-left, s2 and s3 front, s4 front-right, s5 right, s6
# and s7 rear), rad: read from models/khepera.xml.
SENSOR_ANGLES = model_lib.sensor_angles()

# The default tuning (`config.BehaviourConfig`; a run's own is in its manifest's "behaviour" section). Why each value:
# - light_threshold: light in the dark reads 500 × U(0.95, 1.05), clipped to [50, 500]: normalised light in
#   [0, 25/450 = 0.056]. A reading above 0.08 (≈ 11 raw units above the noise's ceiling) is a lamp, seen within about
#   230 mm of the sensor; seek light subtracts it from every light reading, so noise neither steers the robot nor
#   moves it in the dark. Lower is better: a lamp's light falls to 0 at 60° off a sensor's axis, so at some bearings
#   (about 130° off the heading, between a side and a rear sensor) a near lamp reads little on every sensor.
# - proximity_threshold: Michel's IR model (SPEC §1) reads a random integer 0 … 6 with nothing within its 58 mm: any
#   reading above 6/1023 is an obstacle in range. Every behaviour subtracts it (floored at 0), so noise steers nothing.
# - spin_rate, spin_lag: turning by an angle φ takes round((|φ| + spin_lag) / spin_rate) steps with the wheels at
#   full speed, opposite. Full speed spins 2 · 5 mm / 50 mm = 0.2 rad a step (SPEC §1); measured in the arena (the
#   wheel servos of models/khepera.xml), n steps of spin turn the robot 0.2000 · n rad to 1e-4: the servos' lag on
#   starting is made up by the coast after stopping (tests/test_behaviours.py checks a committed spin lands within 15°).
# - flee_stop: 0.5 is an obstacle about 32 mm ahead (Michel's table): it stands still rather than scrape a nest's brick.
# - seek light's steering law, towards a direction (c, s) (cosine and sine of its angle off the heading, as averaged
#   over the sensors):
#     fwd  = clip((c − cos SPIN) / (cos FULL − cos SPIN), 0, 1)   stop at SPIN degrees off, full speed within FULL,
#     turn = seek_turn · s + seek_tie · max(−c, 0)                turn towards its side; straight behind: left;
#   seek_turn 4 turns 1 at 15° off: steering hard lines the robot up with a nest's opening before the bricks. It turns
#   away from obstacles its light sensors do not see lit: by seek_avoid × Σ q_i sin θ_i, with
#   q_i = p_i · max(0, 1 − light_i / seek_lit) (a sensor touching a lamp reads light ≈ 0.9: q = 0).
# - wall following, for a wall on the left (the mirror image for a wall on the right):
#     turn = wall_side · (wall_target − p0) − wall_diagonal · p1 − wall_front · front,   front = (p2 + p3) / 2,
#     fwd  = max(1 − wall_slow · front, 0);
#   wall_diagonal 3 turns away as the wall ahead on that side closes in (less and it often hits corners); wall_slow
#   1.5 stops at a front reading of 0.67 (≈ 30 mm). A wall seen by the front sensors only (met head-on, beyond the
#   diagonal sensors' reach) is kept on the left by wall_tie, so that the robot turns right rather than stopping
#   against it; any reading of a side or diagonal sensor outweighs it.
DEFAULT_TUNING = BehaviourConfig()
LIGHT_THRESHOLD = DEFAULT_TUNING.light_threshold  # a lamp in sight, for analyses that use the default behaviours
_FLEE_STOP_SENSORS = (0, 1, 2, 3, 4, 5)  # the six front sensors (side, diagonal, front), which flee_stop reads
_COS, _SIN = np.cos(SENSOR_ANGLES), np.sin(SENSOR_ANGLES)
# The kernels' scalar arguments, in this order (`Tuning.scalars`).
_SCALARS = (
    "proximity_threshold",
    "light_threshold",
    "nearest_share",
    "lit_weight",
    "spin_rate",
    "spin_lag",
    "flee_stop",
    "seek_lit",
    "seek_avoid",
    "wall_side",
    "wall_target",
    "wall_speed",
    "seek_lamp_stop",
)
# Their indices (prefixed: the kernels' globals share one namespace with Phase's _LOOK … _DONE).
(
    _P_PROXIMITY,
    _P_LIGHT,
    _P_NEAREST,
    _P_LIT_WEIGHT,
    _P_SPIN_RATE,
    _P_SPIN_LAG,
    _P_FLEE_STOP,
    _P_SEEK_LIT,
    _P_SEEK_AVOID,
    _P_WALL_SIDE,
    _P_WALL_TARGET,
    _P_WALL_SPEED,
    _P_SEEK_LAMP_STOP,
) = range(len(_SCALARS))
_FRONT_SENSORS = (2, 3)  # the two front sensors, which seek_lamp_stop reads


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


def _build_weights(tuning: BehaviourConfig) -> np.ndarray:
    """(8, 16) weights of every linear term of seek light and wall following, one row each; the rows are read by `_act`.

    Rows 0–3 are seek light's steering law on the light readings: forward, turn, tie, total. Rows 4–7 are wall
    following's, on the proximity readings. With u_left = wall_side · p0 + wall_diagonal · p1 + wall_front · front
    (all that turns it from a wall on the left) and u_right its mirror image:
        4: (u_left + u_right) / 2,  5: (u_left − u_right) / 2,
        6: (p0 + p1) − (p4 + p5) + wall_tie · front (which side sees more),
        7: wall_slow · front.

    Raises:
        ValueError: a weight at or beyond _WEIGHT_BOUND (the exact sums need it), naming the values that make it.
    """
    t = tuning
    weights = np.zeros((8, N_READINGS))
    proximity, light = slice(0, N_SENSORS), slice(N_SENSORS, N_READINGS)
    weights[0:4, light] = _steering_weights(+1.0, t.seek_spin_angle, t.seek_full_angle, t.seek_turn, t.seek_tie)
    u_left, u_right = np.zeros(N_SENSORS), np.zeros(N_SENSORS)
    u_left[[0, 1, 2, 3]] = t.wall_side, t.wall_diagonal, t.wall_front / 2, t.wall_front / 2
    u_right[[5, 4, 2, 3]] = t.wall_side, t.wall_diagonal, t.wall_front / 2, t.wall_front / 2
    weights[4, proximity] = (u_left + u_right) / 2
    weights[5, proximity] = (u_left - u_right) / 2
    weights[6, proximity] = [1.0, 1.0, t.wall_tie / 2, t.wall_tie / 2, -1.0, -1.0, 0.0, 0.0]
    weights[7, proximity] = [0.0, 0.0, t.wall_slow / 2, t.wall_slow / 2, 0.0, 0.0, 0.0, 0.0]
    # On the grid of _WEIGHT_QUANTUM (this also makes cos(±90°) = 6e-17 exactly 0); see _READING_QUANTUM.
    weights = np.rint(weights / _WEIGHT_QUANTUM) * _WEIGHT_QUANTUM
    if np.abs(weights).max() >= _WEIGHT_BOUND:
        raise ValueError(
            f"behaviour tuning {t}: a steering weight of {np.abs(weights).max():.3g}, expected below {_WEIGHT_BOUND} "
            "(lower the gains, or widen seek_spin_angle − seek_full_angle)"
        )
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
# The rows of the weights (see `_build_weights`), as `_act` reads them.
_SEEK_FORWARD, _SEEK_TURN, _SEEK_TIE, _SEEK_TOTAL = 0, 1, 2, 3  # seek light's steering law, and Σ of its values
_WALL_MEAN, _WALL_DIFFERENCE, _WALL_SIDE_SEEN, _WALL_SLOWING = 4, 5, 6, 7  # wall following's terms
# Totals are divided by max(total, _TINY): a robot that sees nothing (total 0, numerators 0) gets 0, and since a
# numerator is at most a weight × its total, every quotient stays bounded.
_TINY = 1e-300


@dataclasses.dataclass(frozen=True, eq=False)
class Tuning:
    """A `BehaviourConfig` as the kernels take it (`compile_tuning`).

    Attributes:
        config: the values compiled.
        weights: (8, 16) the linear terms of seek light and wall following (`_build_weights`).
        floor: (16,) subtracted from the readings before the weights (floored at 0): the two thresholds.
        scalars: the kernels' scalar values, in `_SCALARS` order.
    """

    config: BehaviourConfig
    weights: np.ndarray
    floor: np.ndarray
    scalars: np.ndarray


def compile_tuning(config: BehaviourConfig) -> Tuning:
    """The kernels' arguments for a behaviour tuning (cached: a run compiles its one tuning once).

    Raises:
        ValueError: not a BehaviourConfig, or a tuning whose weights are too large for the exact sums
            (`_build_weights`).
    """
    if not isinstance(config, BehaviourConfig):
        raise ValueError(f"behaviour tuning {config!r}: expected a BehaviourConfig")
    return _compile(config)


@functools.lru_cache(maxsize=32)
def _compile(config: BehaviourConfig) -> Tuning:
    floor = np.repeat([config.proximity_threshold, config.light_threshold], N_SENSORS)
    scalars = np.array([float(getattr(config, name)) for name in _SCALARS])
    arrays = (_build_weights(config), floor, scalars)
    for array in arrays:
        array.flags.writeable = False  # shared by every caller of the cache
    return Tuning(config, *arrays)


def robot_tunings(tuning: BehaviourConfig | RobotConfigs, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each robot's `Tuning` arrays, stacked on a leading robot axis, as the kernels take them: weights (n, 8, 16),
    floor (n, 16) and scalars (n, len(_SCALARS)).

    Args:
        tuning: one tuning for every robot (read-only views of its arrays, nothing copied), or one per robot
            (`config.RobotConfigs`, stacked once per batch).
        n: the number of robots.

    Raises:
        ValueError: as `compile_tuning`; one tuning per robot for another number of robots than n.
    """
    if not isinstance(tuning, RobotConfigs):
        one = compile_tuning(tuning)
        return tuple(np.broadcast_to(a, (n, *a.shape)) for a in (one.weights, one.floor, one.scalars))
    if len(tuning) != n:
        raise ValueError(f"{len(tuning)} behaviour tunings: expected one per robot ({n})")

    def stack() -> tuple[np.ndarray, ...]:
        if tuning.uniform:
            return robot_tunings(tuning.first, n)
        compiled = [compile_tuning(config) for config in tuning.configs]
        arrays = tuple(np.stack([getattr(c, name) for c in compiled]) for name in ("weights", "floor", "scalars"))
        for array in arrays:
            array.flags.writeable = False
        return arrays

    return tuning.derived("tunings", stack)


def _check_readings(readings: np.ndarray) -> np.ndarray:
    readings = np.asarray(readings, dtype=float)
    if readings.ndim != 2 or readings.shape[1] != N_READINGS:
        raise ValueError(
            f"readings of shape {readings.shape}: expected (N, {N_READINGS}), the 8 proximity then the 8 light "
            "readings of each robot"
        )
    return readings


class Phase:
    """Avoid obstacles' phases (`BehaviourMemory.phase`)."""

    LOOK = 0  # after a reset: take the bearing on the next step with an obstacle in range
    SPIN = 1  # spinning in place, the committed number of steps
    FLEE = 2  # straight ahead at full speed until out of range or close to something ahead
    DONE = 3  # standing still until the next selection


_LOOK, _SPIN, _FLEE, _DONE = Phase.LOOK, Phase.SPIN, Phase.FLEE, Phase.DONE  # as the kernels read them


@dataclasses.dataclass
class BehaviourMemory:
    """The behaviours' per-robot state (SPEC §6): avoid obstacles' committed spin. Arrays of leading axis N.

    A behaviour selection resets a robot's row (`act`'s `selected`); the memory is part of every checkpoint.

    Attributes:
        phase: (N,) avoid obstacles' phase (`Phase`).
        spin_steps: (N,) steps of the committed spin still to go.
        spin_direction: (N,) +1 to spin left (counter-clockwise), −1 right.
    """

    phase: np.ndarray
    spin_steps: np.ndarray
    spin_direction: np.ndarray

    @classmethod
    def fresh(cls, n_robots: int) -> BehaviourMemory:
        """The memory of N robots that have just selected a behaviour."""
        if not isinstance(n_robots, (int, np.integer)) or n_robots < 0:
            raise ValueError(f"n_robots={n_robots!r}: expected an integer >= 0")
        return cls(
            phase=np.full(n_robots, Phase.LOOK, dtype=np.int8),
            spin_steps=np.zeros(n_robots, dtype=np.int64),
            spin_direction=np.ones(n_robots, dtype=np.int8),
        )

    def reset(self, mask: np.ndarray) -> None:
        """Forgets the masked robots' state (a behaviour selection)."""
        self.phase[mask] = Phase.LOOK
        self.spin_steps[mask] = 0
        self.spin_direction[mask] = 1

    def __len__(self) -> int:
        return len(self.phase)


# The behaviours are written out robot by robot in two compiled kernels, which do the same floating-point operations
# in the same order for every robot whatever the batch (tests/test_behaviour_kernels.py checks them against the numpy
# code they replaced, bit for bit). Between them, numpy's arctan2 takes the bearings avoid obstacles commits to:
# numpy's SIMD arctan2 rounds differently from the C library's that a kernel would call.


@numba.njit(cache=True, nogil=True)
def _avoid_looks(readings, behaviour, phase, c, s, p):  # pragma: no cover - compiled
    """Marks the robots whose avoid obstacles takes a bearing this step (LOOK with an obstacle in range) and writes
    the weighted sums (c, s) of their nearest obstacle's direction; returns the mask. `p`: (N, ·) each robot's
    `Tuning.scalars`.

    The bearing is that of the readings of at least nearest_share of the highest one, each on its sensor's axis,
    averaged by weight: the nearest obstacle's direction, not that of everything in range. Where two obstacles are
    equally near (a lamp on one side, a brick of its nest on the other), the one that also lights its sensors wins:
    each weight is multiplied by 1 + lit_weight · light.
    """
    n = readings.shape[0]
    looks = np.zeros(n, dtype=np.bool_)
    weight = np.empty(N_SENSORS)
    for r in range(n):
        if behaviour[r] != AVOID_OBSTACLES or phase[r] != _LOOK:
            continue
        highest = 0.0
        for i in range(N_SENSORS):
            weight[i] = max(readings[r, i] - p[r, _P_PROXIMITY], 0.0)
            highest = max(highest, weight[i])
        if highest == 0.0:  # nothing in range: it looks again on the next step
            continue
        looks[r] = True
        c[r], s[r] = 0.0, 0.0
        for i in range(N_SENSORS):
            w = weight[i] if weight[i] >= p[r, _P_NEAREST] * highest else 0.0
            w = w * (1.0 + p[r, _P_LIT_WEIGHT] * max(readings[r, N_SENSORS + i] - p[r, _P_LIGHT], 0.0))
            c[r] += w * _COS[i]
            s[r] += w * _SIN[i]
    return looks


@numba.njit(cache=True, nogil=True)
def _act(
    readings, behaviour, bearing, phase, spin_steps, spin_direction, wheels, weights, floor, p
):  # pragma: no cover
    """Every robot's wheel commands under its behaviour (see the module docstring), advancing avoid obstacles'
    memory (phase, spin_steps, spin_direction: changed in place) of the robots it drives. `bearing` is the bearing
    of the nearest obstacle (rad off the heading, + left) where `_avoid_looks` marked a robot. `weights`, `floor`,
    `p`: each robot's `Tuning`'s, stacked on a leading robot axis (`robot_tunings`)."""
    units = np.empty(N_READINGS)
    terms = np.empty(weights.shape[1])
    for r in range(readings.shape[0]):
        if behaviour[r] == AVOID_OBSTACLES:
            in_range, blocked = False, False
            for i in range(N_SENSORS):
                in_range = in_range or readings[r, i] > p[r, _P_PROXIMITY]
            for i in _FLEE_STOP_SENSORS:
                blocked = blocked or readings[r, i] >= p[r, _P_FLEE_STOP]
            now = phase[r]
            # LOOK with an obstacle in range: commit to the spin that puts its bearing straight behind (the shorter
            # way; left from dead ahead, where the bearing's angle is 0 and the spin ±π).
            if now == _LOOK and in_range:
                spin = bearing[r] - np.pi if bearing[r] > 0.0 else bearing[r] + np.pi  # in (−π, π]: left when > 0
                steps = np.int64(np.rint((abs(spin) + p[r, _P_SPIN_LAG]) / p[r, _P_SPIN_RATE]))
                # No spin if it is already behind, within half a step.
                spin_steps[r] = 0 if abs(spin) * 2.0 < p[r, _P_SPIN_RATE] else steps
                spin_direction[r] = 1 if spin >= 0.0 else -1
                now = _SPIN
            # A spin of 0 steps left becomes the flee; a flee out of range, or close to something ahead, is done.
            if now == _SPIN and spin_steps[r] <= 0:
                now = _FLEE
            if now == _FLEE and (not in_range or blocked):
                now = _DONE
            wheels[r, 0], wheels[r, 1] = 0.0, 0.0
            if now == _SPIN:
                wheels[r, 0], wheels[r, 1] = -float(spin_direction[r]), float(spin_direction[r])
                spin_steps[r] -= 1
            elif now == _FLEE:
                wheels[r, 0], wheels[r, 1] = 1.0, 1.0
            phase[r] = now
            continue

        # The linear terms of `_build_weights`, exact in any order (see _READING_QUANTUM): the readings less their
        # thresholds, floored at 0, in units of _READING_QUANTUM (whole numbers), times the weights.
        for j in range(N_READINGS):
            units[j] = np.rint(max(readings[r, j] - floor[r, j], 0.0) * (1.0 / _READING_QUANTUM))
        for k in range(terms.shape[0]):
            total = 0.0
            for j in range(N_READINGS):
                total += weights[r, k, j] * units[j]
            terms[k] = total * _READING_QUANTUM
        speed = 1.0  # the share of its commands a behaviour drives at (wall following along a wall: wall_speed)
        if behaviour[r] == SEEK_LIGHT:
            # Each term of the steering law over the total of its readings.
            per_total = 1.0 / max(terms[_SEEK_TOTAL], _TINY)
            forward = min(max(terms[_SEEK_FORWARD] * per_total, 0.0), 1.0)
            turn = terms[_SEEK_TURN] * per_total + max(terms[_SEEK_TIE] * per_total, 0.0)
            # … and, while it drives towards a light, away from the side where an obstacle that is not lit (a brick,
            # not the lamp) is near, so that it slides round a nest's corner instead of pushing against it from
            # outside. In proportion to its forward speed: spinning in place towards a light behind it needs no
            # avoiding (a robot with a brick beside it and the lamp behind it would otherwise dither between the two
            # turns).
            sideways = 0.0
            for i in range(N_SENSORS):
                unlit = max(readings[r, i] - p[r, _P_PROXIMITY], 0.0) * max(
                    1.0 - readings[r, N_SENSORS + i] / p[r, _P_SEEK_LIT], 0.0
                )
                sideways += unlit * _SIN[i]
            turn -= p[r, _P_SEEK_AVOID] * sideways * forward
            # With seek_lamp_stop > 0 (beyond the paper): at a lit lamp (a front sensor reading that close and that
            # lit) it stops instead of pushing on.
            if p[r, _P_SEEK_LAMP_STOP] > 0.0:
                for i in _FRONT_SENSORS:
                    if readings[r, i] >= p[r, _P_SEEK_LAMP_STOP] and readings[r, N_SENSORS + i] >= p[r, _P_SEEK_LIT]:
                        forward, turn = 0.0, 0.0
        else:
            # Wall following: side = +1 for a wall on the left, −1 on the right, 0 for none seen by the six front
            # sensors (then the turn is 0 and the forward speed 1: full speed ahead on open floor).
            side = np.sign(terms[_WALL_SIDE_SEEN])  # the turn below holds u_left or u_right at the target
            turn = side * (
                p[r, _P_WALL_SIDE] * p[r, _P_WALL_TARGET] - (terms[_WALL_MEAN] + side * terms[_WALL_DIFFERENCE])
            )  # u_left/right
            forward = max(1.0 - terms[_WALL_SLOWING], 0.0)
            if side != 0.0:
                speed = p[r, _P_WALL_SPEED]
        # Both wheels divided by max(1, |fwd| + |turn|), which keeps them in [−1, 1] and their ratio (the curve).
        # The sum and difference come first, then one division each: rounding cannot then take a wheel past ±1.
        size = max(abs(forward) + abs(turn), 1.0)
        wheels[r, 0] = (forward - turn) / size
        wheels[r, 1] = (forward + turn) / size
        # Along a wall (one seen by the six front sensors) wall following goes at wall_speed of its commands; with no
        # wall in sight at full speed (SPEC §6). The default 1 multiplies by 1: the commands of before, bit for bit.
        if speed != 1.0:
            wheels[r, 0] = wheels[r, 0] * speed
            wheels[r, 1] = wheels[r, 1] * speed


def _behaviour(
    readings: np.ndarray, index: int, memory: BehaviourMemory | None, tuning: BehaviourConfig | None
) -> np.ndarray:
    readings = _check_readings(readings)
    n = len(readings)
    return act(np.full(n, index, dtype=np.intp), readings, memory, tuning=tuning)


def avoid_obstacles(
    readings: np.ndarray, memory: BehaviourMemory | None = None, tuning: BehaviourConfig | None = None
) -> np.ndarray:
    """Avoid obstacles (SPEC §6): turn its back on the obstacle seen and move away; none in range: stand still.

    Args:
        readings: (N, 16) the 8 normalised proximity readings then the 8 normalised light readings, in [0, 1].
        memory: the robots' memory, advanced by this step; default a fresh one (the first step after a selection).
        tuning: the behaviours' thresholds and gains; default `DEFAULT_TUNING`.

    Returns:
        (N, 2) left and right wheel commands in [−1, 1] (1: full speed, 5 mm per control step).

    Raises:
        ValueError: readings not of shape (N, 16), or a memory of another length.
    """
    return _behaviour(readings, AVOID_OBSTACLES, memory, tuning)


def seek_light(readings: np.ndarray, tuning: BehaviourConfig | None = None) -> np.ndarray:
    """Seek light (SPEC §6): head for the brightest light; none seen (all below light_threshold): stand still.

    Args:
        readings: (N, 16) the 8 normalised proximity readings then the 8 normalised light readings, in [0, 1].
        tuning: the behaviours' thresholds and gains; default `DEFAULT_TUNING`.

    Returns:
        (N, 2) left and right wheel commands in [−1, 1].

    Raises:
        ValueError: readings not of shape (N, 16).
    """
    return _behaviour(readings, SEEK_LIGHT, None, tuning)


def wall_following(readings: np.ndarray, tuning: BehaviourConfig | None = None) -> np.ndarray:
    """Wall following (SPEC §6): no wall in sight, full speed ahead; along a wall, follow it on the side it is seen.

    Args:
        readings: (N, 16) the 8 normalised proximity readings then the 8 normalised light readings, in [0, 1].
        tuning: the behaviours' thresholds and gains; default `DEFAULT_TUNING`.

    Returns:
        (N, 2) left and right wheel commands in [−1, 1].

    Raises:
        ValueError: readings not of shape (N, 16).
    """
    return _behaviour(readings, WALL_FOLLOWING, None, tuning)


def act(
    behaviour: np.ndarray,
    readings: np.ndarray,
    memory: BehaviourMemory | None = None,
    selected: np.ndarray | None = None,
    tuning: BehaviourConfig | None = None,
) -> np.ndarray:
    """Each robot's wheel commands under its chosen behaviour: the learner's action, every control step (SPEC §7).

    Args:
        behaviour: (N,) integer indices into BEHAVIOURS.
        readings: (N, 16) the 8 normalised proximity readings then the 8 normalised light readings, in [0, 1].
        memory: the robots' behaviour memory, advanced by this step (changed in place); default a fresh one, as
            if every robot had just selected its behaviour.
        selected: (N,) bool, the robots that selected a behaviour this step: their memory is reset first.
        tuning: the behaviours' thresholds and gains (the run's "behaviour" section); default `DEFAULT_TUNING`. One
            per robot (`config.RobotConfigs`) mixes tunings in one batch: each robot acts as it would alone with its
            own.

    Returns:
        (N, 2) left and right wheel commands in [−1, 1]; row i is `BEHAVIOURS[behaviour[i]]` of row i of readings.

    Raises:
        ValueError: readings not of shape (N, 16); behaviour not of shape (N,), not integers, or out of range; a
            memory or selected mask of another length.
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
    if memory is None:
        memory = BehaviourMemory.fresh(n)
    elif len(memory) != n:
        raise ValueError(f"a behaviour memory of {len(memory)} robots: expected one row per robot ({n})")
    if selected is not None:
        selected = np.asarray(selected, dtype=bool)
        if selected.shape != (n,):
            raise ValueError(f"selected of shape {selected.shape}: expected ({n},) booleans")
        memory.reset(selected)
    weights, floor, scalars = robot_tunings(DEFAULT_TUNING if tuning is None else tuning, n)
    c, s = np.zeros(n), np.zeros(n)
    looks = _avoid_looks(readings, behaviour, memory.phase, c, s, scalars)
    bearing = np.zeros(n)
    if looks.any():
        bearing[looks] = np.arctan2(s[looks], c[looks])
    wheels = np.empty((n, 2))
    _act(
        readings,
        behaviour,
        bearing,
        memory.phase,
        memory.spin_steps,
        memory.spin_direction,
        wheels,
        weights,
        floor,
        scalars,
    )
    return wheels
