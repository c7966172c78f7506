"""Throughput of the full pipeline (emotional controller) against raw physics, and the `paper` preset's wall time.

The full pipeline is `trial.TrialBatch.run`: per control step, the coordinator's decision (emotion model, event
detector, the Q-networks of the robots that trigger), the behaviours, the batched world's step, the period
statistics and the respawn of dead robots. Timed on a batch of N = N_PAPER emotional robots, the largest batch
the `paper` preset plans with two workers (`experiment.plan_batches`, as the experiment plans it; at the time of
writing its 210 robots in 4 batches of 53 or 52, under the default max_batch of 75), and on N = 30 for reference
(one process). The trials are long (10,000,000 steps, periods of 50,000) so that no period closes while timing;
each batch first runs 200 steps.

Every configuration of one process count is set up in the same process and timed interleaved, in turns of
0.25 s, for ``BENCH_SECONDS`` (default 3 s) each, so that a load coming and going on a shared machine slows all
of them alike and the ratios hold. The raw physics rows are bench_world's (``bench_world.SETUPS``): ``mj_step``
(one MjData, `mujoco.mj_step` with 5 substeps per control step: the reference of "% of raw") and ``raw batch``
(`mujoco.batch.Batch` of the same N: the physics the pipeline runs, "% of raw batch"). With two processes,
each runs the same schedule on its own batch (its own robot ids); they start at a barrier and their
throughputs add. "CPU % of wall" is how much of a core each process got (well under 100: the machine was busy);
"robot-steps/CPU-s" is each process's throughput per CPU-second it got, added over the processes: what idle
cores would give (an estimate: it ignores the caches and memory bandwidth a busy machine shares). Then:

- the projected wall time of the `paper` preset: its robot-steps (every planned batch's robots × 3,000,000 steps,
  the randoms' costed as the emotional controller's) over the two-process throughput at that N (the preset's
  batches on two cores), and on idle cores;
- the issue's aims: the pipeline at >= 70 % of raw physics, >= 15,000 robot-steps/s on two cores, `paper` in
  under 9 hours;
- a profile of the pipeline (the paper's N, one process) with pyinstrument, a sampling profiler (1 ms samples, so
  no per-call overhead leans the shares towards small Python calls): the top functions by own time, and the
  stages of a control step, `BatchedWorld.step`, `WorldCore.observe` and `Coordinator.decide` by the time under
  them. The compiled kernels' time counts as their Python caller's own time. Its clock is wall time, so a busy
  machine stretches every entry alike. Run::

    .venv/bin/python benchmarks/bench_pipeline.py
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
from collections.abc import Callable

import numpy as np
from bench_world import SETUPS as RAW_SETUPS  # the raw physics of bench_world, the same model
from common import (
    init_worker,
    interleaved_rates,
    print_tables,
    profile_step,
    set_thread_env,
    stages,
    top_functions,
)

from khepera_emo.runs.experiment import plan_batches
from khepera_emo.runs.experiment_config import PRESETS
from khepera_emo.runs.trial import TrialBatch

SECONDS = float(os.environ.get("BENCH_SECONDS", "3.0"))
WARMUP = 0.5  # seconds of untimed calls per configuration, after the warm-up steps
SLICE = 0.25  # seconds per turn of interleaved configurations
PROFILE_SECONDS = 3.0
WARMUP_STEPS = 200
CHUNK = 10  # control steps per timed call of the pipeline
TRIAL_STEPS = 10_000_000
PERIOD = 50_000
SEED = 1
CONTROLLER = "emotional"
N_REFERENCE = 30
PROCESSES = (1, 2)
ROBOTS_PER_PROCESS = 1_000  # process p's robots are p × this + 0 … N − 1
AIM_PCT_OF_RAW = 70.0
AIM_STEPS_PER_S = 15_000.0
AIM_PAPER_HOURS = 9.0


def paper_batches(workers: int = max(PROCESSES)) -> list[list[tuple[str, int]]]:
    """The `paper` preset's batches on `workers` workers, planned as the experiment plans them."""
    return plan_batches(dataclasses.replace(PRESETS["paper"], workers=workers))


