"""One worker pool for every long run: an experiment's (and a sweep's) batches, a fit's optimisers, a baseline's trials.

A job is a module-level function and its arguments (`Job`): picklable by reference, so that it reaches another
process. `run_pool` runs a list of them in spawned local worker processes or as Ray tasks, hands each finished
job's result to a callback as it comes back, and re-raises a job's exception in the caller. Local workers are
spawned, never forked: a fork of a process that holds torch's or MuJoCo's threads can hang or inherit their state
half-made. Ray is an optional extra (`pip install 'khepera-emo[cluster]'`); asking for it without it is one clear
error (`check_backend`).

Wall time: a job may name the run directory it works for (`Job.run`). That run's manifest is then charged, in
"wall_seconds", the time during which at least one of its jobs was in a worker (`wallclock.WallClock`; with Ray,
from the jobs' submission, since Ray does not say when a task leaves its queue), written at the clock's interval
while the pool waits and once more when it stops, also by an error: a killed session loses at most one interval.

A job can talk to the pool's owner while it runs: in the job, `worker_messages()` gives a sink whose
`put(message)` reaches the owner's `on_message` callback (an experiment's robot-steps, for its progress bar), and
`worker_owner()` the process id of the owner, so that a job whose owner was killed can stop instead of writing
into a run believed stopped. A Ray task has neither (both None): its progress is its result. A local worker whose
owner is gone exits by itself within `OWNER_POLL_SECONDS`, busy or idle, whatever its job does (a job that must
write nothing at all after the kill checks `worker_owner()` before each write, as an experiment's batch does).
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import multiprocessing
import os
import pathlib
import sys
import threading
import time
from collections.abc import Callable, Sequence
from queue import Empty
from typing import Any

from khepera_emo.runs.wallclock import WallClock

BACKENDS = ("local", "ray")
POLL_SECONDS = 0.2  # the longest the owner of local workers waits for a message before it looks for finished jobs
OWNER_POLL_SECONDS = 0.2  # how often a local worker looks whether the pool's owner is still its parent


@dataclasses.dataclass(frozen=True)
class Job:
    """One job of a pool: `function(*args)` in a worker.

    Attributes:
        function: a module-level function (a spawned worker or a Ray task imports it by its name).
        args: its positional arguments, picklable.
        run: the run directory whose manifest is charged the wall time of this job, a tuple of them (a sweep's pack of
            several settings' batches: each is charged), or None (nothing charged).
    """

    function: Callable[..., Any]
    args: tuple[Any, ...] = ()
    run: pathlib.Path | tuple[pathlib.Path, ...] | None = None

    def __post_init__(self) -> None:
        name = getattr(self.function, "__qualname__", None)
        if not callable(self.function) or name is None or "<" in name:
            # A lambda or a function defined in another function cannot be pickled by name, and the error pickle
            # gives from inside the pool does not say which job it was.
            raise ValueError(
                f"function={self.function!r}: expected a module-level function (a worker imports it by its name)"
            )
        if not isinstance(self.args, tuple):
            raise ValueError(f"args={self.args!r}: expected a tuple of the function's positional arguments")
        if self.run is not None:
            paths = self.run if isinstance(self.run, tuple) else (self.run,)
            if not paths or not all(isinstance(path, str | os.PathLike) for path in paths):
                raise ValueError(
                    f"run={self.run!r}: expected a run directory (a path) or None (or a tuple of run directories)"
                )
            runs = tuple(pathlib.Path(path) for path in paths)
            object.__setattr__(self, "run", runs if isinstance(self.run, tuple) else runs[0])

    @property
    def runs(self) -> tuple[pathlib.Path, ...]:
        """The run directories charged this job's wall time (none, one or several)."""
        if self.run is None:
            return ()
        return self.run if isinstance(self.run, tuple) else (self.run,)


def _import_ray() -> Any:
    try:
        import ray
    except ImportError as error:
        raise RuntimeError(
            "the Ray backend needs Ray: install the cluster extra, pip install 'khepera-emo[cluster]'"
        ) from error
    return ray


def check_backend(backend: str) -> None:
    """Raises a ValueError for an unknown backend, a RuntimeError when Ray is asked for but not installed."""
    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}: expected 'local' or 'ray'")
    if backend == "ray":
        _import_ray()


# In a job: where `worker_messages()` sends and who owns the pool (set by the worker's initializer, or by the owner
# around an inline job). A Ray task's process never sets them.
_MESSAGES: Any = None
_OWNER: int | None = None
_QUEUE: Any = None  # in a local worker: the queue to the pool's owner (its messages and each job's start and end)


