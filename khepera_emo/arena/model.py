"""The MJCF model: every name the code reads from it, how it is built, and what is read off it once.

Both doors of the world (the batched runner in `world.py` and the composer task in `task.py`) build their
model through these functions from the same two files, `models/arena.xml` and `models/khepera.xml`, so that
the compiled models are the same (a test checks it). Every MJCF name the code uses is spelled once, here.
"""

from __future__ import annotations

import dataclasses
import functools
import pathlib

import mujoco
import numpy as np
from dm_control import mjcf

from khepera_emo.arena import paths

MODELS_DIR = paths.MODELS_DIR
ARENA_XML = MODELS_DIR / "arena.xml"
ROBOT_XML = MODELS_DIR / "khepera.xml"

# Names in models/khepera.xml.
ROBOT_MODEL_NAME = "khepera"
CHASSIS_GEOM = "chassis"
BASE_JOINTS = ("x", "y", "yaw")  # the chassis' planar joints: slide x, slide y (m), hinge about z (rad)
WHEEL_ACTUATORS = ("left_wheel", "right_wheel")
IR_SITES = tuple(f"ir{i}" for i in range(8))
BUMP_SENSOR = "bump"
HOME_KEYFRAME = "home"
# Names in models/arena.xml.
LAMP_GEOMS = ("lamp_0", "lamp_1", "lamp_2")
OBSTACLE_GROUP = 0  # the only geom group the IR and line-of-sight rays see
# Names the builder adds.
LAMP_SENSORS = tuple(f"bump_{lamp}" for lamp in LAMP_GEOMS)


def _load(path: pathlib.Path | str, what: str) -> mjcf.RootElement:
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} model file {str(path)!r} does not exist: expected an MJCF file")
    try:
        return mjcf.from_path(str(path))
    except Exception as error:  # lxml and dm_control raise many kinds; the user needs the file name.
        raise ValueError(f"{what} model file {str(path)!r} is not valid MJCF: {error}") from error


def load_arena_mjcf(path: pathlib.Path | str = ARENA_XML) -> mjcf.RootElement:
    """Loads the arena (floor, walls, bricks, lamps; no robot).

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: the file is not valid MJCF, or lacks a lamp.
    """
    root = _load(path, "arena")
    missing = [name for name in LAMP_GEOMS if root.find("geom", name) is None]
    if missing:
        raise ValueError(f"arena model file {str(path)!r} lacks the lamp geoms {missing}")
    return root


def load_robot_mjcf(path: pathlib.Path | str = ROBOT_XML) -> mjcf.RootElement:
    """Loads the Khepera robot, a planar body with its own joints (`BASE_JOINTS`).

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: the file is not valid MJCF, or lacks a part the world reads.
    """
    root = _load(path, "robot")
    parts = [("geom", CHASSIS_GEOM), ("sensor", BUMP_SENSOR)] + [("joint", name) for name in BASE_JOINTS]
    parts += [("site", name) for name in IR_SITES] + [("actuator", name) for name in WHEEL_ACTUATORS]
    missing = [f"{kind} {name!r}" for kind, name in parts if root.find(kind, name) is None]
    if missing:
        raise ValueError(f"robot model file {str(path)!r} lacks {', '.join(missing)}")
    return root


def add_world_sensors(arena: mjcf.RootElement, robot: mjcf.RootElement, n_substeps: int) -> None:
    """Adds what joins robot and arena: one contact sensor per lamp, all keeping one sample per substep.

    A lamp is bumped when the chassis touches it (§3.1); the sensors' history of `n_substeps` samples lets the
    world see a contact on any substep of a control step after stepping them all in C.

    Args:
        arena: the arena root, with the robot already attached.
        robot: the robot root.
        n_substeps: physics substeps per control step.
    """
    chassis = robot.find("geom", CHASSIS_GEOM)
    robot.find("sensor", BUMP_SENSOR).nsample = n_substeps
    for lamp, sensor in zip(LAMP_GEOMS, LAMP_SENSORS, strict=True):
        arena.sensor.add(
            "contact",
            name=sensor,
            geom1=chassis,
            geom2=arena.find("geom", lamp),
            data="found",
            nsample=n_substeps,
        )


