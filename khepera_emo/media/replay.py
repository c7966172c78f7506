"""A meshcat replay of a recorded run: a live viewer, or one standalone HTML file that needs no server.

The scene is built from the compiled MuJoCo model (`scene.scene_geoms`: walls, bricks, lamps, the
robot's visual geoms, each a box, cylinder or sphere of its MJCF colour), then animated from a recording
(`log_reader.read_recording`): the robot's pose, each lamp's look (dark, lit, releasing energy) and the
robot's chassis coloured by its dominant emotion (`scene.DOMINANT_COLOURS`: happiness green, sadness
blue, fear purple, anger red, neutral grey).

Both outputs send the same meshcat commands: `serve` to a meshcat server (a local zmq + web server started
by meshcat), `write_html` into a page that inlines meshcat's JavaScript bundle and the commands, so it opens
from disk with no network. Long runs are down-sampled to at most `max_frames` animation frames (the lamps'
and the emotion's changes are sampled on the same frames), which keeps the page small.

Under the 3-D view the page draws time-series panels of the same frames: the four emotion intensities, the
dominant emotion as a coloured band, energy, and the chosen behaviour. A cursor follows the animation; a click
on a panel pauses the replay at that step (the play/pause button resumes it). The page's script exposes
`window.khepera.jump(step)`, `xOfStep(step)` and `stepAtX(x)` for tests and for the console.

    from khepera_emo.media import replay
    replay.write_html("run.mcap", "run.html")
    vis = replay.serve("run.mcap"); print(vis.url())
"""

from __future__ import annotations

import base64
import html
import importlib.resources
import json
import os
import pathlib
import string
from typing import Any

import numpy as np

from khepera_emo import config as config_lib
from khepera_emo.arena import model as model_lib
from khepera_emo.media import log_reader, scene

DEFAULT_MAX_FRAMES = 10_000
DEFAULT_SPEED = 10.0  # playback speed, × simulated time (a 50 ms step lasts 5 ms)
ROOT = "/meshcat"
# The default camera, in meshcat's y-up "rotated" frame: world (x, y, z) = (x, −z', y'). Looks down at the
# 1 m arena from the south, 0.95 m up: the whole arena fills the view above the panels.
CAMERA_POSITION = (0.0, 0.95, 0.55)
# Panel colours (r, g, b in [0, 1]) of the behaviours, in BEHAVIOURS order: orange, gold, teal.
BEHAVIOUR_COLOURS = ((0.90, 0.45, 0.10), (0.85, 0.70, 0.05), (0.10, 0.60, 0.60))
PANEL_HEIGHTS = {"emotions": 80, "dominant": 16, "energy": 50, "behaviour": 36}  # CSS px of each panel's plot
PANELS_HEIGHT = sum(PANEL_HEIGHTS.values()) + 4 * len(PANEL_HEIGHTS) + 20  # the panel area: plots, margins, key
# three.js's discrete interpolation: a value holds until the next key (emotion colours, lamp looks).
_DISCRETE = 2300


class _Lowered:
    """A meshcat command already lowered to its dict (what `ViewerWindow.send` asks for)."""

    def __init__(self, command: dict[str, Any]):
        self.command = command

    def lower(self) -> dict[str, Any]:
        return self.command


def _hex(rgba) -> int:
    r, g, b = (min(255, max(0, round(255 * c))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def _matrix(pos, quat) -> np.ndarray:
    """A 4 × 4 homogeneous transform from a position (m) and a (w, x, y, z) quaternion."""
    w, x, y, z = quat
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = pos
    return m


# three.js cylinders stand along y, MuJoCo's along z: turn y onto z (+90° about x).
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])


def _geom_commands(path: str, geom: scene.SceneGeom, rgba) -> list[dict[str, Any]]:
    """set_object + set_transform of one geom at a meshcat path."""
    from meshcat import geometry as g
    from meshcat.commands import SetObject, SetTransform
    from meshcat.path import Path

    if geom.kind == "box":
        shape, turn = g.Box(list(geom.size)), np.eye(4)
    elif geom.kind == "cylinder":
        shape, turn = g.Cylinder(geom.size[2], radius=geom.size[0] / 2), _Y_TO_Z
    else:
        shape, turn = g.Sphere(geom.size[0] / 2), np.eye(4)
    material = g.MeshLambertMaterial(color=_hex(rgba), opacity=float(rgba[3]))
    where = Path(tuple(path.strip("/").split("/")))
    return [
        SetObject(shape, material, where).lower(),
        SetTransform(_matrix(geom.pos, geom.quat) @ turn, where).lower(),
    ]


