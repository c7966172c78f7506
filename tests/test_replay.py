"""Tests of the meshcat replay: the scene from the model, the animation from the log, the standalone page in
headless Chromium, the live server, bad input and the CLI."""

from __future__ import annotations

import dataclasses
import html
import json
import os
import pathlib
import re
import subprocess
import urllib.request

import conftest_media
import numpy as np
import pytest
import typer
from conftest_media import truncated_copy
from typer.testing import CliRunner

from khepera_emo import cli_media
from khepera_emo import config as config_lib
from khepera_emo.arena import model as model_lib
from khepera_emo.media import log_reader, replay, scene

small_log = conftest_media.small_log  # shared fixtures (tests/conftest_media.py)
trained_run = conftest_media.trained_run

CHROMIUM = pathlib.Path("/usr/bin/chromium")
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=800,600",
    "--virtual-time-budget=3000",  # let the page load and the animation start, in virtual time
    "--host-resolver-rules=MAP * ~NOTFOUND",  # no network: the page must not need one
]
# Collects the page's JavaScript errors and writes them into the DOM a second after load, for --dump-dom.
ERROR_HOOK = """<script>
window.__errors = [];
window.addEventListener("error", function (e) { window.__errors.push(String(e.message)); });
window.addEventListener("unhandledrejection", function (e) { window.__errors.push("rejection: " + e.reason); });
window.addEventListener("load", function () {
  setTimeout(function () {
    var out = document.createElement("pre");
    out.id = "js-errors";
    out.textContent = "JS-ERRORS:" + JSON.stringify(window.__errors) + ":END";
    document.body.appendChild(out);
  }, 1000);
});
</script>"""


@pytest.fixture(scope="module")
def model():
    return model_lib.compile_mjcf(model_lib.build_world_mjcf(0.05))


@pytest.fixture(scope="module")
def log(small_log):
    return log_reader.read_recording(small_log.path)


def _animation(commands):
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    return {clip["path"]: clip["clip"] for clip in animation["animations"]}


# ----------------------------------------------------------------------------------------------------------
# The scene and the animation


def test_scene_is_built_from_the_model(model):
    geoms = scene.scene_geoms(model)
    by_name = {g.name: g for g in geoms}
    parts = {g.part for g in geoms}
    assert parts == {"arena", "lamp", "robot", "chassis"}
    assert sorted(g.lamp for g in geoms if g.part == "lamp") == [0, 1, 2]
    assert by_name["wall_north"].kind == "box" and by_name["wall_north"].rgba == pytest.approx((0.55, 0.35, 0.25, 1))
    assert by_name["wall_north"].size == pytest.approx((1.04, 0.02, 0.05))
    assert by_name["lamp_0"].rgba == pytest.approx((1, 0.9, 0.3, 1))
    floor = by_name["floor"]  # a textured plane: a thin box of the texture's mean colour
    assert floor.size[:2] == pytest.approx((1.0, 1.0)) and 0.75 < floor.rgba[0] < 0.9
    chassis = next(g for g in geoms if g.part == "chassis")
    assert chassis.kind == "cylinder" and chassis.size == pytest.approx((0.055, 0.055, 0.025))
    robot = {g.name for g in geoms if g.part == "robot"}
    assert {"khepera/left_wheel", "khepera/right_wheel", "khepera/chassis_top"} <= robot


def test_animation_follows_pose_lamps_and_dominant_emotion(log, model):
    commands = replay.scene_commands(log, model=model)
    clips = _animation(commands)
    robot = clips["/meshcat/robot"]
    position = next(t for t in robot["tracks"] if t["name"] == ".position")["keys"]
    assert len(position) == len(log)  # 1,000 steps: no down-sampling
    np.testing.assert_allclose([k["value"][:2] for k in position], log.xy)
    assert robot["fps"] == pytest.approx(replay.DEFAULT_SPEED / 0.05)
    for index, name in enumerate(config_lib.DOMINANT_NAMES):
        (track,) = clips[f"/meshcat/robot/chassis_{name}"]["tracks"]
        assert track["name"] == ".visible" and track["type"] == "boolean"
        shown = np.zeros(len(log), dtype=bool)
        for key in track["keys"]:
            shown[key["time"] :] = key["value"]
        dominant = log.dominant == index if name != "neutral" else log.dominant < 0
        np.testing.assert_array_equal(shown, dominant, err_msg=name)
    looks = scene.lamp_states(log.lamp_lit, log.window_open)
    for lamp in range(3):
        (track,) = clips[f"/meshcat/lamps/lamp_{lamp}/lit"]["tracks"]
        shown = np.zeros(len(log), dtype=bool)
        for key in track["keys"]:
            shown[key["time"] :] = key["value"]
        np.testing.assert_array_equal(shown, looks[:, lamp] == 1)
    objects = [c["path"] for c in commands if c["type"] == "set_object"]
    assert "/meshcat/arena/wall_north" in objects and len(objects) == len(set(objects))


