"""What a log and a replay draw, read off the compiled model: the static geoms, lamp looks, emotion colours.

Foxglove's scene (written by `recording`), the meshcat replay (`replay`) and the notebooks all draw from here,
so the arena, the lamps' three looks (dark, lit, releasing) and the dominant emotion's colours are one fact.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from khepera_emo.arena import model as model_lib
from khepera_emo.config import DOMINANT_NAMES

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


def dominant_name(index: int) -> str:
    """The name of a dominant-emotion index (−1 → "neutral")."""
    return DOMINANT_NAMES[index] if index >= 0 else "neutral"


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

    The robot's collision-only geoms are left out, but not its chassis, the body a
    viewer colours by emotion. IR sites are not geoms and are not drawn.
    """
    obj = mujoco.mjtObj
    layout_lamps = [mujoco.mj_name2id(model, obj.mjOBJ_GEOM, name) for name in model_lib.LAMP_GEOMS]
    chassis = model_lib._named(model, obj.mjOBJ_GEOM, model_lib.CHASSIS_GEOM)
    robot_root = int(model.body_rootid[model.geom_bodyid[chassis]])
    pose = model_lib.base_qpos(model)
    data = mujoco.MjData(model)
    data.qpos[pose : pose + 3] = 0.0  # robot frame = world frame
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
