"""A meshcat replay of a recorded run: a live viewer, or one standalone HTML file that needs no server.

The scene is built from the compiled MuJoCo model (`recording.scene_geoms`: walls, bricks, lamps, the
robot's visual geoms, each a box, cylinder or sphere of its MJCF colour), then animated from a recording
(`recording.read_recording`): the robot's pose, each lamp's look (dark, lit, releasing energy) and the
robot's chassis coloured by its dominant emotion (`recording.DOMINANT_COLOURS`: happiness green, sadness
blue, fear purple, anger red, neutral grey).

Both outputs send the same meshcat commands: `serve` to a meshcat server (a local zmq + web server started
by meshcat), `write_html` into a page that inlines meshcat's JavaScript bundle and the commands, so it opens
from disk with no network. Long runs are down-sampled to at most `max_frames` animation frames (the lamps'
and the emotion's changes are sampled on the same frames), which keeps the page small.

    from khepera_emo import replay
    replay.write_html("run.mcap", "run.html")
    vis = replay.serve("run.mcap"); print(vis.url())
"""

from __future__ import annotations

import base64
import html
import os
import pathlib
from typing import Any

import numpy as np

from khepera_emo import model as model_lib
from khepera_emo import recording as rec

DEFAULT_MAX_FRAMES = 10_000
DEFAULT_SPEED = 10.0  # playback speed, × simulated time (a 50 ms step lasts 5 ms)
ROOT = "/meshcat"
# The default camera, in meshcat's y-up "rotated" frame: world (x, y, z) = (x, −z', y'). Looks down at the
# 1 m arena from the south, 1.2 m up.
CAMERA_POSITION = (0.0, 1.2, 0.75)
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


def _geom_commands(path: str, geom: rec.SceneGeom, rgba) -> list[dict[str, Any]]:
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
    log: rec.Recording, max_frames: int = DEFAULT_MAX_FRAMES, speed: float = DEFAULT_SPEED, model=None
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
    geoms = rec.scene_geoms(model)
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
    looks = rec.lamp_states(log.lamp_lit[frames], log.window_open[frames])
    for geom in (g for g in geoms if g.part == "lamp"):
        for state, look in enumerate(rec.LAMP_STATES):
            path = f"{ROOT}/lamps/lamp_{geom.lamp}/{look}"
            commands += _geom_commands(path, geom, rec.lamp_colour(geom, look))
            on = looks[:, geom.lamp] == state
            commands.append(_visible(path, on[0]))
            clips.append(_clip(path, fps, [_switch_track(times, on)]))

    for geom in (g for g in geoms if g.part == "robot"):
        commands += _geom_commands(f"{ROOT}/robot/{geom.name}", geom, geom.rgba)
    chassis = next(g for g in geoms if g.part == "chassis")
    dominant = log.dominant[frames]
    for index, name in enumerate(rec.DOMINANT_NAMES):
        path = f"{ROOT}/robot/chassis_{name}"
        commands += _geom_commands(path, chassis, (*rec.DOMINANT_COLOURS[name], 1.0))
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


def _legend(log: rec.Recording, fps: float, first_step: int) -> str:
    chips = "".join(
        f'<span class="chip" style="background:#{_hex(rec.DOMINANT_COLOURS[name]):06x}"></span>{name} '
        for name in rec.DOMINANT_NAMES
    )
    settings = log.metadata["settings"]
    title = html.escape(f"{log.path.name}: {settings['controller']}, seed {settings['seed']}, {len(log)} steps")
    truncated = "" if log.complete else " (truncated log)"
    return f"""
<div id="khepera-legend">
  <b>{title}{truncated}</b><br>chassis colour = dominant emotion: {chips}<br>
  lamps: dim = exhausted, yellow = lit, white = releasing energy · step <span id="khepera-step">{first_step}</span>
</div>
<script>
  setInterval(function () {{
    var animator = viewer.animator;
    if (animator) document.getElementById("khepera-step").textContent =
      String(Math.round({first_step} + animator.time * {fps}));
  }}, 200);
</script>"""


_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
  body {{ margin: 0; }}
  #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
  #khepera-legend {{ position: absolute; left: 8px; bottom: 8px; padding: 6px 10px; font: 13px sans-serif;
    background: rgba(255, 255, 255, 0.85); border-radius: 4px; }}
  .chip {{ display: inline-block; width: 10px; height: 10px; margin: 0 3px 0 6px; border: 1px solid #333; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>{bundle}</script>
<script>
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  (function (commands) {{
    for (var i = 0; i < commands.length; i++) {{
      var text = atob(commands[i]), bytes = new Uint8Array(text.length);
      for (var j = 0; j < text.length; j++) bytes[j] = text.charCodeAt(j);
      viewer.handle_command_bytearray(bytes);
    }}
  }})([{commands}]);
</script>
{legend}
</body>
</html>
"""


def _bundle() -> str:
    import meshcat

    path = pathlib.Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    # "</script>" inside the bundle would end the inline script early; escape it as JavaScript allows.
    return path.read_text(encoding="utf-8").replace("</script>", "<\\/script>")


def render_html(
    log: rec.Recording, max_frames: int = DEFAULT_MAX_FRAMES, speed: float = DEFAULT_SPEED, model=None
) -> str:
    """The standalone replay page of a recording (meshcat's viewer and the commands inlined)."""
    commands = scene_commands(log, max_frames, speed, model)
    packed = ",".join(f'"{base64.b64encode(_pack(c)).decode()}"' for c in commands)
    fps = speed / float(log.metadata["settings"]["control_dt"])
    return _PAGE.format(
        title=html.escape(f"khepera-emo replay: {log.path.name}"),
        bundle=_bundle(),
        commands=packed,
        legend=_legend(log, fps, int(log.step[0])),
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
        FileNotFoundError, recording.RecordingError: see `recording.read_recording`.
    """
    log = rec.read_recording(log_path)
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(render_html(log, max_frames, speed), encoding="utf-8")
    return out


def serve(log_path: str | os.PathLike, max_frames: int = DEFAULT_MAX_FRAMES, speed: float = DEFAULT_SPEED):
    """Starts a meshcat server on this machine's loopback and loads the replay into it.

    Returns:
        The `meshcat.Visualizer`; `.url()` is the page to open. The server runs until `stop(vis)` or until this
        process exits.

    Raises:
        FileNotFoundError, recording.RecordingError: see `recording.read_recording`.
    """
    import meshcat

    log = rec.read_recording(log_path)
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