def test_long_logs_are_down_sampled_and_the_page_stays_small(log, model):
    frames = replay.frame_indices(50_000, 10_000)
    assert len(frames) == 10_000 and frames[0] == 0 and frames[-1] == 49_999
    np.testing.assert_array_equal(replay.frame_indices(500, 10_000), np.arange(500))
    with pytest.raises(ValueError, match="max_frames=1"):
        replay.frame_indices(10, 1)
    # A 50,000-step run, made by repeating the small log's rows (the page's size depends on the frame count).
    n = 50_000
    long = dataclasses.replace(
        log,
        **{
            f.name: np.resize(getattr(log, f.name), (n, *getattr(log, f.name).shape[1:]))
            for f in dataclasses.fields(log)
            if isinstance(getattr(log, f.name), np.ndarray)
        },
    )
    long.step = np.arange(1, n + 1)
    page = replay.render_html(long, model=model)
    assert len(page.encode()) < 20e6
    position = next(t for t in _animation(replay.scene_commands(long, model=model))["/meshcat/robot"]["tracks"])
    assert len(position["keys"]) == replay.DEFAULT_MAX_FRAMES


def test_page_is_standalone(log, model):
    page = replay.render_html(log, model=model)
    bundle = replay._bundle()
    assert bundle in page  # meshcat's viewer is inlined ...
    ours = page.replace(bundle, "")
    assert "src=" not in ours and "href=" not in ours and "http" not in ours  # ... and nothing is fetched
    assert "MeshCat.Viewer" in ours


# ----------------------------------------------------------------------------------------------------------
# Headless Chromium


def _chromium(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(CHROMIUM), *CHROMIUM_FLAGS, *args], capture_output=True, text=True, timeout=120, check=False
    )


def test_standalone_page_renders_the_arena_in_headless_chromium(small_log, tmp_path):
    if not CHROMIUM.exists():
        message = "Chromium is not installed (/usr/bin/chromium): `apt-get install -y chromium` runs this test"
        if os.environ.get("CI") or os.environ.get("KHEPERA_REQUIRE_CHROMIUM"):
            pytest.fail(message + " (and CI / KHEPERA_REQUIRE_CHROMIUM asks for it)")
        pytest.skip(message)
    from PIL import Image

    page = replay.write_html(small_log.path, tmp_path / "replay.html")
    hooked = tmp_path / "hooked.html"
    hooked.write_text(page.read_text().replace("<head>", "<head>" + ERROR_HOOK, 1))
    dom = _chromium("--dump-dom", hooked.as_uri())
    found = re.search(r'<pre id="js-errors">JS-ERRORS:(.*?):END</pre>', dom.stdout, re.DOTALL)
    assert found, f"the error hook did not report:\n{dom.stderr[-2000:]}"
    errors = json.loads(html.unescape(found.group(1)))
    assert errors == [], f"JavaScript errors: {errors}"

    shot = tmp_path / "replay.png"
    result = _chromium(f"--screenshot={shot}", page.as_uri())
    assert shot.is_file(), f"no screenshot:\n{result.stderr[-2000:]}"
    pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=int)
    assert pixels.shape[:2] == (600, 800)
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    # The background is a blue gradient; the arena adds a pale floor and brown-red walls and bricks.
    floor = (abs(r - g) < 20) & (abs(g - b) < 25) & (r > 150)
    walls = (r > g + 40) & (r > b + 60)
    assert floor.mean() > 0.05, f"no floor in the screenshot ({floor.mean():.3f} of its pixels)"
    assert walls.mean() > 0.005, f"no walls in the screenshot ({walls.mean():.4f} of its pixels)"
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 50


