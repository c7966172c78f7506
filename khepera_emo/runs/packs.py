"""A sweep's packs: the batches of several settings' runs, stepped as one batch of mixed settings (issue 50).

A sweep's settings are experiments of a few robots each. Stepped apart, a batch of 4 robots pays a step's fixed cost
(Python, the physics call, the kernels' calls) for 4 robot-steps; a pack of every setting's batches pays it once for
all of them. A pack joins the batches that may share a batch (`pack_key`: one controller config, one level of
controllers, the same steps, period, seed and checkpoint interval, and the same `config.BATCH_FIELDS`) into batches of
at most `max_batch` robots, at least one per worker. Each robot's trial is bit for bit what it is in its own setting's
batch (`run_setup.RobotSetups`; tests/test_mixed_batches.py, tests/test_sweep.py), so a packed sweep's settings hold
the results an unpacked sweep's hold.

In the sweep directory:
    sweep.json      "packs": each pack's members, [setting directory, batch index], recorded when they are planned
    packs/NNN.npz   each pack's latest checkpoint, arrays and JSON only (`checkpoint`; removed when the sweep ends)
When a pack ends, each member's periods and networks go into its own run directory's parts/, as that batch's; each run
directory is then finished as an experiment's is (`experiment.finish_run`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from khepera_emo.compared_controllers import controller_spec
from khepera_emo.config import BATCH_FIELDS
from khepera_emo.runs import checkpoint
from khepera_emo.runs.experiment import (
    batch_arguments,
    drive_batch,
    orphan_guard,
    recorded_batches,
    write_part,
)
from khepera_emo.runs.experiment_config import config_from_manifest
from khepera_emo.runs.trial import BatchResult, TrialBatch

PACKS_DIR = "packs"
Member = tuple[str, int]  # (a setting's run directory, relative to the sweep directory; a batch index in its plan)


def pack_key(manifest: Mapping[str, Any], index: int) -> str:
    """What batch `index` of a run must share with the batches of its pack, as one string: the learner's config, the
    level of its controllers, its steps, period, seed and checkpoint interval, and its setup's `config.BATCH_FIELDS`."""
    arguments = batch_arguments(manifest, index)
    setup = arguments["setup"]
    levels = sorted({controller_spec(name).level for name in arguments["controllers"]})
    shared = {
        section: {name: getattr(getattr(setup, section), name) for name in BATCH_FIELDS[type(getattr(setup, section))]}
        for section in ("world", "emotion", "behaviour")
    }
    key = {
        "controller": dataclasses.asdict(setup.controller),
        "levels": levels,
        "steps": arguments["steps"],
        "period": arguments["period"],
        "seed": arguments["seed"],
        "checkpoint_periods": config_from_manifest(manifest).checkpoint_periods,
        "shared": shared,
    }
    return json.dumps(key, sort_keys=True, default=list)


def _manifest(out: pathlib.Path, directory: str) -> dict:
    return json.loads((out / directory / "manifest.json").read_text())


def plan_packs(out: pathlib.Path, directories: Sequence[str], workers: int, max_batch: int) -> list[list[Member]]:
    """Deals every batch of the runs in `directories` into packs: batches of one `pack_key` only, at least one pack
    per worker (where there are enough batches), none over `max_batch` robots where batches can be kept apart, and a
    whole number of packs per worker where there are more packs than workers.

    Batches are dealt largest first, each to the pack with the fewest robots so far; within a pack, members keep the
    sweep's order of settings.

    Args:
        out: the sweep directory.
        directories: the settings' run directories (relative to `out`), each with its manifest.
        workers: the pool's workers.
        max_batch: the most robots in a pack (the experiment's `max_batch`).
    """
    groups: dict[str, list[tuple[Member, int]]] = {}
    for directory in directories:
        manifest = _manifest(out, directory)
        for index, batch in enumerate(recorded_batches(manifest)):
            groups.setdefault(pack_key(manifest, index), []).append(((directory, index), len(batch)))
    packs: list[list[Member]] = []
    for members in groups.values():
        robots = sum(size for _, size in members)
        n_packs = max(min(workers, len(members)), math.ceil(robots / max_batch))
        n_packs = min(len(members), math.ceil(n_packs / workers) * workers)
        order = {member: k for k, (member, _) in enumerate(members)}
        bins: list[list[tuple[Member, int]]] = [[] for _ in range(n_packs)]
        for member, size in sorted(members, key=lambda item: -item[1]):  # stable: ties keep the sweep's order
            min(bins, key=lambda b: sum(s for _, s in b)).append((member, size))
        packs += [sorted((m for m, _ in b), key=order.__getitem__) for b in bins]
    return packs


