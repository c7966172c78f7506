"""The paper's experiment (§3.5, SPEC §10): controllers × trials × steps, in checkpointed batches of robots.

Every (controller, trial) is one robot with its own random streams (SPEC §2): robot id = the controller's
stream id (`ControllerSpec.stream`) × 100,000 + the trial number, so a trial's statistics do not depend on
its batch, the worker count or the backend. Trials are dealt round-robin into batches that mix controllers,
at least one batch per worker. Each batch is a `trial.TrialBatch`, saved atomically into `checkpoints/` at
period boundaries as data only (`checkpoint`: arrays and JSON, with a hash); a killed run resumed with
`resume=True` gives the same statistics as an uninterrupted one.

Run directory layout:
    manifest.json        the full config, seeds, package versions, git commit, machine, state and wall time
    checkpoints/NNN.npz  each batch's latest checkpoint, arrays and JSON only (removed once the run is finished)
    parts/NNN.csv, NNN.npz   each finished batch's periods and networks
    periods.csv          every trial's per-period statistics (controller, trial, robot, period, ...)
    networks.npz         every trial's final networks (hidden, output, controller, trial)
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
import shutil
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from khepera_emo.compared_controllers import controller_spec
from khepera_emo.runs import checkpoint, pool, results
from khepera_emo.runs.experiment_config import ExperimentConfig, config_from_manifest
from khepera_emo.runs.overrides import recorded_setup, resolved_configs
from khepera_emo.runs.pool import check_backend
from khepera_emo.runs.trial import TrialBatch

ROBOTS_PER_CONTROLLER = 100_000  # robot id = the controller's stream id × this + trial


def robot_id(controller: str, trial: int) -> int:
    """The global robot index of a (controller, trial): its random streams (SPEC §2), from the controller's
    declared stream id (`ControllerSpec.stream`), not its place in CONTROLLERS."""
    return controller_spec(controller).stream * ROBOTS_PER_CONTROLLER + trial


def plan_batches(config: ExperimentConfig) -> list[list[tuple[str, int]]]:
    """Deals every (controller, trial) round-robin into batches: at least one per worker, each mixing
    controllers, none larger than max_batch, and a whole number of batches per worker where there are more batches
    than workers (180 robots, 2 workers: 4 × 45, not 3 × 60, whose third would run with one core idle).

    The deal runs controller by controller, so each batch gets a like share of every controller's trials, whatever
    the number of controllers: dealt trial by trial, 4 controllers into 2 batches would put both learners in one
    batch and both random coordinators (which cost less a step) in the other, and the run would wait on the first.
    """
    jobs = [(name, trial) for name in config.controllers for trial in range(config.trials)]
    levels = dict.fromkeys(controller_spec(name).level for name in config.controllers)
    # A batch runs one level (behaviours, or primitive actions: `trial.level_classes`): each level is dealt apart.
    batches = []
    for level in levels:
        mine = [job for job in jobs if controller_spec(job[0]).level == level]
        workers = min(config.n_workers, len(mine))
        n_batches = max(workers, math.ceil(len(mine) / config.max_batch))
        n_batches = min(len(mine), math.ceil(n_batches / workers) * workers)
        batches += [mine[i::n_batches] for i in range(n_batches)]
    return batches


def checkpoint_path(run: pathlib.Path, index: int) -> pathlib.Path:
    """Where batch `index` of a run keeps its latest checkpoint."""
    return run / "checkpoints" / f"{index:03d}.npz"


def recorded_batches(manifest: Mapping[str, Any]) -> list[list[tuple[str, int]]]:
    """The batches of a run as its manifest recorded them when it started: a resume on a machine with another
    number of CPUs (workers = 0: one per CPU) keeps the plan its checkpoints belong to."""
    if "batches" not in manifest:  # a run directory from before the plan was recorded
        return plan_batches(config_from_manifest(manifest))
    return [[(str(name), int(trial)) for name, trial in batch] for batch in manifest["batches"]]


def batch_arguments(manifest: Mapping[str, Any], index: int) -> dict[str, Any]:
    """`TrialBatch`'s arguments for batch `index` of a run, from its manifest alone (its resolved configs, never
    today's defaults): controllers, steps, period, seed, robots, trials and setup."""
    config = config_from_manifest(manifest)
    jobs = recorded_batches(manifest)[index]
    return {
        "controllers": [name for name, _ in jobs],
        "steps": config.steps,
        "period": config.period,
        "seed": config.seed,
        "robots": [robot_id(name, trial) for name, trial in jobs],
        "trials": [trial for _, trial in jobs],
        "setup": recorded_setup(manifest),
    }