# After load: click the energy panel where `target` is drawn, then report the step counter, the robot's pose in
# the scene (right after the click and half a second later: a click pauses the replay) and the panels' rectangles.
JUMP_HOOK = """<script>
window.addEventListener("load", function () {
  setTimeout(function () {
    var k = window.khepera, canvas = k.canvases[2], rect = canvas.getBoundingClientRect();
    var x = Math.round(k.xOfStep(TARGET));
    canvas.dispatchEvent(new MouseEvent("click", {clientX: rect.left + x, clientY: rect.top + 5, bubbles: true}));
    function pose() {
      var robot = viewer.scene_tree.find(["meshcat", "robot"]).object;
      return {step: Number(document.getElementById("khepera-step").textContent), x: robot.position.x,
              y: robot.position.y, yaw: 2 * Math.atan2(robot.quaternion.z, robot.quaternion.w)};
    }
    var now = pose();
    setTimeout(function () {
      var out = document.createElement("pre");
      out.id = "jump-result";
      out.textContent = "JUMP:" + JSON.stringify({clicked: k.stepAtX(x), now: now, later: pose(),
        viewport: window.innerHeight,
        rects: k.canvases.map(function (c) { var r = c.getBoundingClientRect();
          return [r.left, r.top, r.width, r.height]; })}) + ":END";
      document.body.appendChild(out);
    }, 500);
  }, 1000);
});
</script>"""


def _require_chromium() -> None:
    if not CHROMIUM.exists():
        message = "Chromium is not installed (/usr/bin/chromium): `apt-get install -y chromium` runs this test"
        if os.environ.get("CI") or os.environ.get("KHEPERA_REQUIRE_CHROMIUM"):
            pytest.fail(message + " (and CI / KHEPERA_REQUIRE_CHROMIUM asks for it)")
        pytest.skip(message)


def test_panel_data_are_the_animation_frames(log):
    frames = replay.frame_indices(len(log), 300)
    data = replay.panel_data(log, frames, 200.0)
    assert data["steps"] == log.step[frames].tolist()
    np.testing.assert_allclose(data["intensities"], log.intensities[frames], atol=5e-5)
    np.testing.assert_allclose(data["energy"], log.energy[frames], atol=5e-5)
    assert data["dominant"] == log.dominant[frames].tolist() and data["behaviour"] == log.behaviour[frames].tolist()
    assert len(data["dominant_colours"]) == 5 and len(data["behaviour_colours"]) == 3


def test_panels_jump_and_draw_in_headless_chromium(small_log, log, tmp_path):
    """The panels under the 3-D view are drawn; a click jumps the counter and the robot to the log's step."""
    _require_chromium()
    from PIL import Image

    target = int(log.step[437])
    page = replay.write_html(small_log.path, tmp_path / "replay.html")
    hooked = tmp_path / "hooked.html"
    hooks = ERROR_HOOK + JUMP_HOOK.replace("TARGET", str(target))
    hooked.write_text(page.read_text().replace("<head>", "<head>" + hooks, 1))
    dom = _chromium("--dump-dom", hooked.as_uri())
    errors = re.search(r'<pre id="js-errors">JS-ERRORS:(.*?):END</pre>', dom.stdout, re.DOTALL)
    assert errors and json.loads(html.unescape(errors.group(1))) == [], dom.stderr[-2000:]
    found = re.search(r'<pre id="jump-result">JUMP:(.*?):END</pre>', dom.stdout, re.DOTALL)
    assert found, f"the jump hook did not report:\n{dom.stderr[-2000:]}"
    result = json.loads(html.unescape(found.group(1)))

    clicked = result["clicked"]
    assert abs(clicked - target) <= 2  # the click lands on the frame drawn there (1,000 steps on ~720 px)
    for when in ("now", "later"):  # the counter and the robot show the clicked step, and the replay stays there
        shown = result[when]
        assert shown["step"] == clicked, when
        (row,) = np.flatnonzero(log.step == clicked)
        np.testing.assert_allclose([shown["x"], shown["y"]], log.xy[row], atol=1e-5, err_msg=when)
        turn = (shown["yaw"] - log.heading[row] + np.pi) % (2 * np.pi) - np.pi
        assert abs(turn) < 1e-4, when

    shot = tmp_path / "panels.png"
    _chromium(f"--screenshot={shot}", page.as_uri())
    pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=int)
    # --dump-dom's viewport is shorter than the screenshot's (it keeps room for a window's frame); the panels sit
    # at the bottom of the viewport, so they move down by the difference.
    shift = pixels.shape[0] - result["viewport"]
    drawn = {}
    for name, (left, top, width, height) in zip(replay.PANEL_HEIGHTS, result["rects"], strict=True):
        top += shift
        assert width > 600 and top > 300, (name, width, top)  # under the 3-D view, across the page
        region = pixels[round(top) : round(top + height), round(left) : round(left + width)]
        drawn[name] = (np.abs(region - 250).max(axis=2) > 12).mean()  # pixels off the canvas background
    assert drawn["emotions"] > 0.01, drawn  # four polylines
    assert drawn["dominant"] > 0.95, drawn  # a band with a colour on every frame
    assert drawn["energy"] > 0.3, drawn  # the area under energy, near 1 early on
    assert drawn["behaviour"] > 0.25, drawn  # one of three rows coloured on every frame
    top = round(result["rects"][0][1] + shift)
    panels = pixels[top : top + replay.PANEL_HEIGHTS["emotions"]]
    dark_columns = (panels.max(axis=2) < 60).mean(axis=0)
    assert dark_columns.max() > 0.9, "no cursor across the emotions panel"