def pack_path(out: pathlib.Path, index: int) -> pathlib.Path:
    """Where pack `index` of a sweep keeps its latest checkpoint."""
    return out / PACKS_DIR / f"{index:03d}.npz"


def _part_done(out: pathlib.Path, member: Member) -> bool:
    directory, index = member
    return (out / directory / "parts" / f"{index:03d}.csv").exists()


def pack_batch(out: pathlib.Path, members: Sequence[Member]) -> tuple[TrialBatch, list[slice]]:
    """A pack at its start: one `TrialBatch` of its members' robots, in order, each with its own run's setup, and
    each member's rows in it.

    Raises:
        ValueError: members that cannot share a batch (they were not planned by `plan_packs`).
    """
    return joined_batch([batch_arguments(_manifest(out, directory), index) for directory, index in members])


def joined_batch(arguments: Sequence[Mapping[str, Any]]) -> tuple[TrialBatch, list[slice]]:
    """One `TrialBatch` of several batches' robots, in order, each robot with its own batch's setup, and each batch's
    rows in it: a sweep's pack (`pack_batch`) and a fit's (`fit.evaluate_pack`).

    Args:
        arguments: each batch's `TrialBatch` arguments (`experiment.batch_arguments`): controllers, steps, period,
            seed, robots, trials and one setup.

    Raises:
        ValueError: batches of different steps, periods or seeds, or that cannot share a batch (`RobotSetups`).
    """
    first = arguments[0]
    for name in ("steps", "period", "seed"):
        values = sorted({a[name] for a in arguments})
        if len(values) > 1:
            raise ValueError(f"a pack of batches with {name} {values}: expected one value")
    joined: dict[str, list] = {"controllers": [], "robots": [], "trials": [], "setup": []}
    rows = []
    for a in arguments:
        start = len(joined["controllers"])
        rows.append(slice(start, start + len(a["controllers"])))
        for name in ("controllers", "robots", "trials"):
            joined[name] += a[name]
        joined["setup"] += [a["setup"]] * len(a["controllers"])
    batch = TrialBatch(steps=first["steps"], period=first["period"], seed=first["seed"], **joined)
    return batch, rows


