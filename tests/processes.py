"""Helpers for tests that kill a run mid-way (imported by the test modules: `from processes import ...`)."""

from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import time


def kill_when_written(arguments: list[str], directory: pathlib.Path, pattern: str, timeout: float = 300.0) -> None:
    """Runs `python -m khepera_emo.cli ARGUMENTS` and SIGKILLs it as soon as a file matching `pattern` (a glob
    under `directory`, e.g. "checkpoints/*.npz") exists: a run killed between two checkpoints.

    Raises:
        AssertionError: the command ended before such a file appeared.
    """
    command = [sys.executable, "-m", "khepera_emo.cli", *arguments]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + timeout
    while not list(directory.glob(pattern)) and time.time() < deadline and process.poll() is None:
        time.sleep(0.05)
    assert process.poll() is None, "the run ended before it could be killed"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