def substeps(timestep: float, control_dt: float) -> int:
    """Physics substeps per control step: control_dt over the physics timestep, which must divide it.

    Raises:
        ValueError: control_dt is not a whole number of timesteps.
    """
    n = round(control_dt / timestep)
    if n < 1 or abs(n * timestep - control_dt) > 1e-9:
        raise ValueError(f"control_dt={control_dt!r}: expected a whole multiple of the timestep {timestep} s")
    return n


def build_world_mjcf(
    control_dt: float, arena_xml: pathlib.Path | str = ARENA_XML, robot_xml: pathlib.Path | str = ROBOT_XML
) -> mjcf.RootElement:
    """The arena with the robot attached (on its own planar joints) and the world's sensors: the runner's model.

    The composer task builds the same tree through the same functions (`task.py`).
    """
    arena = load_arena_mjcf(arena_xml)
    robot = load_robot_mjcf(robot_xml)
    arena.attach(robot)
    add_world_sensors(arena, robot, substeps(float(arena.option.timestep), control_dt))
    return arena


def compile_mjcf(root: mjcf.RootElement) -> mujoco.MjModel:
    """Compiles an MJCF tree exactly as dm_control's Physics does, and returns the raw MjModel."""
    return mjcf.Physics.from_mjcf_model(root).model.ptr


@functools.cache
def sensor_angles() -> np.ndarray:
    """(8,) the axes of the IR and light sensors in the robot frame, rad: the yaw of sites ir0 … ir7 as
    models/khepera.xml writes it (`euler="0 0 θ"`, degrees), for the behaviours.

    The compiled model gives the same axes to within 1e-15 rad (`Layout.sensor_yaw`, which the world's rays
    use; a test compares them); reading the file's degrees keeps the behaviours' arithmetic exact.

    Raises:
        ValueError: a sensor site that is turned about another axis than z, or written in other units.
    """
    robot = mjcf.from_path(str(ROBOT_XML))
    if robot.compiler.angle not in (None, "degree"):
        raise ValueError(f"{ROBOT_XML}: compiler angle={robot.compiler.angle!r}: expected degree")
    angles = []
    for name in IR_SITES:
        site = robot.find("site", name)
        euler = np.zeros(3) if site.euler is None else np.asarray(site.euler, dtype=float)
        if site.euler is None and (site.quat is not None or site.axisangle is not None or site.zaxis is not None):
            raise ValueError(f'{ROBOT_XML}: site {name!r}: expected its orientation as euler="0 0 yaw"')
        if euler[0] != 0 or euler[1] != 0:
            raise ValueError(f"{ROBOT_XML}: site {name!r} euler={euler.tolist()}: expected a turn about z only")
        angles.append(euler[2])
    result = np.radians(angles)
    result.flags.writeable = False
    return result


