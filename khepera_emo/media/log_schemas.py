"""The format of khepera-emo's MCAP logs: topics, their JSON schemas (Foxglove's where Foxglove draws them),
frames and metadata names. The writer (`recording`) and the reader (`log_reader`) share these.
"""

from __future__ import annotations

from typing import Any

from khepera_emo.config import EMOTION_NAMES, FEELING_NAMES

FORMAT_VERSION = 1
METADATA_NAME = "khepera-emo"
STATISTICS_NAME = "khepera-emo/statistics"
NS_PER_S = 1_000_000_000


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
