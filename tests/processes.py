"""Helpers for tests that kill a run mid-way (imported by the test modules: `from processes import ...`)."""

from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import time


def _stat(path: pathlib.Path) -> list[str] | None:
    """The fields after the command of a /proc/PID/stat file (state, ppid, ...); None once the process is gone."""
    try:
        # "pid (command) state ppid ...": the command may hold spaces and parentheses, so split after the last ")".
        return path.read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None


def children(pid: int) -> list[int]:
    """The ids of the processes whose parent is `pid` (read from /proc: Linux only)."""
    stats = ((path, _stat(path)) for path in pathlib.Path("/proc").glob("[0-9]*/stat"))
    return [int(path.parent.name) for path, fields in stats if fields is not None and int(fields[1]) == pid]


def running(pid: int) -> bool:
    """Whether process `pid` exists and is not a zombie."""
    fields = _stat(pathlib.Path(f"/proc/{pid}/stat"))
    return fields is not None and fields[0] != "Z"


def still_running(pids: list[int], timeout: float) -> list[int]:
    """Waits up to `timeout` seconds for the processes `pids` to exit (however slow the machine is); returns those
    still running then."""
    deadline = time.time() + timeout
    while any(running(pid) for pid in pids) and time.time() < deadline:
        time.sleep(0.2)
    return [pid for pid in pids if running(pid)]


def kill_when_written(
    arguments: list[str],
    directory: pathlib.Path,
    pattern: str,
    timeout: float = 300.0,
    program: tuple[str, ...] = (sys.executable, "-m", "khepera_emo.cli"),
) -> tuple[float, list[int]]:
    """Runs `python -m khepera_emo.cli ARGUMENTS` and SIGKILLs it as soon as a file matching `pattern` (a glob
    under `directory`, e.g. "checkpoints/*.npz") exists: a run killed between two checkpoints.

    Args:
        arguments: the command line's arguments.
        directory, pattern: the file awaited.
        timeout: the longest wait for it (s).
        program: what runs the arguments (another: `(sys.executable, "-c", SCRIPT)`, with no arguments).

    Returns:
        The time of the kill (s, `time.time()`) and the ids of the processes the run had started, which the kill
        leaves behind.

    Raises:
        AssertionError: the command ended before such a file appeared.
    """
    command = [*program, *arguments]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + timeout
    while not list(directory.glob(pattern)) and time.time() < deadline and process.poll() is None:
        time.sleep(0.05)
    assert process.poll() is None, "the run ended before it could be killed"
    started = children(process.pid)
    os.kill(process.pid, signal.SIGKILL)
    killed_at = time.time()
    process.wait()
    return killed_at, started
