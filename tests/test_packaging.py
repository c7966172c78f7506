"""A wheel built from the repository works on its own: it carries the MJCF files (inside the package, as
khepera_emo/models/), the replay page's assets and the licence, and `make_env()` runs from it with no clone in sight.

The wheel is built offline (the venv's setuptools, no build isolation, no index) from a copy of the repository's
files, so that nothing beside the copy (this checkout's models/, its egg-info) can make it pass.
"""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
MODELS = ("arena.xml", "khepera.xml")
ASSETS = ("page.html", "panels.html")

# Run in a fresh interpreter whose only way to the package is PYTHONPATH: what it imported, from where, and a step.
PROBE = """
import json, math
import khepera_emo
from khepera_emo.arena import model
from khepera_emo.runs import results
from khepera_emo.task import make_env

env = make_env(seed=1)
env.reset()
step = env.step([1.0, 0.5])
print(json.dumps({
    "package": khepera_emo.__file__,
    "models": str(model.MODELS_DIR),
    "code_hash": results.code_hash(),
    "reward": float(step.reward),
    "finite": all(math.isfinite(float(x)) for value in step.observation.values() for x in value.ravel()),
}))
"""
HASH = "import json; from khepera_emo.runs import results as r; print(json.dumps([str(r.MODELS_DIR), r.code_hash()]))"


def _copy_of_the_repository(into: pathlib.Path) -> pathlib.Path:
    """The repository's files (tracked, and new ones not ignored) copied into `into`; results/ is left out (run
    data, tens of MB, not part of the package)."""
    listed = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=ROOT, capture_output=True, text=True
    )
    if listed.returncode != 0:
        pytest.skip("not a git checkout: the files of the repository are not known")
    for name in listed.stdout.splitlines():
        source = ROOT / name
        if name.startswith("results/") or not source.is_file():  # a tracked file deleted in the working tree
            continue
        (into / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source, into / name)
    return into


def _run(args: list[str], cwd: pathlib.Path, pythonpath: pathlib.Path | None = None) -> str:
    env = {key: value for key, value in os.environ.items() if key != "PYTHONPATH"}
    env["MUJOCO_GL"] = "disable"
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    done = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    what = " ".join(args[1:4]) if args[1] != "-c" else "the probe"
    assert done.returncode == 0, f"{what} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done.stdout


def test_a_wheel_carries_the_models_and_runs_make_env_on_its_own(tmp_path):
    clone = _copy_of_the_repository(tmp_path / "clone")
    dist = tmp_path / "dist"
    pip = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index", "-w", str(dist)]
    _run([*pip, str(clone)], cwd=tmp_path)
    (wheel,) = dist.glob("khepera_emo-*.whl")

    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        for model in MODELS:  # the same bytes as the repository's models/
            assert archive.read(f"khepera_emo/models/{model}") == (ROOT / "models" / model).read_bytes(), model
        missing = {f"khepera_emo/media/replay_assets/{asset}" for asset in ASSETS} - names
        assert not missing, f"the wheel lacks the replay assets {missing}"
        (licence,) = [name for name in names if name.endswith(".dist-info/licenses/LICENSE")]
        assert archive.read(licence) == (ROOT / "LICENSE").read_bytes()
        assert not any(name.startswith("models/") for name in names), "the models belong inside the package"
        archive.extractall(tmp_path / "site")

    elsewhere = tmp_path / "elsewhere"  # no khepera_emo/ or models/ here, nor above it
    elsewhere.mkdir()
    site = (tmp_path / "site").resolve()
    probe = json.loads(_run([sys.executable, "-c", PROBE], cwd=elsewhere, pythonpath=site).splitlines()[-1])
    assert pathlib.Path(probe["package"]).resolve() == site / "khepera_emo" / "__init__.py"
    assert pathlib.Path(probe["models"]).resolve() == site / "khepera_emo" / "models"
    assert probe["finite"]

    # The clone itself reads its top-level models/, and hashes the same code as the wheel.
    models, clone_hash = json.loads(_run([sys.executable, "-c", HASH], cwd=elsewhere, pythonpath=clone.resolve()))
    assert pathlib.Path(models).resolve() == clone.resolve() / "models"
    assert probe["code_hash"] == clone_hash
