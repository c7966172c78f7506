"""The worker pool of every long run (`runs/pool.py`): jobs in spawned workers or inline, each result to the
callback, a job's messages to its owner, a worker's exception in the caller, the wall time charged, bad arguments
named."""

from __future__ import annotations

import json
import math
import os
import sys
import time

import pytest
from processes import kill_when_written, still_running

from khepera_emo.runs import pool
from khepera_emo.runs.wallclock import WallClock


# The jobs: module-level, so that a spawned worker imports them by name (from this test module).
def _square(k: int) -> int:
    return k * k


def _tell(k: int) -> int | None:
    pool.worker_messages().put(("hello", k))
    return pool.worker_owner()


def _fail(k: int) -> None:
    raise ValueError(f"job {k} went wrong")


def _nap(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


@pytest.mark.parametrize("inline", [False, True], ids=["spawned", "inline"])
def test_the_pool_runs_each_job_and_hands_each_result_to_the_callback(inline):
    jobs = [pool.Job(_square, (k,)) for k in range(4)]
    seen = []
    results = pool.run_pool(jobs, 2, inline=inline, on_result=lambda job, result: seen.append((job, result)))
    assert results == [0, 1, 4, 9]  # in the order of the jobs
    assert sorted((job.args[0], result) for job, result in seen) == [(0, 0), (1, 1), (2, 4), (3, 9)]


@pytest.mark.parametrize("inline", [False, True], ids=["spawned", "inline"])
def test_a_jobs_messages_reach_the_owner_and_a_worker_knows_its_owner(inline):
    messages = []
    owners = pool.run_pool([pool.Job(_tell, (k,)) for k in range(3)], 2, inline=inline, on_message=messages.append)
    assert sorted(messages) == [("hello", 0), ("hello", 1), ("hello", 2)]
    # A spawned worker is told the owner's process id (to stop when it is gone); an inline job has no owner to watch.
    assert owners == ([None] * 3 if inline else [os.getpid()] * 3)
    assert pool.worker_messages() is None and pool.worker_owner() is None  # outside a job: no pool


@pytest.mark.parametrize("inline", [False, True], ids=["spawned", "inline"])
def test_a_workers_exception_reaches_the_caller_with_its_message(inline):
    jobs = [pool.Job(_square, (1,)), pool.Job(_fail, (7,))]
    with pytest.raises(ValueError, match="job 7 went wrong"):
        pool.run_pool(jobs, 2, inline=inline)


def test_a_run_is_charged_the_time_its_jobs_are_in_a_worker(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "manifest.json").write_text(json.dumps({"wall_seconds": 0.0}))
    pool.run_pool([pool.Job(_nap, (0.5,), run), pool.Job(_nap, (0.5,), str(run))], 2, clock=WallClock(every=0))
    wall = json.loads((run / "manifest.json").read_text())["wall_seconds"]
    assert 0.4 <= wall < 30  # the two jobs side by side, each half a second, charged once


def test_no_jobs_run_nothing():
    assert pool.run_pool([], 4) == []


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: pool.Job(lambda: 0), r"function=<function .*<lambda>.*: expected a module-level function"),
        (lambda: pool.Job(_square, [1]), r"args=\[1\]: expected a tuple"),
        (lambda: pool.Job(_square, (1,), run=3), r"run=3: expected a run directory \(a path\) or None"),
        (lambda: pool.run_pool([(_square, (1,))]), r"jobs\[0\]=\(<function _square.*: expected a Job"),
        (lambda: pool.run_pool([pool.Job(_square, (1,))], 0), r"workers=0: expected an integer >= 1"),
        (lambda: pool.run_pool([pool.Job(_square, (1,))], True), r"workers=True: expected an integer >= 1"),
        (
            lambda: pool.run_pool([pool.Job(_square, (1,))], backend="slurm"),
            "backend='slurm': expected 'local' or 'ray'",
        ),
    ],
)
def test_bad_arguments_are_named_with_what_was_expected(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_inline_is_for_the_local_backend(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", object())  # as if Ray were installed: the check is of the arguments
    with pytest.raises(ValueError, match="inline=True with backend='ray': expected backend='local'"):
        pool.run_pool([pool.Job(_square, (1,))], backend="ray", inline=True)


def test_ray_asked_for_but_missing_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # None in sys.modules makes the import fail
    with pytest.raises(RuntimeError, match=r"pip install 'khepera-emo\[cluster\]'"):
        pool.run_pool([pool.Job(_square, (1,))], backend="ray")
    with pytest.raises(RuntimeError, match=r"khepera-emo\[cluster\]"):
        pool.check_backend("ray")


@pytest.mark.slow  # starts a local Ray
def test_ray_tasks_return_each_result_and_a_tasks_exception():
    # Ray's workers import a job by its module, which must be installed: this test module is not, the package is.
    ray = pytest.importorskip("ray", reason="the cluster extra (ray) is not installed")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        seen = []
        jobs = [pool.Job(math.factorial, (k,)) for k in range(4)]
        assert pool.run_pool(jobs, backend="ray", on_result=lambda job, result: seen.append(result)) == [1, 1, 2, 6]
        assert sorted(seen) == [1, 1, 2, 6]
        # A task talks only by its result: no messages to send, no owner to watch.
        assert pool.run_pool([pool.Job(pool.worker_messages), pool.Job(pool.worker_owner)], backend="ray") == [None] * 2
        with pytest.raises(ValueError, match="math domain error"):
            pool.run_pool([pool.Job(math.sqrt, (-1.0,))], backend="ray")
    finally:
        ray.shutdown()


def test_the_workers_exit_when_the_pools_owner_is_killed(tmp_path):
    """After a SIGKILL of the pool's owner, its workers exit by themselves: the busy one, which would run its job on
    into a run believed stopped, and the idle one, which would wait forever for a job that never comes."""
    started = tmp_path / "started"
    script = "\n".join(
        [
            "import pathlib, time",
            "from khepera_emo.runs import pool",
            # Standard-library jobs: the workers import them by name, as they would a run's own.
            f"jobs = [pool.Job(pathlib.Path.touch, (pathlib.Path({str(started)!r}),)), pool.Job(time.sleep, (600,))]",
            "pool.run_pool(jobs, 2)",
        ]
    )
    _, workers = kill_when_written([], tmp_path, started.name, program=(sys.executable, "-c", script))
    assert len(workers) >= 2, "the pool had not started its two workers"
    assert not still_running(workers, timeout=30), "workers still run after their pool's owner was killed"
