"""The wall time a run directory's work took, kept in its manifest's "wall_seconds" as the work goes.

A session that is killed (the way long runs end: `kill -9` at a session's limit) runs no `finally`, so the time is
written every `every` seconds while work goes on, not once at the end: a killed session loses at most that much.
Several runs can share one pool (a sweep's settings): each run is charged only the time during which at least one
of its own batches was in a worker, so the settings' times are theirs and not the whole pool's.
"""

from __future__ import annotations

import json
import pathlib
import time

from khepera_emo.runs import results

FLUSH_SECONDS = 60.0  # how often the time counted so far is written into the manifests


def add_wall_seconds(run: pathlib.Path, seconds: float) -> None:
    """Adds `seconds` of wall time to the "wall_seconds" of `run`'s manifest (written atomically)."""
    path = pathlib.Path(run) / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["wall_seconds"] = manifest.get("wall_seconds", 0.0) + seconds
    results.write_atomic(path, json.dumps(manifest, indent=2).encode())


class WallClock:
    """Per run: the wall time with at least one of its jobs being worked on, written to its manifest as it goes.

    Only the process that owns the runs' manifests while the work goes on (the pool's coordinator) uses it.

    Args:
        every: seconds between writes into the manifests (`flush`); 0 writes at every `flush`.

    Attributes:
        every: as given.
    """

    def __init__(self, every: float = FLUSH_SECONDS):
        self.every = every
        self._active: dict[pathlib.Path, int] = {}  # jobs of the run being worked on now
        self._since: dict[pathlib.Path, float] = {}  # while active: when its time was last counted (time.time())
        self._unwritten: dict[pathlib.Path, float] = {}  # seconds counted but not yet in the manifest
        self._written = time.time()

    def start(self, run: pathlib.Path) -> None:
        """One of `run`'s jobs went to a worker."""
        run = pathlib.Path(run)
        if not self._active.get(run):
            self._since[run] = time.time()
        self._active[run] = self._active.get(run, 0) + 1

    def end(self, run: pathlib.Path) -> None:
        """One of `run`'s jobs came back (finished or failed); a job never started is ignored."""
        run = pathlib.Path(run)
        if not self._active.get(run):
            return
        self._active[run] -= 1
        if not self._active[run]:
            self._count(run, time.time())
            del self._since[run]

    def flush(self, force: bool = False) -> None:
        """Writes the time counted so far into the manifests, if `every` seconds have passed (or `force`)."""
        now = time.time()
        if not force and now - self._written < self.every:
            return
        self._written = now
        for run in list(self._since):
            self._count(run, now)
            self._since[run] = now
        for run, seconds in self._unwritten.items():
            add_wall_seconds(run, seconds)
        self._unwritten.clear()

    def close(self) -> None:
        """Ends every job still counted (the pool stopped, maybe by an error) and writes the time."""
        now = time.time()
        for run in list(self._since):
            self._count(run, now)
        self._since.clear()
        self._active.clear()
        self.flush(force=True)

    def _count(self, run: pathlib.Path, now: float) -> None:
        self._unwritten[run] = self._unwritten.get(run, 0.0) + now - self._since[run]