N_PAPER = max(len(batch) for batch in paper_batches())  # the paper preset's largest batch with two workers


def _setup_pipeline(n: int, process: int = 0) -> Callable[[], None]:
    import torch  # the networks are tiny: one thread, as in the experiment's workers

    torch.set_num_threads(1)
    first = process * ROBOTS_PER_PROCESS
    batch = TrialBatch([CONTROLLER] * n, TRIAL_STEPS, PERIOD, SEED, robots=range(first, first + n))
    batch.run(until=WARMUP_STEPS)

    def step() -> None:
        batch.run(until=batch.step + CHUNK)

    return step


def _setup(benchmark: str, n: int, process: int) -> tuple[Callable[[], None], int]:
    """The step of one configuration and the robot-steps one call of it does."""
    if benchmark == "pipeline":
        return _setup_pipeline(n, process), n * CHUNK
    return RAW_SETUPS[benchmark](n), 1 if benchmark == "mj_step" else n


def measure_group(
    configs: list[tuple[str, int]], seconds: float = SECONDS, process: int = 0
) -> list[tuple[float, float]]:
    """Robot-steps/s of several configurations in this process, measured interleaved (`common.interleaved_rates`).

    Returns:
        Per configuration: (robot-steps/s, CPU time of this process as % of wall time).
    """
    return interleaved_rates([_setup(benchmark, n, process) for benchmark, n in configs], seconds, SLICE, WARMUP)


def _measure_group_args(args: tuple[list[tuple[str, int]], float, int]) -> list[tuple[float, float]]:
    return measure_group(*args)


def _configurations(processes: int) -> list[tuple[str, int]]:
    sizes = (N_REFERENCE, N_PAPER) if processes == 1 else (N_PAPER,)
    configs = [("mj_step", 1)]
    configs += [("raw batch", n) for n in sizes]
    configs += [("pipeline", n) for n in sizes]
    return configs


def throughput(seconds: float = SECONDS) -> list[dict]:
    """Robot-steps/s of the pipeline and of raw physics, one and two processes, with the ratios."""
    set_thread_env()
    results: dict[tuple[str, int, int], tuple[float, float, float]] = {}
    for processes in PROCESSES:
        configs = _configurations(processes)
        if processes == 1:
            per_process = [measure_group(configs, seconds)]
        else:
            context = multiprocessing.get_context("spawn")
            barrier = context.Barrier(processes)
            with context.Pool(processes, initializer=init_worker, initargs=(barrier,)) as pool:
                # Each worker takes one task and blocks at the barrier, so they all run together.
                tasks = [(configs, seconds, p) for p in range(processes)]
                per_process = pool.map(_measure_group_args, tasks, chunksize=1)
        both = np.array(per_process)  # (processes, configs, 2): rates add, CPU shares average
        rate, cpu = both[:, :, 0], both[:, :, 1]
        per_core = (rate * 100.0 / cpu).sum(0)  # each process's rate per CPU-second of it, added
        for i, (benchmark, n) in enumerate(configs):
            results[benchmark, n, processes] = (float(rate[:, i].sum()), float(cpu[:, i].mean()), float(per_core[i]))

    rows = []
    for (benchmark, n, processes), (rate, cpu, per_core) in results.items():
        raw = results["mj_step", 1, processes][0]
        batch = results.get(("raw batch", n, processes))
        rows.append(
            {
                "benchmark": "full pipeline" if benchmark == "pipeline" else benchmark,
                "N": n,
                "processes": processes,
                "robot_steps_per_s": round(rate, 1),
                "pct_of_raw": round(100.0 * rate / raw, 1),
                "pct_of_batch": round(100.0 * rate / batch[0], 1) if benchmark == "pipeline" else None,
                "cpu_pct": round(cpu, 1),
                "robot-steps/CPU-s": round(per_core, 1),
            }
        )
    return rows


def _pick(rows: list[dict], benchmark: str, n: int, processes: int) -> dict:
    return next(r for r in rows if r["benchmark"] == benchmark and r["N"] == n and r["processes"] == processes)


def paper_robot_steps() -> int:
    """The robot-steps of the `paper` preset: every robot of its planned batches, for its steps."""
    return sum(len(batch) for batch in paper_batches()) * PRESETS["paper"].steps