def _visible(path: str, value: bool) -> dict[str, Any]:
    return {"type": "set_property", "path": path, "property": "visible", "value": bool(value)}


def frame_indices(n_steps: int, max_frames: int) -> np.ndarray:
    """Indices of the recorded steps that become animation frames: all of them, or `max_frames` evenly spread.

    Raises:
        ValueError: max_frames < 2.
    """
    if max_frames < 2:
        raise ValueError(f"max_frames={max_frames!r}: expected at least 2")
    if n_steps <= max_frames:
        return np.arange(n_steps)
    return np.unique(np.linspace(0, n_steps - 1, max_frames).round().astype(int))


def _switch_track(times: np.ndarray, on: np.ndarray) -> dict[str, Any]:
    """A discrete `.visible` track with a key at the first frame and wherever the value changes."""
    keep = np.flatnonzero(np.r_[True, on[1:] != on[:-1]])
    keys = [{"time": int(times[i]), "value": bool(on[i])} for i in keep]
    return {"name": ".visible", "type": "boolean", "interpolation": _DISCRETE, "keys": keys}


def _clip(path: str, fps: float, tracks: list[dict[str, Any]]) -> dict[str, Any]:
    return {"path": path, "clip": {"fps": fps, "name": "default", "tracks": tracks}}


def scene_commands(
    log: log_reader.Recording, max_frames: int = DEFAULT_MAX_FRAMES, speed: float = DEFAULT_SPEED, model=None
) -> list[dict[str, Any]]:
    """The meshcat commands of a replay: the scene, its initial state and one animation of the run.

    Args:
        log: the recording.
        max_frames: at most this many animation frames (down-sampled evenly beyond).
        speed: playback speed, × simulated time.
        model: the compiled MjModel (default: built from the MJCF files for the log's control_dt).

    Raises:
        ValueError: max_frames < 2, speed ≤ 0.
    """
    if not speed > 0:
        raise ValueError(f"speed={speed!r}: expected a positive multiple of simulated time")
    dt = float(log.metadata["settings"]["control_dt"])
    if model is None:
        model = model_lib.compile_mjcf(model_lib.build_world_mjcf(dt))
    geoms = scene.scene_geoms(model)
    commands: list[dict[str, Any]] = [_visible("/Grid", False), _visible("/Axes", False)]
    commands.append(
        {
            "type": "set_property",
            "path": "/Cameras/default/rotated/<object>",
            "property": "position",
            "value": list(CAMERA_POSITION),
        }
    )
    frames = frame_indices(len(log), max_frames)
    times = log.step[frames] - log.step[0]  # animation keys in steps; fps = steps per second of playback
    fps = speed / dt
    clips = []

    for geom in geoms:
        if geom.part == "arena":
            commands += _geom_commands(f"{ROOT}/arena/{geom.name}", geom, geom.rgba)
    looks = scene.lamp_states(log.lamp_lit[frames], log.window_open[frames])
    for geom in (g for g in geoms if g.part == "lamp"):
        for state, look in enumerate(scene.LAMP_STATES):
            path = f"{ROOT}/lamps/lamp_{geom.lamp}/{look}"
            commands += _geom_commands(path, geom, scene.lamp_colour(geom, look))
            on = looks[:, geom.lamp] == state
            commands.append(_visible(path, on[0]))
            clips.append(_clip(path, fps, [_switch_track(times, on)]))

    for geom in (g for g in geoms if g.part == "robot"):
        commands += _geom_commands(f"{ROOT}/robot/{geom.name}", geom, geom.rgba)
    chassis = next(g for g in geoms if g.part == "chassis")
    dominant = log.dominant[frames]
    for index, name in enumerate(config_lib.DOMINANT_NAMES):
        path = f"{ROOT}/robot/chassis_{name}"
        commands += _geom_commands(path, chassis, (*scene.DOMINANT_COLOURS[name], 1.0))
        on = (dominant == index) if name != "neutral" else (dominant < 0)
        commands.append(_visible(path, on[0]))
        clips.append(_clip(path, fps, [_switch_track(times, on)]))

    xy, half = log.xy[frames], 0.5 * log.heading[frames]
    position = [{"time": int(t), "value": [float(x), float(y), 0.0]} for t, (x, y) in zip(times, xy, strict=True)]
    # three.js quaternions are (x, y, z, w); a yaw is a turn about z.
    turn = [
        {"time": int(t), "value": [0.0, 0.0, float(s), float(c)]}
        for t, s, c in zip(times, np.sin(half), np.cos(half), strict=True)
    ]
    robot_tracks = [
        {"name": ".position", "type": "vector3", "keys": position},
        {"name": ".quaternion", "type": "quaternion", "keys": turn},
    ]
    first = _matrix((*xy[0], 0.0), (np.cos(half[0]), 0.0, 0.0, np.sin(half[0])))
    commands.append({"type": "set_transform", "path": f"{ROOT}/robot", "matrix": first.T.flatten().tolist()})
    clips.append(_clip(f"{ROOT}/robot", fps, robot_tracks))
    commands.append(
        {"type": "set_animation", "path": "", "animations": clips, "options": {"play": True, "repetitions": 1}}
    )
    return commands


