"""The wall time in run manifests: written as the work goes (a killed session keeps it), charged per run."""

from __future__ import annotations

import json
import pathlib
import time

import pytest

from khepera_emo.runs.wallclock import WallClock


def _run(tmp_path: pathlib.Path, name: str) -> pathlib.Path:
    run = tmp_path / name
    run.mkdir()
    (run / "manifest.json").write_text(json.dumps({"wall_seconds": 1.0}))
    return run


def _wall(run: pathlib.Path) -> float:
    return json.loads((run / "manifest.json").read_text())["wall_seconds"]


def test_time_is_written_while_the_work_goes_on(tmp_path):
    # A session killed with SIGKILL never reaches close(): what flush wrote is what it keeps.
    run = _run(tmp_path, "a")
    clock = WallClock(every=0)
    clock.start(run)
    time.sleep(0.05)
    clock.flush()
    written = _wall(run)
    assert written >= 1.05
    time.sleep(0.05)
    clock.flush()
    assert _wall(run) >= written + 0.05


def test_flush_waits_for_its_interval(tmp_path):
    run = _run(tmp_path, "a")
    clock = WallClock(every=3600)
    clock.start(run)
    time.sleep(0.02)
    clock.flush()
    assert _wall(run) == 1.0
    clock.close()
    assert _wall(run) >= 1.02


def test_each_run_is_charged_only_while_one_of_its_jobs_runs(tmp_path):
    first, second = _run(tmp_path, "first"), _run(tmp_path, "second")
    clock = WallClock(every=3600)
    clock.start(first)
    clock.start(first)  # two jobs at once count once
    time.sleep(0.1)
    clock.end(first)
    clock.start(second)
    time.sleep(0.1)
    clock.end(first)
    time.sleep(0.1)
    clock.end(second)
    clock.end(second)  # one end too many is ignored
    clock.close()
    assert _wall(first) - 1.0 == pytest.approx(0.2, abs=0.05)
    assert _wall(second) - 1.0 == pytest.approx(0.2, abs=0.05)