def projection(rows: list[dict]) -> list[dict]:
    """The `paper` preset's projected wall time from the two-process throughputs (N = N_PAPER per process)."""
    robot_steps = paper_robot_steps()
    processes = max(PROCESSES)
    out = []
    for benchmark in ("full pipeline", "raw batch"):
        row = _pick(rows, benchmark, N_PAPER, processes)
        rate, per_core = row["robot_steps_per_s"], row["robot-steps/CPU-s"]
        out.append(
            {
                "table": "projection: paper preset",
                "from": f"{benchmark}, N = {N_PAPER}, {processes} proc.",
                "robot-steps": f"{robot_steps:.3g}",
                "robot_steps_per_s": rate,
                "hours": round(robot_steps / rate / 3600.0, 2),
                "robot-steps/CPU-s": per_core,
                "hours on idle cores": round(robot_steps / per_core / 3600.0, 2),
            }
        )
    return out


def aims(rows: list[dict]) -> list[dict]:
    """The issue's aims, on the paper's batch (N = N_PAPER): the share of raw physics against both references (a
    loop of `mj_step`, the aim's, and the raw batch of the same N, the stricter), the two-core throughput and
    the `paper` preset's projected wall time."""
    out = []
    for processes in PROCESSES:
        row = _pick(rows, "full pipeline", N_PAPER, processes)
        for key, reference in (("pct_of_raw", "raw mj_step"), ("pct_of_batch", f"raw batch N = {N_PAPER}")):
            out.append(
                {
                    "aim": f"full pipeline, N = {N_PAPER}, {processes} proc.: >= {AIM_PCT_OF_RAW:.0f} % of {reference}",
                    "measured": f"{row[key]:.1f} %",
                    "ok": row[key] >= AIM_PCT_OF_RAW,
                }
            )
    processes = max(PROCESSES)
    rate = _pick(rows, "full pipeline", N_PAPER, processes)["robot_steps_per_s"]
    hours = paper_robot_steps() / rate / 3600.0
    out.append(
        {
            "aim": f"full pipeline, N = {N_PAPER}, {processes} proc.: >= {AIM_STEPS_PER_S:,.0f} robot-steps/s",
            "measured": f"{rate:,.0f}",
            "ok": rate >= AIM_STEPS_PER_S,
        }
    )
    out.append(
        {
            "aim": f"paper preset on {processes} cores: < {AIM_PAPER_HOURS:.0f} h",
            "measured": f"{hours:.1f} h",
            "ok": hours < AIM_PAPER_HOURS,
        }
    )
    for row in out:
        row["table"] = "aims"
    return out


def profile(n: int = N_PAPER, seconds: float = PROFILE_SECONDS, top: int = 10) -> list[dict]:
    """The top functions by own time of the full pipeline (one process, pyinstrument), and its stages."""
    set_thread_env()
    root, calls, wall, cpu = profile_step(_setup_pipeline(n), seconds, WARMUP)
    steps = calls * CHUNK
    title = (
        f"profile: full pipeline, N = {n}, 1 process, pyinstrument, {steps:,} steps in {root.time:.1f} s "
        f"(CPU {100.0 * cpu / wall:.0f} % of wall)"
    )
    rows = top_functions(root, top, f"{title} (top {top} by own time)", steps=steps)
    stage_title = "profile: stages of one step (same profile, time under each caller, >= 1 %)"
    parents = (
        ("trial.py", "control_step", "control step"),
        ("world.py", "step", "world step"),
        ("world.py", "observe", "observe"),
        ("controller.py", "decide", "decide"),
    )
    for file, name, label in parents:
        rows += stages(root, file, name, label, stage_title)
    return rows


def run() -> list[dict]:
    """Throughput rows (``benchmark, N, processes, robot_steps_per_s, pct_of_raw[, pct_of_batch], cpu_pct``),
    then the projection, the aims and the profile (rows with a ``table`` key, their own tables in run_all)."""
    rows = throughput()
    return rows + projection(rows) + aims(rows) + profile()


if __name__ == "__main__":
    set_thread_env()
    print_tables(run())
