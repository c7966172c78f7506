"""Run directories: written in a staging directory, then published atomically (nothing half-written)."""

from __future__ import annotations

import json
import os
import pathlib
import platform
import shutil
import subprocess
import tempfile
from importlib import metadata

import numpy as np

PACKAGES = ("khepera-emo", "mujoco", "dm_control", "numpy", "torch", "pandas")


def staging_dir(out: str | os.PathLike) -> pathlib.Path:
    """A fresh temporary directory beside `out` (same file system, so the final rename is atomic).

    Raises:
        OSError: the parent of `out` cannot be created or written.
    """
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    return pathlib.Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))


def publish(staging: pathlib.Path, out: str | os.PathLike) -> None:
    """Replaces `out` with the staging directory in one rename (an old `out` is removed first)."""
    out = pathlib.Path(out)
    if out.exists():
        shutil.rmtree(out)
    os.replace(staging, out)


def write_atomic(path: pathlib.Path, data: bytes) -> None:
    """Writes a file so that a reader, or a crash, sees the old contents or the new, never a part."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def provenance() -> dict:
    """Package versions, git commit and machine, for a manifest."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
            cwd=pathlib.Path(__file__).parent,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = None
    return {"versions": versions, "git_commit": commit, "machine": platform.platform(), "cpus": os.cpu_count()}


def write_trial(directory: pathlib.Path, result, settings: dict) -> None:
    """Writes periods.csv, networks.npz and manifest.json of a batch of trials."""
    result.periods.to_csv(directory / "periods.csv", index=False)
    np.savez_compressed(directory / "networks.npz", **result.weights, controllers=result.periods["controller"].unique())
    manifest = {"settings": settings, **provenance()}
    (directory / "manifest.json").write_text(json.dumps(manifest, indent=2, default=str))
