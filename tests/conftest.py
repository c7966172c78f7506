"""Shared fixtures. A MuJoCo warning anywhere in a test is a failure (DESIGN.md, tests in layers)."""

from __future__ import annotations

import os
import pathlib

os.environ.setdefault("MUJOCO_GL", "disable")  # headless: no GLFW warning at import

import pytest  # noqa: E402

MUJOCO_LOG = pathlib.Path("MUJOCO_LOG.TXT")


@pytest.fixture(autouse=True)
def no_mujoco_warnings():
    """Fails a test during which MuJoCo wrote a warning to MUJOCO_LOG.TXT in the working directory."""
    before = MUJOCO_LOG.read_text() if MUJOCO_LOG.exists() else ""
    yield
    after = MUJOCO_LOG.read_text() if MUJOCO_LOG.exists() else ""
    if after != before:
        pytest.fail(f"MuJoCo warned during this test:\n{after[len(before) :]}")