def worker_messages() -> Any:
    """In a job: a sink whose `put(message)` reaches the pool owner's `on_message`; None in a Ray task or outside a
    pool."""
    return _MESSAGES


def worker_owner() -> int | None:
    """In a job run by a local worker process: the process id of the pool's owner (its parent while the owner
    lives); None in the owner's own process (inline), in a Ray task, or outside a pool."""
    return _OWNER


class _QueueMessages:
    """A worker's sink of messages: each goes, tagged, on the queue the pool's owner reads."""

    def __init__(self, queue: Any):
        self._queue = queue

    def put(self, message: Any) -> None:
        self._queue.put(("message", message))


class _InlineMessages:
    """The sink of a job run in the owner's process: each message goes to `on_message` at once, and the wall time
    is written as it goes (no one else waits to write it)."""

    def __init__(self, on_message: Callable[[Any], None] | None, clock: WallClock):
        self._on_message, self._clock = on_message, clock

    def put(self, message: Any) -> None:
        if self._on_message is not None:
            self._on_message(message)
        self._clock.flush()


def _start_worker(queue: Any, owner: int) -> None:
    # The queue goes to each worker as it starts (no manager process, which would outlive a killed owner), and the
    # owner's id with it: a worker that takes a job only after the owner was killed would find init as its parent.
    global _MESSAGES, _OWNER, _QUEUE
    _QUEUE, _MESSAGES, _OWNER = queue, _QueueMessages(queue), owner
    threading.Thread(target=_exit_when_orphaned, args=(owner,), name="owner-watch", daemon=True).start()


def _exit_when_orphaned(owner: int) -> None:
    # A worker outlives a SIGKILL of its owner: busy, it would run its job on and write into a run believed stopped,
    # or that a --resume is running again (a baseline's trial trained twice); idle, it would wait forever for work
    # that never comes. So it ends as the kill would have ended it: every run writes its files atomically, and a
    # resume redoes the job that was cut off.
    while os.getppid() == owner:
        time.sleep(OWNER_POLL_SECONDS)
    print(f"worker {os.getpid()}: the process that started it ({owner}) is gone; stopping", file=sys.stderr)
    os._exit(1)  # at once, from this thread: the job's own thread may be deep in torch or MuJoCo


def _worker_job(function: Callable[..., Any], args: tuple[Any, ...], runs: list[str]) -> Any:
    # The owner charges the runs' wall time from the job's start in a worker to its end, not from its submission:
    # a job waiting for a free worker is not being worked on.
    for run in runs:
        _QUEUE.put(("start", run))
    try:
        return function(*args)
    finally:
        for run in runs:
            _QUEUE.put(("end", run))


def _ray_job(function: Callable[..., Any], args: tuple[Any, ...]) -> Any:
    return function(*args)


def run_pool(
    jobs: Sequence[Job],
    workers: int = 1,
    *,
    backend: str = "local",
    address: str | None = None,
    inline: bool = False,
    on_result: Callable[[Job, Any], None] | None = None,
    on_message: Callable[[Any], None] | None = None,
    clock: WallClock | None = None,
) -> list[Any]:
    """Runs `jobs` in a pool of workers; returns their results in the order of `jobs`.

    Args:
        jobs: the jobs, started in this order.
        workers: local worker processes (at most one per job); with Ray, every job is submitted at once and the
            cluster's CPUs decide how many run together.
        backend: "local" (spawned worker processes) or "ray" (Ray tasks of one CPU each).
        address: the Ray cluster's address ("auto", "HOST:PORT"); None starts a local Ray (ray backend only).
        inline: run the jobs one after another in this process instead (local backend): no start-up of another
            interpreter, for a pool of one worker.
        on_result: called as on_result(job, result) in this process as each job finishes (jobs found finished at
            one look: in the order of `jobs`).
        on_message: called in this process with each message a job `put` to `worker_messages()`.
        clock: the wall-time clock of the jobs' runs (default a new `WallClock`); flushed at its interval while the
            pool waits, and closed when the pool stops.

    Returns:
        Each job's result, in the order of `jobs`.

    Raises:
        ValueError: a bad argument (named, with what was expected).
        RuntimeError: Ray asked for but not installed.
        Exception: the first exception a job raised, re-raised here; a local worker's traceback is attached as its
            cause. Local workers first run the jobs already submitted to their end (as a
            `concurrent.futures.ProcessPoolExecutor` that shuts down); Ray tasks already submitted go on.
    """
    jobs = list(jobs)
    for k, job in enumerate(jobs):
        if not isinstance(job, Job):
            raise ValueError(f"jobs[{k}]={job!r}: expected a Job (a module-level function and its arguments)")
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"workers={workers!r}: expected an integer >= 1 (worker processes)")
    check_backend(backend)
    if inline and backend != "local":
        raise ValueError(f"inline=True with backend={backend!r}: expected backend='local' (inline runs jobs here)")
    clock = WallClock() if clock is None else clock
    results: dict[int, Any] = {}

    def finished(index: int, result: Any) -> None:
        results[index] = result
        if on_result is not None:
            on_result(jobs[index], result)

    try:
        if not jobs:
            pass  # nothing to do: no worker spawned, no Ray started
        elif backend == "ray":
            _run_ray(jobs, address, finished, clock)
        elif inline:
            _run_inline(jobs, finished, on_message, clock)
        else:
            _run_spawned(jobs, min(workers, len(jobs)), finished, on_message, clock)
    finally:
        clock.close()
    return [results[k] for k in range(len(jobs))]