def _pack(command: dict[str, Any]) -> bytes:
    import umsgpack

    # Single-precision floats halve the page; 32-bit floats still place the robot to well under 0.1 mm.
    return umsgpack.packb(command, force_float_precision="single")


def _legend(log: log_reader.Recording, first_step: int) -> str:
    chips = "".join(
        f'<span class="chip" style="background:#{_hex(scene.DOMINANT_COLOURS[name]):06x}"></span>{name} '
        for name in config_lib.DOMINANT_NAMES
    )
    settings = log.metadata["settings"]
    title = html.escape(f"{log.path.name}: {settings['controller']}, seed {settings['seed']}, {len(log)} steps")
    truncated = "" if log.complete else " (truncated log)"
    return f"""
<div id="khepera-legend">
  <b>{title}{truncated}</b><br>chassis colour = dominant emotion: {chips}<br>
  lamps: dim = exhausted, yellow = lit, white = releasing energy · step <span id="khepera-step">{first_step}</span>
  <button id="khepera-play" type="button">play/pause</button>
</div>"""


def panel_data(log: log_reader.Recording, frames: np.ndarray, fps: float) -> dict[str, Any]:
    """What the time-series panels draw: the animation's frames of the log, rounded for a small page.

    Args:
        log: the recording.
        frames: indices of the recorded steps that are animation frames (`frame_indices`).
        fps: animation keys (steps) per second of playback.

    Returns:
        A JSON-ready dict: steps, intensities (frames × 4), dominant (−1 for none), energy, behaviour, and the
        names and colours the panels use.
    """
    from khepera_emo.behaviours import BEHAVIOURS

    return {
        "fps": fps,
        "steps": log.step[frames].astype(int).tolist(),
        "intensities": np.round(log.intensities[frames], 4).tolist(),
        "dominant": log.dominant[frames].astype(int).tolist(),
        "energy": np.round(log.energy[frames], 4).tolist(),
        "behaviour": log.behaviour[frames].astype(int).tolist(),
        "emotion_names": list(config_lib.DOMINANT_NAMES[:-1]),
        "dominant_colours": [f"#{_hex(scene.DOMINANT_COLOURS[name]):06x}" for name in config_lib.DOMINANT_NAMES],
        "behaviour_names": list(BEHAVIOURS),
        "behaviour_colours": [f"#{_hex(colour):06x}" for colour in BEHAVIOUR_COLOURS],
    }