def member_result(result: BatchResult, n: int, rows: slice) -> BatchResult:
    """The part of a pack's result that belongs to one member (`rows` of its n robots): its periods, in the order a
    batch of its own writes them, and its networks."""
    position = np.tile(np.arange(n), len(result.periods) // n)
    mine = (position >= rows.start) & (position < rows.stop)
    periods = result.periods[mine].reset_index(drop=True)
    return BatchResult(periods=periods, weights={key: value[rows] for key, value in result.weights.items()})


def load_pack(out: pathlib.Path, members: Sequence[Member], index: int) -> tuple[TrialBatch, list[slice]]:
    """Pack `index` where its checkpoint left it (at its start when it has none), and each member's rows.

    Raises:
        RuntimeError: the checkpoint is unreadable, fails its hash or does not fit the pack (named).
    """
    batch, rows = pack_batch(out, members)
    path = pack_path(out, index)
    if path.exists():
        try:
            checkpoint.restore(path, batch)
        except checkpoint.CheckpointError as error:
            raise RuntimeError(f"{error}; delete it to rerun that pack from its start") from error
    return batch, rows


def recorded_packs(out: pathlib.Path) -> list[list[Member]]:
    """The packs a sweep's sweep.json recorded."""
    manifest = json.loads((out / "sweep.json").read_text())
    return [[(str(directory), int(index)) for directory, index in pack] for pack in manifest["packs"]]


def run_pack_job(sweep_dir: str, index: int, progress: Any = None, pool_owner: int | None = None) -> int:
    """Runs (or resumes) pack `index` of a sweep to its end; returns the robot-steps done now.

    Writes packs/NNN.npz every `checkpoint_periods` periods and, at the end, each member's parts in its run
    directory (a member whose parts are there already is left as it is).

    Args:
        sweep_dir: the sweep directory.
        index: the pack's index in sweep.json's "packs".
        progress: a queue (`put(robot_steps)`) told of the robot-steps done, every 1,000 steps.
        pool_owner: as `experiment.run_batch_job`'s: the job exits, writing nothing more, once its owner is gone.
    """
    import torch

    torch.set_num_threads(1)  # one core per worker: the networks are tiny
    out = pathlib.Path(sweep_dir)
    stop_if_orphaned = orphan_guard(pool_owner, f"pack {index} of {out}")
    stop_if_orphaned()
    members = recorded_packs(out)[index]
    if all(_part_done(out, member) for member in members):
        return 0
    batch, rows = load_pack(out, members, index)
    n, start = len(batch.controllers), batch.step

    def report(steps: int) -> None:
        stop_if_orphaned()
        if progress is not None:
            progress.put(steps * n)

    every = batch.period * config_from_manifest(_manifest(out, members[0][0])).checkpoint_periods
    pack_path(out, index).parent.mkdir(exist_ok=True)
    drive_batch(batch, pack_path(out, index), every, report, stop_if_orphaned)
    result = batch.result()
    for (directory, batch_index), mine in zip(members, rows, strict=True):
        if not _part_done(out, (directory, batch_index)):
            stop_if_orphaned()
            part = member_result(result, n, mine)
            write_part(out / directory, batch_index, part, batch.controllers[mine], batch.trials[mine])
    return (batch.step - start) * n


def pack_robots(out: pathlib.Path, members: Sequence[Member]) -> int:
    """The robots of a pack (its members' batches' robots)."""
    return sum(len(recorded_batches(_manifest(out, directory))[index]) for directory, index in members)


def pending_packs(out: pathlib.Path, packs: Sequence[Sequence[Member]]) -> tuple[list[int], int, int]:
    """The packs still to do, the robot-steps done (finished packs and checkpoints) and those of every pack.

    Returns:
        ([index of each unfinished pack], robot-steps done, robot-steps of all packs).
    """
    pending, done, total = [], 0, 0
    for index, members in enumerate(packs):
        steps = config_from_manifest(_manifest(out, members[0][0])).steps
        robots = pack_robots(out, members)
        total += robots * steps
        if all(_part_done(out, member) for member in members):
            done += robots * steps
            continue
        pending.append(index)
        if pack_path(out, index).exists():
            done += load_pack(out, members, index)[0].step * robots
    return pending, done, total


def packed_periods(out: pathlib.Path) -> dict[str, list]:
    """The periods closed so far in a sweep's unfinished packs (their checkpoints), per member's run directory: what
    `experiment.load_periods` adds for an unfinished setting of a packed sweep. Each pack is loaded once.

    Returns:
        {setting's run directory (relative to `out`): [the periods of each of its batches in a pack, so far]}; empty
        for a sweep without packs.
    """
    out = pathlib.Path(out)
    if "packs" not in json.loads((out / "sweep.json").read_text()):
        return {}
    found: dict[str, list] = {}
    for index, members in enumerate(recorded_packs(out)):
        waiting = [k for k, member in enumerate(members) if not _part_done(out, member)]
        if not waiting or not pack_path(out, index).exists():
            continue
        batch, rows = load_pack(out, members, index)
        result = batch.result()
        for k in waiting:
            found.setdefault(members[k][0], []).append(member_result(result, len(batch.controllers), rows[k]).periods)
    return found