def _run_inline(
    jobs: list[Job],
    finished: Callable[[int, Any], None],
    on_message: Callable[[Any], None] | None,
    clock: WallClock,
) -> None:
    global _MESSAGES, _OWNER
    saved = _MESSAGES, _OWNER
    # No owner to watch: the job runs in the owner itself, which nothing can kill without killing the job.
    _MESSAGES, _OWNER = _InlineMessages(on_message, clock), None
    try:
        for index, job in enumerate(jobs):
            for run in job.runs:
                clock.start(run)
            try:
                result = job.function(*job.args)
            finally:
                for run in job.runs:
                    clock.end(run)
            clock.flush()
            finished(index, result)
    finally:
        _MESSAGES, _OWNER = saved


def _run_spawned(
    jobs: list[Job],
    workers: int,
    finished: Callable[[int, Any], None],
    on_message: Callable[[Any], None] | None,
    clock: WallClock,
) -> None:
    context = multiprocessing.get_context("spawn")  # no fork of a process holding torch/MuJoCo threads
    queue = context.Queue()

    def take_messages(wait: float = 0.0) -> None:
        # What the workers said: a job's start or end (the wall time), or a job's own message. The first is waited
        # for up to `wait` seconds, so that a job's start is counted when it comes, not at the next look.
        while True:
            try:
                kind, payload = queue.get(timeout=wait) if wait > 0 else queue.get_nowait()
            except Empty:
                return
            wait = 0.0  # then only what is there already, and the results
            if kind == "start":
                clock.start(pathlib.Path(payload))
            elif kind == "end":
                clock.end(pathlib.Path(payload))
            elif on_message is not None:
                on_message(payload)

    with concurrent.futures.ProcessPoolExecutor(
        max_workers=workers, mp_context=context, initializer=_start_worker, initargs=(queue, os.getpid())
    ) as pool:
        futures = [pool.submit(_worker_job, job.function, job.args, [str(run) for run in job.runs]) for job in jobs]
        waiting = dict(enumerate(futures))  # job index → its future, those not yet handed to `finished`
        while waiting:
            take_messages(wait=POLL_SECONDS)
            clock.flush()
            for index in [k for k, future in waiting.items() if future.done()]:
                finished(index, waiting.pop(index).result())  # a worker's exception is raised here, in the owner
    take_messages()  # the workers have exited: what they said last is all in the queue now


def _run_ray(jobs: list[Job], address: str | None, finished: Callable[[int, Any], None], clock: WallClock) -> None:
    ray = _import_ray()
    if not ray.is_initialized():
        ray.init(address=address)
    task = ray.remote(num_cpus=1)(_ray_job)
    refs = {task.remote(job.function, job.args): index for index, job in enumerate(jobs)}
    # Ray does not say when a task leaves its queue: a run's time counts from its tasks' submission.
    for index in refs.values():
        for run in jobs[index].runs:
            clock.start(run)
    while refs:
        ready, _ = ray.wait(list(refs), num_returns=1, timeout=max(clock.every, 1.0))
        for ref in ready:
            index = refs.pop(ref)
            result = ray.get(ref)  # a task's exception is raised here
            for run in jobs[index].runs:
                clock.end(run)
            finished(index, result)
        clock.flush()