def _panels(data: dict[str, Any]) -> str:
    """The panels' HTML and the script that draws them, moves the cursor and jumps on a click."""
    rows = "".join(
        f'<div class="panel-row"><span class="panel-label">{name}</span>'
        f'<canvas id="panel-{name}" style="height:{height}px"></canvas></div>'
        for name, height in PANEL_HEIGHTS.items()
    )
    behaviours = " ".join(
        f'<span class="chip" style="background:{colour}"></span>{name}'
        for name, colour in zip(data["behaviour_names"], data["behaviour_colours"], strict=True)
    )
    # "</" cannot occur in the JSON of numbers and plain names; escape it anyway so it can never end the script.
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    return _asset("panels.html").substitute(rows=rows, behaviours=behaviours, data=payload)


def _asset(name: str) -> string.Template:
    """One of the page's package files (`khepera_emo/media/replay_assets/`): HTML and JavaScript with $-placeholders."""
    return string.Template(importlib.resources.files(__package__).joinpath("replay_assets", name).read_text("utf-8"))


def _bundle() -> str:
    import meshcat

    path = pathlib.Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    # "</script>" inside the bundle would end the inline script early; escape it as JavaScript allows.
    return path.read_text(encoding="utf-8").replace("</script>", "<\\/script>")


def render_html(
    log: log_reader.Recording, max_frames: int = DEFAULT_MAX_FRAMES, speed: float = DEFAULT_SPEED, model=None
) -> str:
    """The standalone replay page of a recording (meshcat's viewer and the commands inlined).

    Args:
        log: the recording (`log_reader.read_recording`).
        max_frames: the most frames shown (a longer recording is sampled evenly).
        speed: playback speed, × real time.
        model: the compiled MjModel (default: built from the MJCF files for the log's control_dt).

    Returns:
        The page's HTML, with no outside reference (it opens from a file).
    """
    commands = scene_commands(log, max_frames, speed, model)
    packed = ",".join(f'"{base64.b64encode(_pack(c)).decode()}"' for c in commands)
    fps = speed / float(log.metadata["settings"]["control_dt"])
    panels = panel_data(log, frame_indices(len(log), max_frames), fps)
    return _asset("page.html").substitute(
        title=html.escape(f"khepera-emo replay: {log.path.name}"),
        bundle=_bundle(),
        commands=packed,
        legend=_legend(log, int(log.step[0])),
        panels=_panels(panels),
        panels_height=PANELS_HEIGHT,
    )


def write_html(
    log_path: str | os.PathLike,
    out: str | os.PathLike,
    max_frames: int = DEFAULT_MAX_FRAMES,
    speed: float = DEFAULT_SPEED,
) -> pathlib.Path:
    """Writes the standalone replay page of a recording.

    Args:
        log_path: the .mcap recording (a truncated one replays its complete steps, with a warning).
        out: the .html file to write (its directory is created).
        max_frames: at most this many animation frames.
        speed: playback speed, × simulated time.

    Returns:
        The path written.

    Raises:
        FileNotFoundError, log_reader.RecordingError: see `log_reader.read_recording`.
    """
    log = log_reader.read_recording(log_path)
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(render_html(log, max_frames, speed), encoding="utf-8")
    return out


def serve(log_path: str | os.PathLike, max_frames: int = DEFAULT_MAX_FRAMES, speed: float = DEFAULT_SPEED):
    """Starts a meshcat server on this machine's loopback and loads the replay into it.

    Args:
        log_path: an MCAP recording (`khepera-emo record`).
        max_frames: the most frames shown (a longer recording is sampled evenly).
        speed: playback speed, × real time.

    Returns:
        The `meshcat.Visualizer`; `.url()` is the page to open. The server runs until `stop(vis)` or until this
        process exits.

    Raises:
        FileNotFoundError, log_reader.RecordingError: see `log_reader.read_recording`.
    """
    import meshcat

    log = log_reader.read_recording(log_path)
    commands = scene_commands(log, max_frames, speed)
    vis = meshcat.Visualizer()
    for command in commands:
        vis.window.send(_Lowered(command))
    return vis


def stop(vis) -> None:
    """Stops the meshcat server `serve` started and closes the connection to it.

    (meshcat's own `Visualizer.close` calls a method its window lacks, in meshcat 0.3.2.)
    """
    window = vis.window
    window.zmq_socket.close(linger=0)
    process = getattr(window, "server_proc", None)
    if process is not None:
        process.kill()
        process.wait(timeout=10)
        for pipe in (process.stdout, process.stderr):
            if pipe is not None:
                pipe.close()
