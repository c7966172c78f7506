"""Physics fidelity: does a physics setting (timestep, solver options) make the robot behave as a fine reference?

Issue 10's suite measures any `PhysicsSetting` of the runner's model against `REFERENCE` (1 ms steps, the same
model otherwise), noise-free, on one robot in raw MuJoCo (the world's logic plays no part):

- `drive`: a robot placed at a pose, driven by wheel commands (−1 … 1, the world's `ctrl = command · v_max`) for
  a number of control steps, traced per control step (`Trace`);
- full speed covers v_max · control_dt per step; a spin in place turns at 2 v_max / wheel base;
- straight driving and a curve follow the reference's path (`path_error`);
- driving at full speed into a wall, a brick and a lamp (`IMPACTS`) touches it on the reference's control step,
  never passes into it, and stops;
- the wheel servos do not overshoot (`servo_overshoot`).

`tests/test_physics.py` holds the suite's tolerances, calibrated once on the 5 × 10 ms setting and frozen;
`benchmarks/physics_settings.py` tabulates candidates against it (models/README.md says why the chosen one).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import mujoco
import numpy as np

from khepera_emo.arena import model as model_lib
from khepera_emo.config import WorldConfig

CONTROL_DT = WorldConfig().control_dt  # s
V_MAX = WorldConfig().v_max  # m/s
NOMINAL_STEP = V_MAX * CONTROL_DT  # m per control step at full speed (SPEC §1: 5 mm)
WHEEL_BASE = 0.05  # m between the wheels' contact points (models/README.md, R3)
NOMINAL_TURN = 2 * V_MAX / WHEEL_BASE * CONTROL_DT  # rad per control step of a spin in place at full speed

# The suite's tolerances, calibrated once on the 5 × 10 ms setting and frozen (never relax them to let a faster
# setting pass). Measured on 5 × 10 ms: steady speed and spin rate 1.2 % under nominal; paths 0.50 mm (straight)
# and 0.74 mm (curve) from the reference after 200 steps; wheel servo overshoot 5.1 %, the robot's speed
# overshoot 1.2 %; impacts on the reference's control step, at most 0.17 mm deep.
RATE_TOLERANCE = 0.02  # ± share of the nominal speed and spin rate
STRAIGHT_TOLERANCE = max(1.5 * 0.496e-3, 1e-3)  # m: 1.5 × the 5 × 10 ms deviation, or 1 mm
CURVE_TOLERANCE = max(1.5 * 0.743e-3, 1e-3)  # m
SERVO_OVERSHOOT = 1.5 * 0.0507  # share of a change of the wheel servos' target
SPEED_OVERSHOOT = 0.05  # the robot's peak speed from rest to full over its steady speed, minus 1
DEPTH = 1e-3  # m: the deepest the chassis may go past an obstacle's face
STOPPED = 1e-4  # m: the most it may move over the last 20 of 60 steps pushing against an obstacle


@dataclasses.dataclass(frozen=True)
class PhysicsSetting:
    """A physics setting of the runner's model: the timestep and any other `<option>` attributes.

    Attributes:
        timestep: s; must divide the control step.
        options: other MJCF `<option>` attributes, as (name, value) pairs, e.g. (("iterations", 20),).
    """

    timestep: float
    options: tuple[tuple[str, Any], ...] = ()

    @property
    def substeps(self) -> int:
        return model_lib.substeps(self.timestep, CONTROL_DT)

    def label(self) -> str:
        extra = "".join(f", {name}={value}" for name, value in self.options)
        return f"{self.substeps} × {self.timestep * 1000:g} ms{extra}"


REFERENCE = PhysicsSetting(0.001)


def current_setting() -> PhysicsSetting:
    """The setting the runner uses: `models/arena.xml`'s `<option>` as it stands (no overrides)."""
    return PhysicsSetting(float(model_lib.load_arena_mjcf().option.timestep))


def build_model(setting: PhysicsSetting) -> mujoco.MjModel:
    """The runner's model (`model.build_world_mjcf`) with the setting's timestep and options."""
    arena = model_lib.load_arena_mjcf()
    arena.option.timestep = setting.timestep
    for name, value in setting.options:
        setattr(arena.option, name, value)
    robot = model_lib.load_robot_mjcf()
    arena.attach(robot)
    model_lib.add_world_sensors(arena, robot, setting.substeps)
    return model_lib.compile_mjcf(arena)


@dataclasses.dataclass
class Trace:
    """One robot's run, per control step (after it).

    Attributes:
        xy: (T, 2) centre, m. yaw: (T,) heading, rad (unwrapped).
        contact: (T,) the chassis touched an obstacle on some substep.
        penetration: (T,) deepest chassis contact on the step's substeps, m (0 without contact).
        wheel_speed: (T × substeps, 2) the wheel servos' speeds after every substep, m/s.
        target: (T, 2) the servos' targets, m/s.
        warnings: MuJoCo warnings raised during the run.
        finite: no NaN or infinity appeared in the state.
    """

    xy: np.ndarray
    yaw: np.ndarray
    contact: np.ndarray
    penetration: np.ndarray
    wheel_speed: np.ndarray
    target: np.ndarray
    warnings: int
    finite: bool