# ----------------------------------------------------------------------------------------------------------
# The live server


def test_serve_starts_a_local_viewer_with_the_replay(small_log):
    vis = replay.serve(small_log.path)
    try:
        url = vis.url()
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url, timeout=10) as response:
            assert response.status == 200 and b"MeshCat" in response.read()
        scene = vis.static_html()  # the server's copy of the scene holds our objects and the animation
        assert scene.count("fetch(") > 50
    finally:
        replay.stop(vis)
    assert vis.window.server_proc.poll() is not None


# ----------------------------------------------------------------------------------------------------------
# Bad input and the command line


def test_truncated_log_replays_its_complete_steps_with_a_warning(small_log, tmp_path):
    cut = truncated_copy(small_log.path, tmp_path / "cut.mcap", 0.6)
    with pytest.warns(log_reader.TruncatedRecordingWarning, match="cut.mcap"):
        page = replay.write_html(cut, tmp_path / "cut.html")
    assert page.stat().st_size > 100_000


def _app() -> typer.Typer:
    app = typer.Typer()
    cli_media.register(app)
    return app


def test_cli_replay_writes_html(small_log, tmp_path):
    out = tmp_path / "out" / "replay.html"
    result = CliRunner().invoke(_app(), ["replay", str(small_log.path), "--html", str(out), "--max-frames", "200"])
    assert result.exit_code == 0, result.output
    assert out.is_file() and str(out) in result.output


def test_cli_replay_truncated_log_warns_and_replays(small_log, tmp_path):
    cut = truncated_copy(small_log.path, tmp_path / "cut.mcap", 0.6)
    result = CliRunner().invoke(_app(), ["replay", str(cut), "--html", str(tmp_path / "cut.html")])
    assert result.exit_code == 0, result.output
    assert "Warning:" in result.output and "cut.mcap" in result.output and "truncated" in result.output


def test_cli_replay_bad_input_exits_2_naming_the_file(tmp_path):
    app = _app()
    missing = CliRunner().invoke(app, ["replay", str(tmp_path / "gone.mcap"), "--html", str(tmp_path / "x.html")])
    assert missing.exit_code == 2 and "gone.mcap" in missing.output and "does not exist" in missing.output
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x00" * 100)
    result = CliRunner().invoke(app, ["replay", str(junk), "--html", str(tmp_path / "x.html")])
    assert result.exit_code == 2 and "junk.mcap" in result.output and "not an MCAP file" in result.output
    result = CliRunner().invoke(app, ["replay", str(junk), "--max-frames", "1"])
    assert result.exit_code == 2 and "--max-frames=1" in result.output
    assert not (tmp_path / "x.html").exists()