def fresh_batch(manifest: Mapping[str, Any], index: int) -> TrialBatch:
    """Batch `index` of a run at its start, built from the manifest alone (`batch_arguments`)."""
    return TrialBatch(**batch_arguments(manifest, index))


def load_batch(run: pathlib.Path, manifest: Mapping[str, Any], index: int) -> TrialBatch:
    """Batch `index` where its checkpoint left it (at its start when it has none).

    Raises:
        RuntimeError: the checkpoint is unreadable, holds objects, fails its hash or does not fit the batch;
            the message names it and says how to rerun that batch.
    """
    batch = fresh_batch(manifest, index)
    path = checkpoint_path(run, index)
    if path.exists():
        try:
            checkpoint.restore(path, batch)
        except checkpoint.CheckpointError as error:
            raise RuntimeError(
                f"{error}; delete it to rerun that batch from its start (the other batches are kept)"
            ) from error
    return batch


def orphan_guard(pool_owner: int | None, what: str) -> Callable[[], None]:
    """A check that exits this process at once when it is a pool worker whose owner is gone (see `run_batch_job`).

    Args:
        pool_owner: the process id of the run that started the pool, or None (not a pool worker: never exits).
        what: the work it stops, for the message (`batch 3 of results/x`).
    """

    def stop_if_orphaned() -> None:
        # A worker whose pool owner was killed stops rather than run on and write checkpoints into a run that is
        # believed stopped, or that a --resume is already running again. Checked before every write, so no file is
        # written once the owner is gone, and every 1,000 steps, so the worker exits soon after. The owner's id
        # comes from the owner itself: a worker that takes its job only after the kill (still importing when
        # another worker's checkpoint was written) would find init as its parent.
        if pool_owner is not None and os.getppid() != pool_owner:
            print(f"{what}: the process that started it is gone; stopping", file=sys.stderr)
            os._exit(1)  # at once: a pool worker that raised would wait for work that never comes

    return stop_if_orphaned


