"""Throughput of the world: the batched world against raw MuJoCo physics of the same model, and composer's door.

Every configuration runs for the same wall time (``BENCH_SECONDS``, default 3 s, after a short warm-up) and
reports robot-steps per second: control steps of 50 ms (5 physics substeps) times robots. The configurations
of one process count are set up together and timed interleaved, in turns of 0.25 s, so that a load coming and
going on a shared machine slows all of them alike and the ratios ("% of raw") hold; the "CPU % of wall" column
shows how much of a core each process got (well under 100: the machine was busy). With two processes, each
runs the same schedule independently (they start together at a barrier) and the throughputs add. Rows:

- ``mj_step``: one MjData, ``mujoco.mj_step(m, d, 5)`` per control step, wheel targets set from a scripted
  curve — raw physics, the reference of "% of raw" for the same number of processes;
- ``raw batch``: ``mujoco.batch.Batch(m, N).step(nstep=5)`` with the same scripted curve — the physics the
  batched world runs, the upper bound of the batched world ("% of raw batch");
- ``batched world``: ``BatchedWorld(N).step`` with a reactive (Braitenberg) policy computed from the last
  observation's proximity readings; dead robots are respawned;
- ``make_env``: ``make_env().step`` (dm_control composer, one robot) with the same policy.

A pyinstrument profile of the batched world (N = 150, one process) lists the top costs. Run::

    .venv/bin/python benchmarks/bench_world.py
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable

import mujoco
import mujoco.batch
import numpy as np
from common import (
    init_worker,
    interleaved_rates,
    print_tables,
    profile_step,
    set_thread_env,
    top_functions,
)

from khepera_emo.arena import model as model_lib
from khepera_emo.arena import world as world_lib
from khepera_emo.config import WorldConfig

SECONDS = float(os.environ.get("BENCH_SECONDS", "3.0"))
WARMUP = 0.5
SLICE = 0.25  # seconds per turn of interleaved configurations
PROFILE_SECONDS = 2.0
SIZES = (1, 30, 150)
PROCESSES = (1, 2)
AIM_PCT_OF_RAW = 70.0
AIM_STEPS_PER_S = 10_000.0


def braitenberg(proximity: np.ndarray) -> np.ndarray:
    """(N, 8) normalised IR readings → (N, 2) wheel commands: a forward curve that turns away from obstacles.

    Sensors 0–2 look left, 3–5 right (models/khepera.xml); an obstacle on one side slows the other side's
    wheel, one in front turns the robot right.
    """
    left = proximity[:, :3].max(axis=1)
    right = proximity[:, 3:6].max(axis=1)
    front = proximity[:, 2:4].max(axis=1)
    actions = np.empty((len(proximity), 2))
    actions[:, 0] = 1.0 - 2.0 * right + front
    actions[:, 1] = 0.8 - 2.0 * left - front
    return np.clip(actions, -1.0, 1.0, out=actions)


class _Curve:
    """Scripted wheel commands for raw physics: a curve driven forwards for 40 steps, then backwards along it.

    The robots stay on the open floor around their free start poses, as the world's robots mostly are (a curve that
    only drives forwards pins the planar robots against the walls, where every substep solves contacts, and makes
    raw physics slower than the pipeline's).
    """

    def __init__(self, n: int, wheel_speed: float):
        self.speeds = np.tile([1.0, 0.8], (n, 1)) * wheel_speed
        self.steps = 0

    def __call__(self) -> np.ndarray:
        self.steps += 1
        if self.steps % 40 == 0:
            self.speeds = -self.speeds
        return self.speeds


def _raw_model() -> tuple[mujoco.MjModel, model_lib.Layout, np.ndarray, float]:
    """The world's model, its layout, N = 150 free start poses (x, y, yaw) and the full wheel speed, m/s."""
    config = WorldConfig()
    m = model_lib.compile_mjcf(model_lib.build_world_mjcf(config.control_dt))
    layout = model_lib.read_layout(m, model_lib.substeps(m.opt.timestep, config.control_dt))
    rng = np.random.default_rng(0)
    low, high = layout.obstacle_center.min(axis=0), layout.obstacle_center.max(axis=0)
    poses = []
    while len(poses) < max(SIZES):
        xy = rng.uniform(low, high)
        if world_lib.obstacle_distance(layout, xy[None])[0] >= config.start_clearance:
            poses.append((*xy, rng.uniform(-np.pi, np.pi)))
    return m, layout, np.array(poses), config.v_max


def _qpos(layout: model_lib.Layout, qpos0: np.ndarray, poses: np.ndarray) -> np.ndarray:
    qpos = np.tile(qpos0, (len(poses), 1))
    model_lib.write_pose(qpos, layout, np.arange(len(poses)), poses)
    return qpos


def _setup_mj_step(n: int) -> Callable[[], None]:
    del n  # one robot
    m, layout, poses, wheel_speed = _raw_model()
    d = mujoco.MjData(m)
    d.qpos[:] = _qpos(layout, m.qpos0, poses[:1])[0]
    mujoco.mj_forward(m, d)
    curve, actuators, n_substeps = _Curve(1, wheel_speed), layout.actuators, layout.n_substeps
    ctrl = d.ctrl

    def step() -> None:
        ctrl[actuators] = curve()[0]
        mujoco.mj_step(m, d, n_substeps)

    return step


def _setup_raw_batch(n: int) -> Callable[[], None]:
    m, layout, poses, wheel_speed = _raw_model()
    batch = mujoco.batch.Batch(m, n, nthread=1)
    batch.bind("qpos")[:] = _qpos(layout, m.qpos0, poses[:n])
    batch.forward()
    ctrl = batch.bind("ctrl")
    curve, actuators, n_substeps = _Curve(n, wheel_speed), layout.actuators, layout.n_substeps

    def step() -> None:
        ctrl[:, actuators] = curve()
        batch.step(nstep=n_substeps)

    return step