def drive(setting: PhysicsSetting, pose: tuple[float, float, float], commands: np.ndarray) -> Trace:
    """Places one robot at `pose` (x, y m; yaw rad), at rest, and drives it with `commands`.

    Args:
        setting: the physics setting.
        pose: the start pose.
        commands: (T, 2) left and right wheel commands per control step, in [−1, 1] (no motor noise); the
            world's ctrl = command · v_max.
    """
    model = build_model(setting)
    layout = model_lib.read_layout(model, setting.substeps)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home"))
    model_lib.write_pose(data.qpos[None], layout, np.array([0]), np.array([pose]))
    mujoco.mj_forward(model, data)
    chassis = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{model_lib.ROBOT_MODEL_NAME}/chassis")
    commands = np.asarray(commands, dtype=float)
    n, substeps = len(commands), setting.substeps
    xy, yaw = np.zeros((n, 2)), np.zeros(n)
    contact, penetration = np.zeros(n, dtype=bool), np.zeros(n)
    wheel_speed = np.zeros((n * substeps, 2))
    target = commands * V_MAX
    for step in range(n):
        data.ctrl[layout.actuators] = target[step]
        for sub in range(substeps):
            mujoco.mj_step(model, data)
            wheel_speed[step * substeps + sub] = data.actuator_velocity[layout.actuators]
            for k in range(data.ncon):
                c = data.contact[k]
                if chassis in (c.geom1, c.geom2):
                    contact[step] = True
                    penetration[step] = max(penetration[step], -float(c.dist))
        position, heading = model_lib.pose_of(data.qpos[None], layout)
        xy[step], yaw[step] = position[0], heading[0]
    return Trace(
        xy=xy,
        yaw=np.unwrap(yaw),
        contact=contact,
        penetration=penetration,
        wheel_speed=wheel_speed,
        target=target,
        warnings=int(sum(w.number for w in data.warning)),
        finite=bool(np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()),
    )


def steady_speed(trace: Trace, skip: int = 20) -> float:
    """Mean distance covered per control step after `skip` steps of acceleration, m."""
    return float(np.linalg.norm(np.diff(trace.xy[skip:], axis=0), axis=1).mean())


def steady_turn_rate(trace: Trace, skip: int = 20) -> float:
    """Mean |heading change| per control step after `skip` steps, rad."""
    return float(np.abs(np.diff(trace.yaw[skip:])).mean())


def path_error(trace: Trace, reference: Trace) -> float:
    """Largest distance between the two runs' centres at the same control step, m."""
    return float(np.linalg.norm(trace.xy - reference.xy, axis=1).max())


def servo_overshoot(trace: Trace) -> float:
    """The wheel servos' largest overshoot of a change of target, as a share of the change.

    For every control step whose target differs from the previous one (from rest at the start), the substeps'
    wheel speeds beyond the new target, in the direction of the change, over the size of the change.
    """
    substeps = len(trace.wheel_speed) // len(trace.target)
    previous = np.vstack([np.zeros((1, 2)), trace.target[:-1]])
    worst = 0.0
    for step in np.flatnonzero(np.any(trace.target != previous, axis=1)):
        change = trace.target[step] - previous[step]
        # The transient lasts until the next change of target, or to the end.
        later = np.flatnonzero(np.any(trace.target[step + 1 :] != trace.target[step], axis=1))
        end = step + 1 + (later[0] if len(later) else len(trace.target) - step - 1)
        speeds = trace.wheel_speed[step * substeps : end * substeps]
        for wheel in range(2):
            if change[wheel] != 0:
                beyond = (speeds[:, wheel] - trace.target[step, wheel]) * np.sign(change[wheel])
                worst = max(worst, float(beyond.max()) / abs(change[wheel]))
    return worst


# Full speed, head-on, into a wall, a brick and a lamp (x, y, yaw): each 72–83 mm from its face.
IMPACTS = {
    "wall": ((0.40, -0.25, 0.0), 0.5, 0),  # the east wall's inner face, x = 0.5
    "brick": ((0.36, -0.44, np.pi), 0.25, 0),  # the east side wall of lamp_2's nest, outer face x = 0.25
    "lamp": ((0.15, -0.34, -np.pi / 2), -0.443, 1),  # lamp_2 through its nest's opening, face y = −0.443
}