@dataclasses.dataclass(frozen=True)
class Layout:
    """What the world reads off a compiled model once: indices, offsets and static geometry.

    Attributes:
        n_substeps: physics substeps per control step.
        pose_qpos: address in qpos of the robot's pose: x, y (m) and yaw (rad), in that order (`BASE_JOINTS`).
        actuators: ctrl indices of the left and right wheel servos.
        robot_radius: the chassis' radius, m.
        lamp_half: half the side of a lamp's square, m.
        sensor_xy: (8, 2) IR sensor positions in the robot frame, m.
        sensor_z: height of the IR sensors above the robot frame's origin, m.
        sensor_yaw: (8,) IR sensor axes in the robot frame, rad.
        contact_history: (1 + n_lamps, n_substeps) indices into MjData.history of the per-substep values of the
            chassis contact sensor (row 0) and the lamp contact sensors.
        lamp_xy: (n_lamps, 2) lamp centres, m.
        lamp_geoms: (n_lamps,) geom ids of the lamps.
        lamp_axis: (n_lamps, 2) unit vectors from each lamp out through its nest's opening.
        obstacle_geoms: (n_obstacles,) geom ids of the obstacle boxes (walls, nests' walls, lamps), in model order.
        obstacle_center: (n_obstacles, 2) centres of the obstacle boxes, m.
        obstacle_rot: (n_obstacles, 2, 2) box axes in world coordinates (columns).
        obstacle_half: (n_obstacles, 2) half extents along those axes, m.
        obstacle_bound: (n_obstacles,) radius of each box's bounding circle in the plane, m.
        home_qpos: the home keyframe's qpos.
    """

    n_substeps: int
    pose_qpos: int
    actuators: np.ndarray
    robot_radius: float
    lamp_half: float
    sensor_xy: np.ndarray
    sensor_z: float
    sensor_yaw: np.ndarray
    contact_history: np.ndarray
    lamp_xy: np.ndarray
    lamp_geoms: np.ndarray
    lamp_axis: np.ndarray
    obstacle_geoms: np.ndarray
    obstacle_center: np.ndarray
    obstacle_rot: np.ndarray
    obstacle_half: np.ndarray
    obstacle_bound: np.ndarray
    home_qpos: np.ndarray

    @property
    def n_lamps(self) -> int:
        return len(self.lamp_geoms)


