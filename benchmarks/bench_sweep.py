"""A sweep's batches at the commit before issue 50 and today's, side by side in one run (issue 50, item 5).

The sweep: 16 world settings (`world.c_motor` at 16 values in its free range), each with 2 emotional and 2 random
robots, as `khepera-emo sweep` runs them. At the commit before issue 50 the robots of one setting formed one batch (a
sweep file's `workers = 1`), so each step ran 16 batches of 4 robots; today the sweep packs its settings' batches
(`runs.packs`): 2 batches (one per worker) of 32 robots of 8 settings each, planned and built here from a real sweep
directory. Each worker builds its sweep's batches (trials of 10,000,000 steps, so that no period closes while timing;
200 warm-up steps) and a turn steps each batch by `CHUNK` steps in turn (a batch's rate does not depend on whether
the pool runs it alone or in turns); the parent gives the two workers turns of 0.25 s, one at a time, for
``BENCH_SECONDS`` (default 3 s) each (`common.turns_across_commits`). Today's worker also times one batch of the
same 64 robots in one setting, the bound of what packing can gain; and both time the full pipeline in one setting (75
emotional robots, the experiment's batch). Issue 50's aims: today's sweep ≥ 2× the commit's, its pipeline no slower.
Run::

    .venv/bin/python benchmarks/bench_sweep.py
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import sys

from common import print_tables, serve_turns, set_thread_env, turns_across_commits

BASELINE_COMMIT = "7731575"  # main before the first commit of issue 50
SECONDS = float(os.environ.get("BENCH_SECONDS", "3.0"))
SLICE = 0.25
SETTINGS = 16
ROBOTS = ("emotional", "emotional", "random", "random")  # one setting's robots: 2 + 2 trials
C_MOTOR = (1e-4, 4e-4)  # m/s⁻¹ per step: the range the settings spread over (worlds.FREE_CONSTANTS' c_motor)
WARMUP_STEPS = 200
CHUNK = 5  # control steps per batch in a turn
WORKERS = 2  # the sweep's pool: its packs (at least one per worker)
PIPELINE_N = 75  # the full pipeline's batch in one setting (bench_versus's N)
REPO = pathlib.Path(__file__).resolve().parent.parent


def _sweep_text(values: list[float]) -> str:
    """The sweep file of the 16 settings at the bench's scale (trials of 10,000,000 steps, `WORKERS` workers): the
    baseline (c_motor's default, the first value) and c_motor at each other value."""
    controllers = ", ".join(f'"{name}"' for name in dict.fromkeys(ROBOTS))
    lines = [
        "[experiment]",
        'preset = "tiny"',
        f"controllers = [{controllers}]",
        f"trials = {ROBOTS.count(ROBOTS[0])}",
        "steps = 10000000",
        "period = 50000",
        "seed = 1",
        f"workers = {WORKERS}",
        "[vary]",
        '"world.c_motor" = [' + ", ".join(repr(value) for value in values[1:]) + "]",
    ]
    return "\n".join(lines) + "\n"


def _setting_batches(root: str) -> list:
    """The sweep's batches with the code imported from `root`: today's as the sweep packs them (`packs.plan_packs` and
    `packs.pack_batch` on the sweep's run directories, set up in a temporary folder), the commit's one batch per setting
    (the configs as keywords)."""
    import inspect

    from khepera_emo.runs.trial import TrialBatch

    values = _values()
    # Told apart by TrialBatch's signature: an editable install may lend today's modules to an older tree.
    if "setup" in inspect.signature(TrialBatch).parameters:
        return _packed_batches(values)
    from khepera_emo.runs.overrides import section_configs  # before the Setup: the four configs as keywords

    def batch(c_motor: float) -> TrialBatch:
        configs = section_configs((("world.c_motor", c_motor),))
        keywords = {f"{name}_config": config for name, config in configs.items()}
        return TrialBatch(list(ROBOTS), 10_000_000, 50_000, 1, **keywords)

    return [batch(value) for value in values]


class _SetUpError(Exception):
    """Stops a sweep once its run directories are set up."""


def _stop(out) -> None:
    raise _SetUpError


def _packed_plan(values: list[float]) -> tuple[pathlib.Path, list]:
    """Today's sweep of the 16 settings, set up in a temporary folder (its run directories, no step run), and its packs
    as `khepera-emo sweep` plans them (`packs.plan_packs`): the sweep directory and each pack's members."""
    import tempfile

    from khepera_emo.runs import packs
    from khepera_emo.runs import sweep as sweep_lib

    out = pathlib.Path(tempfile.mkdtemp()) / "sweep"
    sweep = sweep_lib.parse_sweep(_sweep_text(values))
    with contextlib.suppress(_SetUpError):
        sweep_lib.run_sweep(sweep, out, on_start=_stop)
    return out, packs.plan_packs(out, sweep_lib.setting_dirs(sweep), WORKERS, sweep.experiment.max_batch)


def _packed_batches(values: list[float]) -> list:
    """Today's sweep's batches: its packs (`_packed_plan`), each one `TrialBatch` of mixed settings."""
    from khepera_emo.runs import packs

    out, planned = _packed_plan(values)
    return [packs.pack_batch(out, members)[0] for members in planned]


def _values() -> list[float]:
    """The 16 values of c_motor, evenly spread over `C_MOTOR`."""
    return [C_MOTOR[0] + (C_MOTOR[1] - C_MOTOR[0]) * k / (SETTINGS - 1) for k in range(SETTINGS)]


def _todays_batches_label() -> str:
    """How today's sweep batches the robots, as its plan says: "2 packs of 32"."""
    from khepera_emo.runs import packs

    out, planned = _packed_plan(_values())
    sizes = sorted({packs.pack_robots(out, members) for members in planned})
    return f"{len(planned)} packs of {'/'.join(str(size) for size in sizes)}"


def _worker(root: str, connection) -> None:
    """Imports `khepera_emo` from `root`, builds the sweep's batches (today's: one full batch too), serves turns."""
    sys.path.insert(0, root)
    os.environ["MUJOCO_GL"] = "disable"
    import torch

    torch.set_num_threads(1)
    from khepera_emo.runs.trial import TrialBatch

    batches = _setting_batches(root)
    for batch in batches:
        batch.run(until=WARMUP_STEPS)

    def sweep_turn() -> None:
        for batch in batches:
            batch.run(until=batch.step + CHUNK)

    steps = {"sweep": (sweep_turn, SETTINGS * len(ROBOTS) * CHUNK)}
    # The full pipeline in one setting (the experiment's batches): issue 50 must leave it no slower.
    pipeline = TrialBatch(["emotional"] * PIPELINE_N, 10_000_000, 50_000, 1)
    pipeline.run(until=WARMUP_STEPS)
    steps["pipeline"] = (lambda: pipeline.run(until=pipeline.step + CHUNK), PIPELINE_N * CHUNK)
    if root == str(REPO):
        full = TrialBatch(list(ROBOTS) * SETTINGS, 10_000_000, 50_000, 1)
        full.run(until=WARMUP_STEPS)
        steps["one batch"] = (lambda: full.run(until=full.step + CHUNK), SETTINGS * len(ROBOTS) * CHUNK)
    serve_turns(steps, connection)


def run() -> list[dict]:
    """Interleaved robot-steps/s of the sweep and of the pipeline at the commit before issue 50 and today, and of one
    full batch."""
    jobs = [("commit", "sweep"), ("today", "sweep"), ("today", "one batch")]
    jobs += [("commit", "pipeline"), ("today", "pipeline")]
    measured = turns_across_commits(BASELINE_COMMIT, _worker, jobs, SECONDS, SLICE)
    (old, old_cpu), (new, new_cpu), (full, full_cpu), (old_pipe, old_pipe_cpu), (pipe, pipe_cpu) = (
        measured[job] for job in jobs
    )
    robots = SETTINGS * len(ROBOTS)
    rows = [
        {
            "code": f"{BASELINE_COMMIT}: {SETTINGS} batches of {len(ROBOTS)}",
            "robots": robots,
            "robot-steps/s": round(old),
            "CPU % of wall": round(old_cpu),
        },
        {
            "code": f"today: {_todays_batches_label()} (mixed settings)",
            "robots": robots,
            "robot-steps/s": round(new),
            "CPU % of wall": round(new_cpu),
        },
        {
            "code": f"today: one batch of {robots}, one setting",
            "robots": robots,
            "robot-steps/s": round(full),
            "CPU % of wall": round(full_cpu),
        },
        {
            "code": f"{BASELINE_COMMIT}: the pipeline, one setting",
            "robots": PIPELINE_N,
            "robot-steps/s": round(old_pipe),
            "CPU % of wall": round(old_pipe_cpu),
        },
        {
            "code": "today: the pipeline, one setting",
            "robots": PIPELINE_N,
            "robot-steps/s": round(pipe),
            "CPU % of wall": round(pipe_cpu),
        },
    ]
    rows += [
        {"table": "ratios", "measure": f"today's sweep / {BASELINE_COMMIT}'s (aim ≥ 2)", "value": round(new / old, 2)},
        {
            "table": "ratios",
            "measure": f"today's pipeline / {BASELINE_COMMIT}'s, one setting (aim ≥ 1)",
            "value": round(pipe / old_pipe, 2),
        },
        {
            "table": "ratios",
            "measure": "one batch of one setting / today's sweep (what packing leaves)",
            "value": round(full / new, 2),
        },
    ]
    return rows


if __name__ == "__main__":
    set_thread_env()
    print_tables(run())
