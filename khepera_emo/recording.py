"""MCAP logs of one robot's run: its trajectory, lamps and emotion traces, readable by Foxglove and by us.

`record` drives a real learning run (`trial.run_batch` with one robot) and writes one message per step per
topic from its `on_step` hook, so the log is the code path of the experiment, not a re-implementation. Every
message is JSON with a JSON schema; log times are simulated time, step × control_dt, in nanoseconds.

Topics::

    /tf                   foxglove.FrameTransform  every step: world → robot pose
    /scene/arena          foxglove.SceneUpdate     once at t = 0: floor, walls, bricks (from the MJCF model)
    /scene/lamps          foxglove.SceneUpdate     at step 1 and when a lamp changes: dark / lit / releasing
    /scene/robot          foxglove.SceneUpdate     at step 1 and when the dominant emotion changes: its colour
    /robot/state          x, y (m), heading (rad), collision
    /sensations           the 8 sensations (SPEC §3), one field each
    /feelings             the 8 feelings (Eq. 5)
    /hormones             the 8 hormones (Eq. 6)
    /emotion/intensities  the 4 emotion intensities (Eq. 4)
    /emotion/dominant     index (−1 for none) and name ("neutral" for none)
    /reinforcement        R_e (Eq. 12–13) and the reward the controller learns from
    /behaviour            the behaviour driving this step, and whether the controller ran (a trigger)
    /trigger              only on trigger steps: the cause (SPEC §8) and the behaviour selected
    /energy               energy, energy gained this step, death
    /wheels               the behaviour's normalised wheel commands in [−1, 1] and the motor usage u
    /lamps                per lamp: lit, release window open, bumped

A metadata record "khepera-emo" written first holds the settings, the three configs, versions and the git
commit; "khepera-emo/statistics" written last holds the run's period statistics (only in a complete file).

`read_recording` returns a run as numpy arrays (`Recording`) or a pandas DataFrame (`Recording.frame()`); a
truncated file (a writer killed mid-run) gives the complete messages it holds, with a
`TruncatedRecordingWarning`.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import pathlib
import warnings
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np
import pandas as pd
from mcap.records import Channel, Footer, Message, Metadata
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from khepera_emo import behaviors, results, trial
from khepera_emo import model as model_lib
from khepera_emo.config import (
    DOMINANT_NAMES,
    EMOTION_NAMES,
    FEELING_NAMES,
    ControllerConfig,
    EmotionConfig,
    WorldConfig,
    controller_spec,
)
from khepera_emo.triggering import TriggerCause

FORMAT_VERSION = 1
METADATA_NAME = "khepera-emo"
STATISTICS_NAME = "khepera-emo/statistics"
NS_PER_S = 1_000_000_000
PAPER_PERIOD = 50_000  # steps per statistics period of the paper (§3.5): the longest period a recording uses

# Display colours (r, g, b in [0, 1]) of the dominant emotion, shared by Foxglove, the replay and the notebooks.
DOMINANT_COLOURS: dict[str, tuple[float, float, float]] = {
    "happiness": (0.20, 0.75, 0.30),  # green
    "sadness": (0.20, 0.40, 0.90),  # blue
    "fear": (0.60, 0.30, 0.80),  # purple
    "anger": (0.85, 0.15, 0.15),  # red
    "neutral": (0.60, 0.60, 0.60),  # grey
}
# A lamp's three looks: exhausted (dark), lit, and lit with its release window open.
LAMP_STATES = ("dark", "lit", "releasing")
LAMP_DARK_SCALE = 0.3  # a dark lamp is its material colour × this
LAMP_RELEASING_COLOUR = (1.0, 1.0, 0.85)  # near white: it is giving energy


class RecordingError(ValueError):
    """A file that cannot be read as a khepera-emo recording; the message names the file."""


class TruncatedRecordingWarning(UserWarning):
    """A recording ends before its footer (its writer stopped mid-run); only its complete messages are read."""


def dominant_name(index: int) -> str:
    """The name of a dominant-emotion index (−1 → "neutral")."""
    return DOMINANT_NAMES[index] if index >= 0 else "neutral"


# ----------------------------------------------------------------------------------------------------------
# JSON schemas: the two Foxglove ones we use (minimal subsets of foxglove/schemas, every field we write
# required) and our per-step topics.


def _obj(properties: dict[str, Any], title: str | None = None) -> dict[str, Any]:
    schema: dict[str, Any] = {"type": "object", "properties": properties, "required": list(properties)}
    if title:
        schema["title"] = title
    return schema


_NUMBER = {"type": "number"}
_INTEGER = {"type": "integer"}
_BOOLEAN = {"type": "boolean"}
_STRING = {"type": "string"}
_TIME = _obj({"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}}, "time")
_DURATION = _obj({"sec": _INTEGER, "nsec": {"type": "integer", "minimum": 0}}, "duration")
_VECTOR3 = _obj({"x": _NUMBER, "y": _NUMBER, "z": _NUMBER}, "foxglove.Vector3")
_QUATERNION = _obj({"x": _NUMBER, "y": _NUMBER, "z": _NUMBER, "w": _NUMBER}, "foxglove.Quaternion")
_POSE = _obj({"position": _VECTOR3, "orientation": _QUATERNION}, "foxglove.Pose")
_COLOR = _obj({"r": _NUMBER, "g": _NUMBER, "b": _NUMBER, "a": _NUMBER}, "foxglove.Color")
_CUBE = _obj({"pose": _POSE, "size": _VECTOR3, "color": _COLOR}, "foxglove.CubePrimitive")
_SPHERE = _obj({"pose": _POSE, "size": _VECTOR3, "color": _COLOR}, "foxglove.SpherePrimitive")
_CYLINDER = _obj(
    {"pose": _POSE, "size": _VECTOR3, "bottom_scale": _NUMBER, "top_scale": _NUMBER, "color": _COLOR},
    "foxglove.CylinderPrimitive",
)
_ARRAY = {"type": "array"}  # primitive kinds we never fill: sent empty, described loosely
_ENTITY = _obj(
    {
        "timestamp": _TIME,
        "frame_id": _STRING,
        "id": _STRING,
        "lifetime": _DURATION,
        "frame_locked": _BOOLEAN,
        "metadata": _ARRAY,
        "arrows": _ARRAY,
        "cubes": {"type": "array", "items": _CUBE},
        "spheres": {"type": "array", "items": _SPHERE},
        "cylinders": {"type": "array", "items": _CYLINDER},
        "lines": _ARRAY,
        "triangles": _ARRAY,
        "texts": _ARRAY,
        "models": _ARRAY,
    },
    "foxglove.SceneEntity",
)
FOXGLOVE_SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.FrameTransform": _obj(
        {
            "timestamp": _TIME,
            "parent_frame_id": _STRING,
            "child_frame_id": _STRING,
            "translation": _VECTOR3,
            "rotation": _QUATERNION,
        },
        "foxglove.FrameTransform",
    ),
    "foxglove.SceneUpdate": _obj(
        {"deletions": _ARRAY, "entities": {"type": "array", "items": _ENTITY}}, "foxglove.SceneUpdate"
    ),
}


def _step_schema(title: str, fields: dict[str, Any]) -> dict[str, Any]:
    return _obj({"timestamp": _TIME, "step": _INTEGER, **fields}, title)


def _named(names: tuple[str, ...]) -> dict[str, Any]:
    return {name: _NUMBER for name in names}


def _lamp_flags() -> dict[str, Any]:
    return {"type": "array", "items": _BOOLEAN}


# topic → (schema name, schema). Per-step topics come first, in the order they are written each step.
TOPICS: dict[str, tuple[str, dict[str, Any]]] = {
    "/tf": ("foxglove.FrameTransform", FOXGLOVE_SCHEMAS["foxglove.FrameTransform"]),
    "/robot/state": (
        "khepera_emo.RobotState",
        _step_schema("khepera_emo.RobotState", {"x": _NUMBER, "y": _NUMBER, "heading": _NUMBER, "collision": _BOOLEAN}),
    ),
    "/sensations": ("khepera_emo.Sensations", _step_schema("khepera_emo.Sensations", _named(FEELING_NAMES))),
    "/feelings": ("khepera_emo.Feelings", _step_schema("khepera_emo.Feelings", _named(FEELING_NAMES))),
    "/hormones": ("khepera_emo.Hormones", _step_schema("khepera_emo.Hormones", _named(FEELING_NAMES))),
    "/emotion/intensities": (
        "khepera_emo.EmotionIntensities",
        _step_schema("khepera_emo.EmotionIntensities", _named(EMOTION_NAMES)),
    ),
    "/emotion/dominant": (
        "khepera_emo.DominantEmotion",
        _step_schema("khepera_emo.DominantEmotion", {"index": _INTEGER, "name": _STRING}),
    ),
    "/reinforcement": (
        "khepera_emo.Reinforcement",
        _step_schema("khepera_emo.Reinforcement", {"emotion_reward": _NUMBER, "reward": _NUMBER}),
    ),
    "/behaviour": (
        "khepera_emo.Behaviour",
        _step_schema("khepera_emo.Behaviour", {"index": _INTEGER, "name": _STRING, "triggered": _BOOLEAN}),
    ),
    "/energy": (
        "khepera_emo.Energy",
        _step_schema("khepera_emo.Energy", {"energy": _NUMBER, "gained": _NUMBER, "dead": _BOOLEAN}),
    ),
    "/wheels": (
        "khepera_emo.Wheels",
        _step_schema("khepera_emo.Wheels", {"left": _NUMBER, "right": _NUMBER, "motor_usage": _NUMBER}),
    ),
    "/lamps": (
        "khepera_emo.Lamps",
        _step_schema(
            "khepera_emo.Lamps", {"lit": _lamp_flags(), "window_open": _lamp_flags(), "bumped": _lamp_flags()}
        ),
    ),
    "/trigger": (
        "khepera_emo.Trigger",
        _step_schema(
            "khepera_emo.Trigger",
            {"cause": _INTEGER, "cause_name": _STRING, "behaviour": _INTEGER, "behaviour_name": _STRING},
        ),
    ),
    "/scene/arena": ("foxglove.SceneUpdate", FOXGLOVE_SCHEMAS["foxglove.SceneUpdate"]),
    "/scene/lamps": ("foxglove.SceneUpdate", FOXGLOVE_SCHEMAS["foxglove.SceneUpdate"]),
    "/scene/robot": ("foxglove.SceneUpdate", FOXGLOVE_SCHEMAS["foxglove.SceneUpdate"]),
}
# The topics with one message on every step, each with a "step" field (/tf too, without one).
STEP_TOPICS = (
    "/robot/state",
    "/sensations",
    "/feelings",
    "/hormones",
    "/emotion/intensities",
    "/emotion/dominant",
    "/reinforcement",
    "/behaviour",
    "/energy",
    "/wheels",
    "/lamps",
)
WORLD_FRAME = "world"
ROBOT_FRAME = "robot"


# ----------------------------------------------------------------------------------------------------------
# The scene, read off the compiled model: what Foxglove and the replay draw.


@dataclasses.dataclass(frozen=True)
class SceneGeom:
    """One geom to draw, in the frame of its part.

    Attributes:
        name: the MJCF name.
        part: "arena" (static, world frame), "lamp" (world frame), "robot" or "chassis" (robot frame; the
            chassis is the part coloured by the dominant emotion).
        kind: "box", "cylinder" (axis along local z) or "sphere"; a plane is drawn as a thin box.
        size: full extents along the geom's local axes, m (a cylinder: diameter, diameter, height).
        pos: (3,) centre, m.
        quat: (4,) orientation (w, x, y, z).
        rgba: (4,) colour in [0, 1].
        lamp: index into the model's lamps for part "lamp", else −1.
    """

    name: str
    part: str
    kind: str
    size: tuple[float, float, float]
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    rgba: tuple[float, float, float, float]
    lamp: int = -1


def _geom_rgba(model: mujoco.MjModel, geom: int) -> np.ndarray:
    """The geom's colour: its material's (a textured material: the texture's mean colour), else its rgba."""
    material = int(model.geom_matid[geom])
    if material < 0:
        return np.array(model.geom_rgba[geom], dtype=float)
    rgba = np.array(model.mat_rgba[material], dtype=float)
    textures = [int(t) for t in np.atleast_1d(model.mat_texid[material]) if t >= 0]
    if textures:
        t = textures[0]
        n = int(model.tex_width[t] * model.tex_height[t] * model.tex_nchannel[t])
        pixels = np.asarray(model.tex_data[model.tex_adr[t] : model.tex_adr[t] + n], dtype=float)
        mean = pixels.reshape(-1, int(model.tex_nchannel[t]))[:, :3].mean(axis=0) / 255.0
        rgba[:3] *= mean
    return rgba


def scene_geoms(model: mujoco.MjModel) -> list[SceneGeom]:
    """The geoms to draw: the arena and lamps in the world frame, the robot's visual geoms in its own frame.

    The robot's collision-only geoms (wheel spheres, skids) are left out, but not its chassis, the body a
    viewer colours by emotion. IR sites are not geoms and are not drawn.
    """
    obj = mujoco.mjtObj
    layout_lamps = [mujoco.mj_name2id(model, obj.mjOBJ_GEOM, name) for name in model_lib.LAMP_GEOMS]
    chassis = model_lib._named(model, obj.mjOBJ_GEOM, model_lib.CHASSIS_GEOM)
    robot_root = int(model.body_rootid[model.geom_bodyid[chassis]])
    free_qpos = int(model.jnt_qposadr[model.body_jntadr[robot_root]])
    data = mujoco.MjData(model)
    data.qpos[free_qpos : free_qpos + 7] = [0, 0, 0, 1, 0, 0, 0]  # robot frame = world frame
    mujoco.mj_kinematics(model, data)
    geoms = []
    quat = np.zeros(4)
    for g in range(model.ngeom):
        in_robot = int(model.body_rootid[model.geom_bodyid[g]]) == robot_root
        if in_robot and g != chassis and model.geom_group[g] > 2:
            continue  # collision-only
        kind_id = int(model.geom_type[g])
        half = np.asarray(model.geom_size[g], dtype=float)
        if kind_id == mujoco.mjtGeom.mjGEOM_BOX:
            kind, size = "box", 2 * half
        elif kind_id == mujoco.mjtGeom.mjGEOM_PLANE:
            kind, size = "box", np.array([2 * half[0], 2 * half[1], 0.002])
        elif kind_id == mujoco.mjtGeom.mjGEOM_CYLINDER:
            kind, size = "cylinder", np.array([2 * half[0], 2 * half[0], 2 * half[1]])
        elif kind_id == mujoco.mjtGeom.mjGEOM_SPHERE:
            kind, size = "sphere", np.full(3, 2 * half[0])
        else:
            continue  # no other kind in our models
        pos = np.array(data.geom_xpos[g], dtype=float)
        if kind_id == mujoco.mjtGeom.mjGEOM_PLANE:
            pos[2] -= 0.001  # the thin box's top face is the plane
        mujoco.mju_mat2Quat(quat, data.geom_xmat[g])
        part = ("chassis" if g == chassis else "robot") if in_robot else "arena"
        lamp = layout_lamps.index(g) if g in layout_lamps else -1
        if lamp >= 0:
            part = "lamp"
        name = mujoco.mj_id2name(model, obj.mjOBJ_GEOM, g) or f"geom_{g}"
        geoms.append(
            SceneGeom(
                name=name,
                part=part,
                kind=kind,
                size=tuple(float(v) for v in size),
                pos=tuple(float(v) for v in pos),
                quat=tuple(float(v) for v in quat),
                rgba=tuple(float(v) for v in _geom_rgba(model, g)),
                lamp=lamp,
            )
        )
    return geoms


def lamp_colour(geom: SceneGeom, state: str) -> tuple[float, float, float, float]:
    """A lamp's colour in one of LAMP_STATES."""
    r, g, b, a = geom.rgba
    if state == "dark":
        return (r * LAMP_DARK_SCALE, g * LAMP_DARK_SCALE, b * LAMP_DARK_SCALE, a)
    if state == "releasing":
        return (*LAMP_RELEASING_COLOUR, a)
    return geom.rgba


def lamp_states(lamp_lit: np.ndarray, window_open: np.ndarray) -> np.ndarray:
    """Per lamp, the index into LAMP_STATES: 0 dark, 1 lit, 2 lit with its window open. Any shape."""
    return np.where(window_open, 2, np.where(lamp_lit, 1, 0))


# ----------------------------------------------------------------------------------------------------------
# Writing.


def _time(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // NS_PER_S, "nsec": t_ns % NS_PER_S}


def _pose(pos, quat) -> dict[str, Any]:
    w, x, y, z = quat
    return {"position": {"x": pos[0], "y": pos[1], "z": pos[2]}, "orientation": {"x": x, "y": y, "z": z, "w": w}}


def _primitive(geom: SceneGeom, rgba) -> dict[str, Any]:
    primitive = {
        "pose": _pose(geom.pos, geom.quat),
        "size": {"x": geom.size[0], "y": geom.size[1], "z": geom.size[2]},
        "color": {"r": rgba[0], "g": rgba[1], "b": rgba[2], "a": rgba[3]},
    }
    if geom.kind == "cylinder":
        primitive.update(bottom_scale=1.0, top_scale=1.0)
    return primitive


def _entity(t_ns: int, frame: str, entity_id: str, geoms: list[tuple[SceneGeom, Any]]) -> dict[str, Any]:
    """A foxglove.SceneEntity of (geom, colour) pairs; frame-locked so a robot entity follows its frame."""
    entity: dict[str, Any] = {
        "timestamp": _time(t_ns),
        "frame_id": frame,
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": True,
        "metadata": [],
    }
    for kind in ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"):
        entity[kind] = []
    plural = {"box": "cubes", "sphere": "spheres", "cylinder": "cylinders"}
    for geom, rgba in geoms:
        entity[plural[geom.kind]].append(_primitive(geom, rgba))
    return entity


def _fields(head: dict[str, Any], names: tuple[str, ...], values: np.ndarray) -> dict[str, Any]:
    """A per-step message of named numbers: head (timestamp, step) and one field per name."""
    return {**head, **dict(zip(names, values.tolist(), strict=True))}


def _dumps(message: dict[str, Any]) -> bytes:
    return json.dumps(message, separators=(",", ":")).encode()


def _config_json(config: Any) -> str:
    return json.dumps(dataclasses.asdict(config))


class _StepWriter:
    """The on_step hook: writes one message per step per topic, and the scene updates when they change."""

    def __init__(self, writer: Any, channels: dict[str, int], dt_ns: int, geoms: list[SceneGeom]):
        self._writer = writer
        self._channels = channels
        self._dt_ns = dt_ns
        self._lamps = [g for g in geoms if g.part == "lamp"]
        self._robot = [g for g in geoms if g.part in ("robot", "chassis")]
        self._lamp_state: tuple[int, ...] | None = None
        self._dominant: int | None = None
        self._behaviours = behaviors.BEHAVIOURS
        self._causes = {int(c): c.name.lower() for c in TriggerCause}

    def _write(self, topic: str, t_ns: int, message: dict[str, Any]) -> None:
        self._writer.add_message(self._channels[topic], log_time=t_ns, publish_time=t_ns, data=_dumps(message))

    def __call__(self, step: int, observation: Any, decision: Any, actions: np.ndarray) -> None:
        t_ns = step * self._dt_ns
        stamp = _time(t_ns)
        write = self._write
        x, y = observation.xy[0].tolist()
        heading = float(observation.heading[0])
        half = 0.5 * heading
        write(
            "/tf",
            t_ns,
            {
                "timestamp": stamp,
                "parent_frame_id": WORLD_FRAME,
                "child_frame_id": ROBOT_FRAME,
                "translation": {"x": x, "y": y, "z": 0.0},
                "rotation": {"x": 0.0, "y": 0.0, "z": math.sin(half), "w": math.cos(half)},
            },
        )
        head = {"timestamp": stamp, "step": step}
        collision = bool(observation.collision[0])
        write("/robot/state", t_ns, {**head, "x": x, "y": y, "heading": heading, "collision": collision})
        write("/sensations", t_ns, _fields(head, FEELING_NAMES, observation.sensations[0]))
        write("/feelings", t_ns, _fields(head, FEELING_NAMES, decision.feelings[0]))
        write("/hormones", t_ns, _fields(head, FEELING_NAMES, decision.hormones[0]))
        write("/emotion/intensities", t_ns, _fields(head, EMOTION_NAMES, decision.intensities[0]))
        dominant = int(decision.dominant[0])
        write("/emotion/dominant", t_ns, {**head, "index": dominant, "name": dominant_name(dominant)})
        write(
            "/reinforcement",
            t_ns,
            {**head, "emotion_reward": float(decision.emotion_reward[0]), "reward": float(decision.reward[0])},
        )
        behaviour = int(decision.behaviour[0])
        triggered = bool(decision.triggered[0])
        name = self._behaviours[behaviour]
        write("/behaviour", t_ns, {**head, "index": behaviour, "name": name, "triggered": triggered})
        energy = {"energy": float(observation.energy[0]), "gained": float(observation.gained[0])}
        write("/energy", t_ns, {**head, **energy, "dead": bool(observation.dead[0])})
        left, right = actions[0].tolist()
        write("/wheels", t_ns, {**head, "left": left, "right": right, "motor_usage": float(observation.motor_usage[0])})
        lit = observation.lamp_lit[0].tolist()
        window = observation.window_open[0].tolist()
        write("/lamps", t_ns, {**head, "lit": lit, "window_open": window, "bumped": observation.bumped[0].tolist()})
        if triggered:
            cause = int(decision.cause[0])
            trigger = {"cause": cause, "cause_name": self._causes.get(cause, str(cause))}
            write("/trigger", t_ns, {**head, **trigger, "behaviour": behaviour, "behaviour_name": name})
        states = tuple(lamp_states(np.asarray(lit), np.asarray(window)).tolist())
        if states != self._lamp_state:
            self._lamp_state = states
            entities = [
                _entity(t_ns, WORLD_FRAME, f"lamp_{g.lamp}", [(g, lamp_colour(g, LAMP_STATES[states[g.lamp]]))])
                for g in self._lamps
            ]
            write("/scene/lamps", t_ns, {"deletions": [], "entities": entities})
        if dominant != self._dominant:
            self._dominant = dominant
            colour = (*DOMINANT_COLOURS[dominant_name(dominant)], 1.0)
            geoms = [(g, colour if g.part == "chassis" else g.rgba) for g in self._robot]
            write("/scene/robot", t_ns, {"deletions": [], "entities": [_entity(t_ns, ROBOT_FRAME, "robot", geoms)]})


def recording_period(steps: int) -> int:
    """The statistics period of a recorded run: the longest multiple of 100 ≤ 50,000 that divides `steps`.

    Raises:
        ValueError: steps is not a positive multiple of 100 (run_batch's periods are multiples of 100).
    """
    if not isinstance(steps, (int, np.integer)) or steps <= 0 or steps % 100:
        raise ValueError(f"steps={steps!r}: expected a positive multiple of 100")
    for period in range(min(steps, PAPER_PERIOD) // 100 * 100, 0, -100):
        if steps % period == 0:
            return period
    raise AssertionError("unreachable: 100 divides steps")


def record(
    out: str | os.PathLike,
    controller: str = "emotional",
    steps: int = 10_000,
    seed: int = 1,
    initial_weights: dict[str, np.ndarray] | None = None,
    source: dict[str, Any] | None = None,
    world_config: WorldConfig | None = None,
    controller_config: ControllerConfig | None = None,
    emotion_config: EmotionConfig | None = None,
    progress: Callable[[int], None] | None = None,
    on_step: Callable[[int, Any, Any, np.ndarray], None] | None = None,
    chunk_size: int = 1 << 20,
) -> pd.DataFrame:
    """Runs one robot through `trial.run_batch` and writes every step of it to an MCAP file.

    The file is written in place as the run goes (zstd-compressed chunks of `chunk_size` bytes), so a run
    killed midway leaves a truncated file whose complete chunks still read (`read_recording`).

    Args:
        out: the .mcap file to write (its directory is created).
        controller: a name of `controller.CONTROLLERS`.
        steps: control steps (a multiple of 100).
        seed: the seed of the robot's random streams (it is robot 0 of that seed).
        initial_weights: networks to start from, one row (`trained_weights`); default fresh ones.
        source: where the networks came from, for the metadata (e.g. {"from_run": DIR, "trial": K}).
        world_config, controller_config, emotion_config: parameters (defaults: the paper's and ours).
        progress: called with the number of steps done since its last call (a progress bar's update).
        on_step: also called after each step, after the step was written (same arguments as run_batch's).
        chunk_size: uncompressed bytes per MCAP chunk.

    Returns:
        The run's period statistics (`trial.run_batch`'s table).

    Raises:
        ValueError: steps not a multiple of 100, an unknown controller, weights of the wrong shape.
        OSError: `out` cannot be written.
    """
    period = recording_period(steps)
    world_config = world_config or WorldConfig()
    controller_config = controller_config or ControllerConfig()
    emotion_config = emotion_config or EmotionConfig()
    controller_spec(controller)  # fail before the file is created
    if initial_weights is not None:
        rows = {key: np.shape(initial_weights.get(key))[:1] for key in ("hidden", "output")}
        if rows != {"hidden": (1,), "output": (1,)}:
            raise ValueError(f"initial_weights with leading shapes {rows}: expected one robot's networks (1, ...)")
    model = model_lib.compile_mjcf(model_lib.build_world_mjcf(world_config.control_dt))
    geoms = scene_geoms(model)
    dt_ns = round(world_config.control_dt * NS_PER_S)
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    settings = {
        "format_version": FORMAT_VERSION,
        "controller": controller,
        "steps": steps,
        "period": period,
        "seed": seed,
        "robot": 0,
        "control_dt": world_config.control_dt,
        "source": source or {"networks": "fresh"},
        "topics": list(TOPICS),
    }
    metadata = {
        "settings": json.dumps(settings),
        "world_config": _config_json(world_config),
        "controller_config": _config_json(controller_config),
        "emotion_config": _config_json(emotion_config),
        **{key: json.dumps(value) for key, value in results.provenance().items()},
    }
    with open(out, "wb") as stream:
        writer = Writer(stream, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        writer.start(profile="", library="khepera-emo")
        writer.add_metadata(METADATA_NAME, metadata)
        channels = {}
        schema_ids: dict[str, int] = {}
        for topic, (schema_name, schema) in TOPICS.items():
            if schema_name not in schema_ids:
                schema_ids[schema_name] = writer.register_schema(schema_name, "jsonschema", _dumps(schema))
            channels[topic] = writer.register_channel(topic, "json", schema_ids[schema_name])
        arena = [(g, g.rgba) for g in geoms if g.part == "arena"]
        writer.add_message(
            channels["/scene/arena"],
            log_time=0,
            publish_time=0,
            data=_dumps({"deletions": [], "entities": [_entity(0, WORLD_FRAME, "arena", arena)]}),
        )
        try:
            hook = _StepWriter(writer, channels, dt_ns, geoms)
            if on_step is not None:
                inner = hook

                def hook(step, observation, decision, actions):
                    inner(step, observation, decision, actions)
                    on_step(step, observation, decision, actions)

            result = trial.run_batch(
                [controller],
                steps,
                period,
                seed,
                world_config=world_config,
                controller_config=controller_config,
                emotion_config=emotion_config,
                progress=progress,
                initial_weights=initial_weights,
                on_step=hook,
            )
            writer.add_metadata(STATISTICS_NAME, {"periods_csv": result.periods.to_csv(index=False)})
        finally:
            writer.finish()  # an interrupted run still leaves a valid file of the steps done
    return result.periods


# ----------------------------------------------------------------------------------------------------------
# Trained networks from a run directory.


def trained_weights(directory: str | os.PathLike, controller: str, trial: int) -> dict[str, np.ndarray]:
    """The final networks of one trial of a run, as `initial_weights` for one robot.

    Args:
        directory: a run directory: an experiment's (`experiment.run_experiment`) or a trial command's
            (`khepera-emo trial --out DIR`); both write `results.write_networks`' layout, each row naming its
            controller and trial.
        controller: the trial's controller.
        trial: K, the trial number within its controller (0-based).

    Returns:
        {"hidden": (1, 3, 10, 9), "output": (1, 3, 10)}.

    Raises:
        FileNotFoundError: the directory does not exist.
        ValueError: not a run directory, or it has no such controller or trial.
    """
    directory = pathlib.Path(directory)
    if not directory.is_dir():
        raise FileNotFoundError(f"run directory {str(directory)!r} does not exist")
    path = directory / "networks.npz"
    if not path.is_file() or not (directory / "manifest.json").is_file():
        raise ValueError(
            f"{str(directory)!r} is not a run directory: expected networks.npz and manifest.json "
            "(an experiment or trial)"
        )
    with np.load(path, allow_pickle=False) as networks:
        if not {"controller", "trial"} <= set(networks.files):
            raise ValueError(
                f"{str(path)!r} does not name each row's controller and trial: expected a run of today's code"
            )
        controllers, trials = networks["controller"].astype(str), networks["trial"].astype(int)
        names = list(dict.fromkeys(controllers.tolist()))
        if controller not in names:
            raise ValueError(f"run {str(directory)!r} has no controller {controller!r}: it holds {', '.join(names)}")
        rows = np.flatnonzero((controllers == controller) & (trials == trial))
        if len(rows) != 1:
            held = sorted(trials[controllers == controller].tolist())
            raise ValueError(f"--trial={trial}: run {str(directory)!r} holds trials {held} of {controller!r}")
        row = int(rows[0])
        return {key: np.asarray(networks[key][row : row + 1], dtype=float) for key in ("hidden", "output")}


# ----------------------------------------------------------------------------------------------------------
# Reading.


@dataclasses.dataclass
class Recording:
    """A recorded run as arrays, one row per recorded step (leading axis T).

    Attributes:
        path: the file it was read from.
        metadata: the "khepera-emo" metadata: settings, configs (dicts), versions, git_commit, machine.
        complete: the file was finished (False: truncated; only its complete messages were read).
        step: (T,) step numbers (1-based); time = step × control_dt.
        time: (T,) simulated time, s.
        xy: (T, 2) m; heading: (T,) rad; collision: (T,) bool.
        sensations, feelings, hormones: (T, 8) in FEELING_NAMES order.
        intensities: (T, 4) in EMOTION_NAMES order; dominant: (T,) index, −1 for none.
        emotion_reward: (T,) R_e; reward: (T,) the controller's reinforcement.
        behaviour: (T,) index into BEHAVIOURS; triggered: (T,) bool.
        energy, gained: (T,); dead: (T,) bool.
        wheels: (T, 2) normalised commands; motor_usage: (T,).
        lamp_lit, window_open, bumped: (T, n_lamps) bool.
        triggers: one row per trigger: step, time, cause, cause_name, behaviour, behaviour_name.
        statistics: the period statistics, None in a truncated file.
    """

    path: pathlib.Path
    metadata: dict[str, Any]
    complete: bool
    step: np.ndarray
    time: np.ndarray
    xy: np.ndarray
    heading: np.ndarray
    collision: np.ndarray
    sensations: np.ndarray
    feelings: np.ndarray
    hormones: np.ndarray
    intensities: np.ndarray
    dominant: np.ndarray
    emotion_reward: np.ndarray
    reward: np.ndarray
    behaviour: np.ndarray
    triggered: np.ndarray
    energy: np.ndarray
    gained: np.ndarray
    dead: np.ndarray
    wheels: np.ndarray
    motor_usage: np.ndarray
    lamp_lit: np.ndarray
    window_open: np.ndarray
    bumped: np.ndarray
    triggers: pd.DataFrame
    statistics: pd.DataFrame | None

    def __len__(self) -> int:
        return len(self.step)

    def frame(self) -> pd.DataFrame:
        """One row per step, indexed by step: every array as named columns (dominant and behaviour by name)."""
        columns: dict[str, Any] = {"time": self.time, "x": self.xy[:, 0], "y": self.xy[:, 1], "heading": self.heading}
        columns["collision"] = self.collision
        for prefix, values, names in (
            ("sensation", self.sensations, FEELING_NAMES),
            ("feeling", self.feelings, FEELING_NAMES),
            ("hormone", self.hormones, FEELING_NAMES),
            ("emotion", self.intensities, EMOTION_NAMES),
        ):
            for i, name in enumerate(names):
                columns[f"{prefix}_{name}"] = values[:, i]
        columns["dominant"] = pd.Categorical([dominant_name(int(d)) for d in self.dominant], categories=DOMINANT_NAMES)
        columns["emotion_reward"], columns["reward"] = self.emotion_reward, self.reward
        columns["behaviour"] = pd.Categorical(
            [behaviors.BEHAVIOURS[int(b)] for b in self.behaviour], categories=behaviors.BEHAVIOURS
        )
        columns["triggered"] = self.triggered
        columns["energy"], columns["gained"], columns["dead"] = self.energy, self.gained, self.dead
        columns["wheel_left"], columns["wheel_right"] = self.wheels[:, 0], self.wheels[:, 1]
        columns["motor_usage"] = self.motor_usage
        for name in ("lamp_lit", "window_open", "bumped"):
            values = getattr(self, name)
            for lamp in range(values.shape[1]):
                columns[f"{name}_{lamp}"] = values[:, lamp]
        return pd.DataFrame(columns, index=pd.Index(self.step, name="step"))


_MCAP_MAGIC = b"\x89MCAP0\r\n"


def _scan(path: pathlib.Path) -> tuple[dict[int, Any], dict[str, dict[str, str]], list[Any], bool]:
    """Channels, metadata and messages of an MCAP file, read in order, and whether it was complete.

    A file that stops early (no footer) or whose tail is damaged yields what precedes the damage: a chunk is
    only used whole, so every message returned is complete.
    """
    data = path.read_bytes()
    if not data.startswith(_MCAP_MAGIC):
        raise RecordingError(f"{str(path)!r} is not an MCAP file: it does not start with the MCAP magic bytes")
    channels: dict[int, Any] = {}
    metadata: dict[str, dict[str, str]] = {}
    messages: list[Any] = []
    complete = False
    reader = StreamReader(io.BytesIO(data), validate_crcs=True, record_size_limit=len(data))
    try:
        for record in reader.records:
            if isinstance(record, Message):
                messages.append(record)
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Metadata):
                metadata[record.name] = record.metadata
            elif isinstance(record, Footer):
                complete = True
    except Exception:  # a damaged tail raises struct, zstd, CRC or MCAP errors alike: each ends the good part
        complete = False
    return channels, metadata, messages, complete


def read_recording(path: str | os.PathLike) -> Recording:
    """Reads a recording written by `record`.

    Args:
        path: the .mcap file.

    Returns:
        The run; a truncated file gives the steps whose every per-step message is complete.

    Raises:
        FileNotFoundError: the file does not exist.
        RecordingError: not an MCAP file, not a khepera-emo recording, or no complete step in it.

    Warns:
        TruncatedRecordingWarning: the file ends before its footer (the writer stopped mid-run).
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"recording {str(path)!r} does not exist")
    channels, metadata, messages, complete = _scan(path)
    if not complete and metadata:
        warnings.warn(
            f"recording {str(path)!r} is truncated (its writer stopped mid-run): reading its complete steps only",
            TruncatedRecordingWarning,
            stacklevel=2,
        )
    if METADATA_NAME not in metadata:
        if complete:
            raise RecordingError(
                f"{str(path)!r} is an MCAP file but not a khepera-emo recording (no {METADATA_NAME!r})"
            )
        raise RecordingError(f"recording {str(path)!r} is truncated before its first complete step")
    info = {key: json.loads(value) for key, value in metadata[METADATA_NAME].items()}
    by_topic: dict[str, list[dict[str, Any]]] = {topic: [] for topic in TOPICS}
    for message in messages:
        channel = channels.get(message.channel_id)
        if channel is not None and channel.topic in by_topic:
            by_topic[channel.topic].append(json.loads(message.data))
    n = min(len(by_topic[topic]) for topic in ("/tf", *STEP_TOPICS))
    if n == 0:
        raise RecordingError(f"recording {str(path)!r} holds no complete step")
    dt = float(info["settings"]["control_dt"])
    return _assemble(path, info, complete, {t: by_topic[t][:n] for t in by_topic}, n, dt, metadata)


def _column(messages: list[dict[str, Any]], names: tuple[str, ...], dtype=float) -> np.ndarray:
    return np.array([[m[name] for name in names] for m in messages], dtype=dtype).reshape(len(messages), len(names))


def _assemble(path, info, complete, topics, n, dt, metadata) -> Recording:
    state = topics["/robot/state"]
    step = np.array([m["step"] for m in state], dtype=int)
    for topic in STEP_TOPICS:
        if [m["step"] for m in topics[topic]] != step.tolist():
            raise RecordingError(f"recording {str(path)!r}: topic {topic} is out of step with /robot/state")
    lamps = topics["/lamps"]
    triggers = [m for m in topics["/trigger"] if m["step"] <= step[-1]]
    trigger_table = pd.DataFrame(
        {
            "step": np.array([m["step"] for m in triggers], dtype=int),
            "time": np.array([m["step"] * dt for m in triggers], dtype=float),
            "cause": np.array([m["cause"] for m in triggers], dtype=int),
            "cause_name": [m["cause_name"] for m in triggers],
            "behaviour": np.array([m["behaviour"] for m in triggers], dtype=int),
            "behaviour_name": [m["behaviour_name"] for m in triggers],
        }
    )
    statistics = None
    if STATISTICS_NAME in metadata:
        statistics = pd.read_csv(io.StringIO(metadata[STATISTICS_NAME]["periods_csv"]))
    energy = topics["/energy"]
    wheels = topics["/wheels"]
    return Recording(
        path=path,
        metadata=info,
        complete=complete,
        step=step,
        time=step * dt,
        xy=_column(state, ("x", "y")),
        heading=_column(state, ("heading",))[:, 0],
        collision=_column(state, ("collision",), bool)[:, 0],
        sensations=_column(topics["/sensations"], FEELING_NAMES),
        feelings=_column(topics["/feelings"], FEELING_NAMES),
        hormones=_column(topics["/hormones"], FEELING_NAMES),
        intensities=_column(topics["/emotion/intensities"], EMOTION_NAMES),
        dominant=_column(topics["/emotion/dominant"], ("index",), int)[:, 0],
        emotion_reward=_column(topics["/reinforcement"], ("emotion_reward",))[:, 0],
        reward=_column(topics["/reinforcement"], ("reward",))[:, 0],
        behaviour=_column(topics["/behaviour"], ("index",), int)[:, 0],
        triggered=_column(topics["/behaviour"], ("triggered",), bool)[:, 0],
        energy=_column(energy, ("energy",))[:, 0],
        gained=_column(energy, ("gained",))[:, 0],
        dead=_column(energy, ("dead",), bool)[:, 0],
        wheels=_column(wheels, ("left", "right")),
        motor_usage=_column(wheels, ("motor_usage",))[:, 0],
        lamp_lit=np.array([m["lit"] for m in lamps], dtype=bool),
        window_open=np.array([m["window_open"] for m in lamps], dtype=bool),
        bumped=np.array([m["bumped"] for m in lamps], dtype=bool),
        triggers=trigger_table,
        statistics=statistics,
    )