def _named(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    """Id of a named element, found with or without the attachment prefix of the robot."""
    for candidate in (name, f"{ROBOT_MODEL_NAME}/{name}"):
        index = mujoco.mj_name2id(model, kind, candidate)
        if index >= 0:
            return index
    raise ValueError(f"the compiled model has no {kind.name[6:].lower()} named {name!r}")


def _history_values(model: mujoco.MjModel, sensor: int, n_substeps: int) -> np.ndarray:
    """Indices into MjData.history of a scalar sensor's last n_substeps values.

    MuJoCo lays a sensor's history out as [cursor, spare, n sample times, n sample values] (checked by a
    test that steps a contact and reads it back).
    """
    nsample = int(model.sensor_history[sensor, 0])
    if nsample != n_substeps or int(model.sensor_dim[sensor]) != 1:
        raise ValueError(
            f"sensor {sensor} keeps {nsample} samples of dimension {model.sensor_dim[sensor]}: expected "
            f"{n_substeps} samples of dimension 1 (one per substep)"
        )
    start = int(model.sensor_historyadr[sensor]) + 2 + nsample
    return np.arange(start, start + nsample)


def base_qpos(model: mujoco.MjModel) -> int:
    """Address in qpos of the robot's pose (x, y, yaw: `BASE_JOINTS`, consecutive).

    Raises:
        ValueError: the robot's base joints are missing, of another type, or not consecutive.
    """
    expected = (mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE)
    joints = [_named(model, mujoco.mjtObj.mjOBJ_JOINT, name) for name in BASE_JOINTS]
    addresses = [int(model.jnt_qposadr[j]) for j in joints]
    if [model.jnt_type[j] for j in joints] != list(expected) or addresses != list(
        range(addresses[0], addresses[0] + 3)
    ):
        raise ValueError(f"the robot's base joints {BASE_JOINTS}: expected slide, slide, hinge, consecutive in qpos")
    return addresses[0]


def pose_of(qpos: np.ndarray, layout: Layout) -> tuple[np.ndarray, np.ndarray]:
    """(N, nq) qpos → the robots' centres (N, 2), m, and headings (N,), rad in [−π, π)."""
    start = layout.pose_qpos
    # The yaw joint is unbounded; the world's geometry wants a heading in one turn.
    return qpos[:, start : start + 2].copy(), np.remainder(qpos[:, start + 2] + np.pi, 2 * np.pi) - np.pi


def write_pose(qpos: np.ndarray, layout: Layout, rows: np.ndarray, poses: np.ndarray) -> None:
    """Writes poses (len(rows), 3: x, y m; yaw rad) into the given rows of (N, nq) qpos, in place."""
    qpos[rows, layout.pose_qpos : layout.pose_qpos + 3] = poses


def read_layout(model: mujoco.MjModel, n_substeps: int) -> Layout:
    """Reads the world's indices and static geometry off a compiled model (see `Layout`)."""
    obj = mujoco.mjtObj
    chassis = _named(model, obj.mjOBJ_GEOM, CHASSIS_GEOM)
    pose_qpos = base_qpos(model)

    # Poses of the IR sites in the robot frame: place the robot at the origin and read them off.
    data = mujoco.MjData(model)
    home = _named(model, obj.mjOBJ_KEY, HOME_KEYFRAME)
    mujoco.mj_resetDataKeyframe(model, data, home)
    data.qpos[pose_qpos : pose_qpos + 3] = 0.0
    mujoco.mj_kinematics(model, data)
    sites = [_named(model, obj.mjOBJ_SITE, name) for name in IR_SITES]
    sensor_xy = data.site_xpos[sites, :2].copy()
    sensor_z = float(np.mean(data.site_xpos[sites, 2]))
    axes = data.site_xmat[sites].reshape(-1, 3, 3)[:, :, 0]  # each site's x axis
    sensor_yaw = np.arctan2(axes[:, 1], axes[:, 0])

    sensors = [_named(model, obj.mjOBJ_SENSOR, BUMP_SENSOR)]
    sensors += [_named(model, obj.mjOBJ_SENSOR, name) for name in LAMP_SENSORS]
    contact_history = np.stack([_history_values(model, s, n_substeps) for s in sensors])

    lamp_geoms = np.array([_named(model, obj.mjOBJ_GEOM, name) for name in LAMP_GEOMS])
    obstacles = np.flatnonzero(
        (model.geom_group == OBSTACLE_GROUP)
        & (model.geom_type == mujoco.mjtGeom.mjGEOM_BOX)
        & (model.body_weldid[model.geom_bodyid] == 0)
    )
    xmat = data.geom_xmat[obstacles].reshape(-1, 3, 3)
    # The world treats obstacles as rectangles in the plane (`raycast.py`): boxes turned about z only, standing on
    # the floor and taller than the sensors.
    bottom = data.geom_xpos[obstacles, 2] - model.geom_size[obstacles, 2]
    top = data.geom_xpos[obstacles, 2] + model.geom_size[obstacles, 2]
    if not np.allclose(xmat[:, 2, 2], 1.0, atol=1e-12) or (bottom > sensor_z).any() or (top < sensor_z).any():
        raise ValueError(
            f"obstacle boxes {obstacles.tolist()}: expected boxes turned about z only, reaching from below to above "
            f"the IR sensors' height {sensor_z} m"
        )
    rot = xmat[:, :2, :2]
    return Layout(
        n_substeps=n_substeps,
        pose_qpos=pose_qpos,
        actuators=np.array([_named(model, obj.mjOBJ_ACTUATOR, name) for name in WHEEL_ACTUATORS]),
        robot_radius=float(model.geom_size[chassis, 0]),
        lamp_half=float(model.geom_size[lamp_geoms[0], 0]),
        sensor_xy=sensor_xy,
        sensor_z=sensor_z,
        sensor_yaw=sensor_yaw,
        contact_history=contact_history,
        lamp_xy=data.geom_xpos[lamp_geoms, :2].copy(),
        lamp_geoms=lamp_geoms,
        lamp_axis=data.geom_xmat[lamp_geoms].reshape(-1, 3, 3)[:, :2, 0].copy(),
        obstacle_geoms=obstacles.astype(np.int32),
        obstacle_center=data.geom_xpos[obstacles, :2].copy(),
        obstacle_rot=rot.copy(),
        obstacle_half=model.geom_size[obstacles, :2].copy(),
        obstacle_bound=np.hypot(model.geom_size[obstacles, 0], model.geom_size[obstacles, 1]),
        home_qpos=model.key_qpos[home].copy(),
    )