def _setup_world(n: int) -> Callable[[], None]:
    world = world_lib.BatchedWorld(n, seed=0, nthread=1)
    world.reset()

    def step() -> None:
        obs = world.last
        if obs.dead.any():
            world.respawn(obs.dead)
            obs = world.last
        world.step(braitenberg(obs.proximity))

    return step


def _setup_env(n: int) -> Callable[[], None]:
    del n  # one robot
    from khepera_emo.task import make_env  # dm_control composer: imported only where it is timed

    env = make_env(seed=0)
    timestep = env.reset()

    def step() -> None:
        nonlocal timestep
        timestep = env.step(braitenberg(timestep.observation["khepera/proximity"][None])[0])
        if timestep.last():
            timestep = env.reset()

    return step


SETUPS = {
    "mj_step": _setup_mj_step,
    "raw batch": _setup_raw_batch,
    "batched world": _setup_world,
    "make_env": _setup_env,
}


def measure_group(configs: list[tuple[str, int]], seconds: float = SECONDS) -> list[tuple[float, float]]:
    """Robot-steps/s of several configurations in this process, measured interleaved (`common.interleaved_rates`).

    Returns:
        Per configuration: (robot-steps/s, CPU time of this process as % of wall time).
    """
    setups = [
        (SETUPS[benchmark](n), n if benchmark in ("raw batch", "batched world") else 1) for benchmark, n in configs
    ]
    return interleaved_rates(setups, seconds, SLICE, WARMUP)


def _measure_group_args(args: tuple[list[tuple[str, int]], float]) -> list[tuple[float, float]]:
    return measure_group(*args)


def _configurations(processes: int) -> list[tuple[str, int]]:
    configs = [("mj_step", 1)]
    configs += [("raw batch", n) for n in SIZES]
    configs += [("batched world", n) for n in SIZES]
    if processes == 1:
        configs.append(("make_env", 1))
    return configs


def throughput(seconds: float = SECONDS) -> list[dict]:
    """Robot-steps/s of every configuration, one and two processes, with the ratios to raw physics."""
    set_thread_env()
    results: dict[tuple[str, int, int], tuple[float, float]] = {}
    for processes in PROCESSES:
        configs = _configurations(processes)
        if processes == 1:
            measured = measure_group(configs, seconds)
        else:
            context = multiprocessing.get_context("spawn")
            barrier = context.Barrier(processes)
            with context.Pool(processes, initializer=init_worker, initargs=(barrier,)) as pool:
                # Each worker takes one task and blocks at the barrier, so they all run together.
                per_process = pool.map(_measure_group_args, [(configs, seconds)] * processes, chunksize=1)
            both = np.array(per_process)  # (processes, configs, 2): rates add, CPU shares average
            measured = list(zip(both[:, :, 0].sum(0).tolist(), both[:, :, 1].mean(0).tolist(), strict=True))
        for (benchmark, n), result in zip(configs, measured, strict=True):
            results[benchmark, n, processes] = result

    rows = []
    for (benchmark, n, processes), (rate, cpu) in results.items():
        raw = results["mj_step", 1, processes][0]
        row = {
            "benchmark": benchmark,
            "N": n,
            "processes": processes,
            "robot_steps_per_s": round(rate, 1),
            "pct_of_raw": round(100.0 * rate / raw, 1),
        }
        batch = results.get(("raw batch", n, processes))
        row["pct_of_batch"] = round(100.0 * rate / batch[0], 1) if benchmark == "batched world" else None
        row["cpu_pct"] = round(cpu, 1)
        rows.append(row)
    return rows


def profile(n: int = 150, seconds: float = PROFILE_SECONDS, top: int = 8) -> list[dict]:
    """The top functions by own time of the batched world with the scripted policy (one process)."""
    root, calls, _, _ = profile_step(_setup_world(n), seconds, WARMUP)
    return top_functions(
        root, top, f"profile: batched world, N = {n}, 1 process, {calls} steps (top {top} by own time)"
    )


def aims(rows: list[dict]) -> list[dict]:
    """The issue's aims, checked on the largest batch (N = 150): the share of raw physics is checked against
    both references, a loop of `mj_step` (the aim's) and the raw batch (the stricter: the same physics calls)."""
    world = {(r["N"], r["processes"]): r for r in rows if r["benchmark"] == "batched world"}
    n = max(SIZES)
    out = []
    for processes in PROCESSES:
        for key, reference in (("pct_of_raw", "raw mj_step"), ("pct_of_batch", "raw batch")):
            pct = world[n, processes][key]
            out.append(
                {
                    "aim": f"batched world, N = {n}, {processes} proc.: >= {AIM_PCT_OF_RAW:.0f} % of {reference}",
                    "measured": f"{pct:.1f} %",
                    "ok": pct >= AIM_PCT_OF_RAW,
                }
            )
    processes = max(PROCESSES)
    rate = world[n, processes]["robot_steps_per_s"]
    out.append(
        {
            "aim": f"batched world, N = {n}, {processes} proc.: well over {AIM_STEPS_PER_S:,.0f} robot-steps/s",
            "measured": f"{rate:,.0f}",
            "ok": rate > AIM_STEPS_PER_S,
        }
    )
    for row in out:
        row["table"] = "aims"
    return out


def run() -> list[dict]:
    """Throughput rows (``benchmark, N, processes, robot_steps_per_s, pct_of_raw[, pct_of_batch]``), then the
    profile rows and the aims (rows with a ``table`` key, printed as their own tables by run_all)."""
    rows = throughput()
    return rows + aims(rows) + profile()


if __name__ == "__main__":
    set_thread_env()
    print_tables(run())