def drive_batch(
    batch: TrialBatch,
    path: pathlib.Path,
    every: int,
    report: Callable[[int], None],
    stop_if_orphaned: Callable[[], None],
) -> None:
    """Runs a batch to its end, saving its checkpoint at `path` every `every` steps (and at its end).

    Args:
        batch: the batch, where its checkpoint left it.
        path: its checkpoint's path.
        every: steps between checkpoints (a multiple of its period).
        report: told the steps done (`TrialBatch.run`'s progress).
        stop_if_orphaned: called before each write (`orphan_guard`).
    """
    while not batch.done:
        batch.run(until=(batch.step // every + 1) * every, progress=report)
        stop_if_orphaned()
        checkpoint.save(batch, path)


def write_part(run: pathlib.Path, index: int, result: Any, controllers: list[str], trials: list[int]) -> None:
    """Writes a finished batch's parts/NNN.npz (networks) and then parts/NNN.csv (periods; it marks the batch done).

    Args:
        run: the run directory.
        index: the batch's index in its plan.
        result: its `trial.BatchResult` (its periods and networks).
        controllers, trials: each robot's controller and trial, in the batch's order.
    """
    part = run / "parts" / f"{index:03d}.csv"
    buffer = pathlib.Path(str(part) + ".tmp")
    result.periods.to_csv(buffer, index=False)
    results.write_networks(run / "parts" / f"{index:03d}.npz", result.weights, controllers, trials)
    os.replace(buffer, part)


def run_batch_job(run_dir: str, index: int, progress: Any = None, pool_owner: int | None = None) -> int:
    """Runs (or resumes) batch `index` of the run in `run_dir` to its end; returns the robot-steps done now.

    Called in a worker process (local backend) or as a Ray task. Writes checkpoints/NNN.npz at every
    `checkpoint_periods` periods and parts/NNN.csv + NNN.npz at the end.

    Args:
        run_dir: the run directory.
        index: the batch's index in the manifest's plan.
        progress: a queue (`put(robot_steps)`) told of the robot-steps done, every 1,000 steps.
        pool_owner: in a pool worker, the process id of the run that started the pool. The job exits, writing
            nothing more, as soon as this process's parent is no longer that run (it was killed).
    """
    import torch

    torch.set_num_threads(1)  # one core per worker: the networks are tiny
    run = pathlib.Path(run_dir)
    stop_if_orphaned = orphan_guard(pool_owner, f"batch {index} of {run}")
    stop_if_orphaned()
    manifest = json.loads((run / "manifest.json").read_text())
    config = config_from_manifest(manifest)
    n = len(recorded_batches(manifest)[index])
    if (run / "parts" / f"{index:03d}.csv").exists():
        return 0
    batch = load_batch(run, manifest, index)
    start = batch.step

    def report(steps: int) -> None:
        stop_if_orphaned()
        if progress is not None:
            progress.put(steps * n)

    drive_batch(batch, checkpoint_path(run, index), config.period * config.checkpoint_periods, report, stop_if_orphaned)
    result = batch.result()
    stop_if_orphaned()
    write_part(run, index, result, batch.controllers, batch.trials)
    return (batch.step - start) * n


def _manifest(config: ExperimentConfig, backend: str) -> dict:
    batches = plan_batches(config)
    return {
        "config": dataclasses.asdict(config),
        "resolved": resolved_configs(config.overrides, config.learner, config.world),
        "batches": [[[name, trial] for name, trial in batch] for batch in batches],
        "robots": {f"{name}/{trial}": robot_id(name, trial) for name, trial in sum(batches, [])},
        "backend": backend,
        "state": "running",
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "wall_seconds": 0.0,
        **results.provenance(),
    }


class _Progress:
    """robot-steps done, robot-steps/s and time left: a tqdm bar on a terminal, plain log lines otherwise."""

    def __init__(self, total: int, done: int = 0):
        from tqdm import tqdm

        self.total, self.done, self._last_line = total, done, 0.0
        # The rate is measured from the first report of work, not from this process's start: the workers' start-up
        # (importing torch and MuJoCo, compiling the model) made a first estimate of time left several times too long.
        self._first: tuple[float, int] | None = None  # (when, robot-steps done then)
        self.interactive = sys.stderr.isatty() and not os.environ.get("CI")
        self.bar = tqdm(total=total, initial=done, unit="robot-step", unit_scale=True) if self.interactive else None

    def add(self, steps: int) -> None:
        now = time.time()
        self.done += steps
        if self._first is None:  # the first report of work: the rate counts from here
            self._first = (now, self.done)
        since, before = self._first
        if self.bar is not None:
            self.bar.update(steps)
        elif (now - self._last_line > 30 and now - since > 10) or self.done >= self.total:
            self._last_line = now
            rate = (self.done - before) / max(now - since, 1e-9)
            left = (self.total - self.done) / rate if rate > 0 else float("inf")
            print(
                f"[experiment] {self.done:,}/{self.total:,} robot-steps, {rate:,.0f} robot-steps/s, {left:,.0f} s left",
                flush=True,
            )

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


Job = tuple[pathlib.Path, int]  # (run directory, batch index)


def _pool_batch_job(run_dir: str, index: int) -> int:
    """A batch as a pool job (`pool.Job`): its robot-steps go to the pool's owner as they are done, and it stops if
    that owner is gone (neither in a Ray task: its robot-steps are its result)."""
    return run_batch_job(run_dir, index, pool.worker_messages(), pool.worker_owner())


def open_run(
    config: ExperimentConfig,
    out: str | os.PathLike,
    *,
    resume: bool = False,
    force: bool = False,
    backend: str = "local",
    allow_code_change: bool = False,
) -> tuple[pathlib.Path, dict]:
    """Creates a run directory with its manifest, or reopens an unfinished one for `resume`; see `run_experiment`.

    Args:
        config: the experiment (ignored when resuming: the manifest's is used).
        out: the run directory.
        resume: reopen the unfinished run in `out` (its code and configs checked, `results.check_resumable`).
        force: replace an existing `out` (or, with resume, reopen a finished run).
        backend: recorded in a new manifest ("local" or "ray").
        allow_code_change: resume although the code or the resolved configs changed (listed in the manifest).

    Returns:
        The run directory and its manifest.
    """
    run = pathlib.Path(out)
    if resume:
        manifest = results.resume_manifest(run, force)
        config = config_from_manifest(manifest)
        results.check_resumable(
            run, manifest, resolved_configs(config.overrides, config.learner, config.world), allow_code_change
        )
        # A run directory committed to git and cloned has lost its empty directories.
        (run / "checkpoints").mkdir(exist_ok=True)
        (run / "parts").mkdir(exist_ok=True)
        return run, manifest
    results.fresh_out(run, force)
    (run / "checkpoints").mkdir(exist_ok=True)
    (run / "parts").mkdir(exist_ok=True)
    manifest = _manifest(config, backend)
    results.write_atomic(run / "manifest.json", json.dumps(manifest, indent=2).encode())
    return run, manifest


def pending_jobs(run: pathlib.Path, manifest: Mapping[str, Any]) -> tuple[list[Job], int, int]:
    """The batches of a run still to do, the robot-steps already done (finished batches and checkpoints) and the
    robot-steps of the whole run.

    Args:
        run: the run directory.
        manifest: its manifest (the plan of batches, the config).

    Returns:
        ([(run, batch index) of each unfinished batch], robot-steps done, robot-steps of the whole run).
    """
    config = config_from_manifest(manifest)
    batches = recorded_batches(manifest)
    pending = [i for i in range(len(batches)) if not (run / "parts" / f"{i:03d}.csv").exists()]
    done = sum(len(batches[i]) * config.steps for i in range(len(batches)) if i not in pending)
    for i in pending:
        if checkpoint_path(run, i).exists():
            done += load_batch(run, manifest, i).step * len(batches[i])
    total = sum(len(batch) for batch in batches) * config.steps
    return [(run, i) for i in pending], done, total


def run_jobs(
    jobs: list[Job | pool.Job],
    workers: int,
    progress: _Progress,
    backend: str = "local",
    address: str | None = None,
) -> None:
    """Runs batches of one or more runs in one pool: `workers` processes (local) or Ray tasks.

    Each run's manifest gets, in "wall_seconds", the wall time during which one of its batches was in a worker
    (with Ray: from the submission of its tasks), written every minute and when the pool stops, also by an error
    (`wallclock.WallClock`): a killed session loses at most a minute of it.

    Args:
        jobs: (run directory, batch index) pairs, in the order to start them, or pool jobs as they are (a sweep's
            packs, `packs.run_pack_job`).
        workers: worker processes (local backend).
        progress: told of the robot-steps done.
        backend: "local" or "ray".
        address: the Ray cluster's address (ray backend).
    """
    pool_jobs = [
        job if isinstance(job, pool.Job) else pool.Job(_pool_batch_job, (str(job[0]), job[1]), job[0]) for job in jobs
    ]
    workers = min(workers, max(len(jobs), 1))
    pool.run_pool(
        pool_jobs,
        workers,
        backend=backend,
        address=address,
        inline=backend == "local" and workers == 1,  # one worker: this process, no start-up of another interpreter
        on_message=progress.add,  # local workers tell their robot-steps as they go
        # A Ray task tells nothing as it goes: its robot-steps count when it ends.
        on_result=(lambda job, steps: progress.add(steps)) if backend == "ray" else None,
    )


def run_experiment(
    config: ExperimentConfig,
    out: str | os.PathLike,
    *,
    resume: bool = False,
    force: bool = False,
    backend: str = "local",
    address: str | None = None,
    on_start: Callable[[pathlib.Path], None] | None = None,
    allow_code_change: bool = False,
) -> pathlib.Path:
    """Runs (or resumes) an experiment into a run directory; returns its path.

    Args:
        config: the experiment (ignored when resuming: the manifest's is used).
        out: the run directory.
        resume: continue the unfinished run in `out`.
        force: replace an existing `out`.
        backend: "local" (worker processes) or "ray".
        address: the Ray cluster's address ("auto", "HOST:PORT"); None starts a local Ray.
        on_start: called with the run directory once its manifest is written (tests stop a run there).
        allow_code_change: resume even though the code (a content hash of khepera_emo/ and models/) or the
            configs the run's settings resolve to differ from the manifest's; the batches still use the
            manifest's recorded configs, and the manifest lists the differences under "resumed_with_changes".

    Raises:
        FileExistsError: `out` exists and neither resume nor force was given, or the run there is finished.
        FileNotFoundError: resume without a run in `out`.
        RuntimeError: a corrupt checkpoint (named), Ray requested but not installed, a resume whose code or
            configs changed (named) without allow_code_change.
    """
    check_backend(backend)
    run, manifest = open_run(
        config, out, resume=resume, force=force, backend=backend, allow_code_change=allow_code_change
    )
    if on_start is not None:
        on_start(run)
    jobs, done, total = pending_jobs(run, manifest)
    progress = _Progress(total, done)
    try:
        run_jobs(jobs, config_from_manifest(manifest).n_workers, progress, backend, address)
    finally:
        progress.close()
    finish_run(run)
    return run


def finish_run(run: pathlib.Path) -> None:
    """Joins the batches' parts into periods.csv and networks.npz, marks the run finished."""
    n_batches = len(recorded_batches(json.loads((run / "manifest.json").read_text())))
    parts = [pd.read_csv(run / "parts" / f"{i:03d}.csv") for i in range(n_batches)]
    periods = pd.concat(parts, ignore_index=True).sort_values(["controller", "trial", "period"], kind="stable")
    periods.to_csv(run / "periods.csv.tmp", index=False)
    os.replace(run / "periods.csv.tmp", run / "periods.csv")
    arrays = [np.load(run / "parts" / f"{i:03d}.npz", allow_pickle=False) for i in range(n_batches)]
    # Networks of one shape join as the run's networks; those of another level (action-level controllers' have
    # more inputs and choices) are written beside them, `networks-<shape>.npz`, in the same layout.
    shapes = dict.fromkeys(a["hidden"].shape[1:] for a in arrays)
    for k, shape in enumerate(shapes):
        group = [a for a in arrays if a["hidden"].shape[1:] == shape]
        joined = {key: np.concatenate([a[key] for a in group]) for key in ("hidden", "output", "controller", "trial")}
        name = "networks.npz" if k == 0 else f"networks-{shape[0]}x{shape[2]}.npz"
        results.write_networks(run / name, joined, joined["controller"], joined["trial"])
    shutil.rmtree(run / "checkpoints", ignore_errors=True)
    manifest = json.loads((run / "manifest.json").read_text())
    manifest["state"] = "finished"
    manifest["finished"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    results.write_atomic(run / "manifest.json", json.dumps(manifest, indent=2).encode())


def load_periods(run_dir: str | os.PathLike, more: Sequence[pd.DataFrame] = ()) -> pd.DataFrame:
    """The per-period statistics of a run: a finished run's (or a trial directory's) periods.csv, or for an
    unfinished run the periods closed so far (finished batches' parts and every checkpoint's tables).

    Args:
        run_dir: the run directory.
        more: an unfinished run's periods closed elsewhere: its batches' in a sweep's packs (`packs.packed_periods`).

    Raises:
        FileNotFoundError: neither periods.csv nor a run's manifest.json is there.
        RuntimeError: a corrupt checkpoint (named).
    """
    run = pathlib.Path(run_dir)
    path = run / "periods.csv"
    if path.exists():
        return pd.read_csv(path)
    if not (run / "manifest.json").exists():
        raise FileNotFoundError(f"{str(path)!r} does not exist: expected a run directory")
    manifest = json.loads((run / "manifest.json").read_text())
    tables = [pd.read_csv(part) for part in sorted((run / "parts").glob("*.csv"))]
    for saved in sorted((run / "checkpoints").glob("*.npz")):
        if not (run / "parts" / f"{saved.stem}.csv").exists():
            tables.append(load_batch(run, manifest, int(saved.stem)).result().periods)
    tables = [t for t in [*tables, *more] if len(t)]
    if not tables:
        raise FileNotFoundError(f"the run in {str(run)!r} has not closed a period yet")
    periods = pd.concat(tables, ignore_index=True)
    return periods.sort_values(["controller", "trial", "period"], kind="stable", ignore_index=True)