def impact(setting: PhysicsSetting, name: str, steps: int = 60) -> tuple[Trace, float]:
    """Drives at full speed into `IMPACTS[name]` for `steps` steps.

    Returns:
        The trace, and the closest the chassis's edge came to the target's face beyond it, m (positive when the
        chassis went past the face: it passed into the obstacle).
    """
    pose, face, axis = IMPACTS[name]
    trace = drive(setting, pose, np.ones((steps, 2)))
    heading = np.array([np.cos(pose[2]), np.sin(pose[2])])[axis]
    robot_radius = model_lib.read_layout(build_model(setting), setting.substeps).robot_radius
    edge = trace.xy[:, axis] + robot_radius * heading
    past = float(((edge - face) * np.sign(heading)).max())
    return trace, past


def first_contact(trace: Trace) -> int:
    """The first control step (1-based) on which the chassis touched something; 0 if it never did."""
    touched = np.flatnonzero(trace.contact)
    return int(touched[0]) + 1 if len(touched) else 0


def straight_commands(steps: int = 200) -> np.ndarray:
    """Half speed ahead (200 steps cover 0.5 m: the open floor is 1 m across)."""
    return np.full((steps, 2), 0.5)


def curve_commands(steps: int = 200) -> np.ndarray:
    """A left curve: right wheel at full speed, left at half."""
    return np.tile([0.5, 1.0], (steps, 1))


def servo_commands() -> np.ndarray:
    """Steps of the targets: from rest to full, to a stop, to full reverse, to a spin, to rest (20 steps each)."""
    return np.repeat([[1.0, 1.0], [0.0, 0.0], [-1.0, -1.0], [1.0, -1.0], [0.0, 0.0]], 20, axis=0)


OPEN_FLOOR = (-0.25, 0.15, 0.0)  # facing 0.5 m of open floor east, and room for the curve's 0.15 m loops


def evaluate(setting: PhysicsSetting, reference: dict[str, Any] | None = None) -> dict[str, Any]:
    """Every measure of the suite for one setting, each with whether it passes.

    Args:
        setting: the setting.
        reference: `evaluate(REFERENCE)["traces"]`, to reuse (computed when None).

    Returns:
        {"measures": {name: value}, "passes": {name: bool}, "traces": the paths and impacts}.
    """
    if reference is None and setting != REFERENCE:
        reference = evaluate(REFERENCE)["traces"]
    full = drive(setting, OPEN_FLOOR, np.ones((40, 2)))
    spin = drive(setting, OPEN_FLOOR, np.tile([1.0, -1.0], (60, 1)))
    paths = {
        "straight": drive(setting, OPEN_FLOOR, straight_commands()),
        "curve": drive(setting, OPEN_FLOOR, curve_commands()),
    }
    servo = drive(setting, OPEN_FLOOR, servo_commands())
    impacts = {name: impact(setting, name) for name in IMPACTS}
    reference = reference or {"paths": paths, "impacts": impacts}
    speed = steady_speed(full)
    measures = {
        "speed_error": speed / NOMINAL_STEP - 1,
        "turn_error": steady_turn_rate(spin) / NOMINAL_TURN - 1,
        "straight_mm": path_error(paths["straight"], reference["paths"]["straight"]) * 1000,
        "curve_mm": path_error(paths["curve"], reference["paths"]["curve"]) * 1000,
        "servo_overshoot": servo_overshoot(servo),
        "speed_overshoot": float(np.linalg.norm(np.diff(full.xy, axis=0), axis=1).max() / speed - 1),
        "contact_step_offset": max(
            abs(first_contact(trace) - first_contact(reference["impacts"][name][0]))
            for name, (trace, _) in impacts.items()
        ),
        "depth_mm": max(past for _, past in impacts.values()) * 1000,
        "creep_mm": max(float(np.linalg.norm(t.xy[-1] - t.xy[-20])) for t, _ in impacts.values()) * 1000,
        "warnings": sum(t.warnings for t in (full, spin, servo, *paths.values(), *(t for t, _ in impacts.values()))),
    }
    passes = {
        "speed_error": abs(measures["speed_error"]) <= RATE_TOLERANCE,
        "turn_error": abs(measures["turn_error"]) <= RATE_TOLERANCE,
        "straight_mm": measures["straight_mm"] <= STRAIGHT_TOLERANCE * 1000,
        "curve_mm": measures["curve_mm"] <= CURVE_TOLERANCE * 1000,
        "servo_overshoot": measures["servo_overshoot"] < SERVO_OVERSHOOT,
        "speed_overshoot": measures["speed_overshoot"] < SPEED_OVERSHOOT,
        "contact_step_offset": measures["contact_step_offset"] <= 1,
        "depth_mm": measures["depth_mm"] < DEPTH * 1000,
        "creep_mm": measures["creep_mm"] < STOPPED * 1000,
        "warnings": measures["warnings"] == 0,
    }
    return {"measures": measures, "passes": passes, "traces": {"paths": paths, "impacts": impacts}}
