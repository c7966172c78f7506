"""The default learner's pipeline (linear-replay) against the paper-literal learner's, and what replay costs.

Both pipelines are `trial.TrialBatch.run` on a batch of N emotional robots with the same seeds, differing only in the
learner (`config.LEARNERS`), set up in one process and timed interleaved in turns of 0.25 s (`common.
interleaved_rates`), so that a load coming and going slows both alike and their ratio holds. N = 75 is the `paper`
preset's batch at the default max_batch; N = 105 is the batch of results/paper-v2/ (210 trials on two workers).

Then the share of a step that replay takes: a pyinstrument profile of the default learner's pipeline (N = 75, one
process), the time under `QNetworks._replay` (storing the transition, drawing 4 stored ones and their updates) and
under `QNetworks.trigger` as a whole, as % of the pipeline's time. Run::

    .venv/bin/python benchmarks/bench_learners.py
"""

from __future__ import annotations

import os
from collections.abc import Callable

from common import interleaved_rates, print_tables, profile_step, set_thread_env

from khepera_emo.config import DEFAULT_LEARNER, LITERAL_LEARNER
from khepera_emo.run_setup import Setup
from khepera_emo.runs.experiment_config import PRESETS
from khepera_emo.runs.trial import TrialBatch

SECONDS = float(os.environ.get("BENCH_SECONDS", "3.0"))
WARMUP = 0.5
SLICE = 0.25
PROFILE_SECONDS = 4.0
WARMUP_STEPS = 2_000  # past the first triggers: the replay memories hold transitions
CHUNK = 10
TRIAL_STEPS = 10_000_000
PERIOD = 50_000
SEED = 1
SIZES = (75, 105)
REPLAY_SHARE_AIM = 15.0  # % of a step: above it, replay is to be made cheaper (without changing a number)


def _setup(learner: str, n: int) -> Callable[[], None]:
    import torch

    torch.set_num_threads(1)
    setup = Setup.resolve((), learner)  # the named learner in the default world
    batch = TrialBatch(["emotional"] * n, TRIAL_STEPS, PERIOD, SEED, robots=range(n), setup=setup)
    batch.run(until=WARMUP_STEPS)

    def step() -> None:
        batch.run(until=batch.step + CHUNK)

    return step


def throughput(seconds: float = SECONDS) -> list[dict]:
    """Robot-steps/s of both learners' pipelines at each N, interleaved, with the default's share of the literal's."""
    set_thread_env()
    rows = []
    for n in SIZES:
        learners = (LITERAL_LEARNER, DEFAULT_LEARNER)
        rates = interleaved_rates([(_setup(name, n), n * CHUNK) for name in learners], seconds, SLICE, WARMUP)
        literal = rates[0][0]
        for name, (rate, cpu) in zip(learners, rates, strict=True):
            rows.append(
                {
                    "learner": name,
                    "N": n,
                    "robot_steps_per_s": round(rate, 1),
                    "pct_of_paper_literal": round(100.0 * rate / literal, 1),
                    "cpu_pct": round(cpu, 1),
                    "robot-steps/CPU-s": round(rate * 100.0 / cpu, 1),
                }
            )
    return rows


def _time_under(root, file: str, function: str) -> float:
    """Seconds under every frame of `function` in `file` (outermost frames only: no double count of recursion)."""
    total, stack = 0.0, [root]
    while stack:
        frame = stack.pop()
        if frame.function == function and (frame.file_path or "").endswith(file):
            total += frame.time
            continue
        stack.extend(frame.children)
    return total


def replay_share(n: int = 75, seconds: float = PROFILE_SECONDS) -> list[dict]:
    """The default learner's pipeline profiled: the shares of a step under replay and under the whole trigger."""
    set_thread_env()
    root, calls, _, _ = profile_step(_setup(DEFAULT_LEARNER, n), seconds, WARMUP)
    replay = 100.0 * _time_under(root, "qnetworks.py", "_replay") / root.time
    trigger = 100.0 * _time_under(root, "qnetworks.py", "trigger") / root.time
    title = f"replay's share of the default learner's step (N = {n}, 1 process, pyinstrument, {calls * CHUNK:,} steps)"
    return [
        {"table": title, "part": "QNetworks._replay (store, draw 4, update)", "pct_of_step": round(replay, 1)},
        {"table": title, "part": "QNetworks.trigger (all of it, replay included)", "pct_of_step": round(trigger, 1)},
        {
            "table": title,
            "part": f"aim: replay <= {REPLAY_SHARE_AIM:.0f} % of a step",
            "pct_of_step": round(replay, 1),
            "ok": replay <= REPLAY_SHARE_AIM,
        },
    ]


def projection(rows: list[dict]) -> list[dict]:
    """The `paper` preset (the five controllers and both randoms) on two cores with each learner, from N = 105 on
    one process × 2 (results/paper-v2's two batches of 105, one per core), as measured and on idle cores."""
    paper = PRESETS["paper"]
    robot_steps = len(paper.controllers) * paper.trials * paper.steps
    out = []
    for row in rows:
        if row["N"] == max(SIZES):
            out.append(
                {
                    "table": "projection: paper preset on 2 cores (2 × one process's rate at N = 105)",
                    "learner": row["learner"],
                    "robot-steps": f"{robot_steps:.3g}",
                    "hours": round(robot_steps / (2 * row["robot_steps_per_s"]) / 3600.0, 2),
                    # What idle cores would give (each process's rate per CPU-second it got): an estimate that
                    # ignores the caches and memory bandwidth two busy processes share.
                    "hours on idle cores": round(robot_steps / (2 * row["robot-steps/CPU-s"]) / 3600.0, 2),
                }
            )
    return out


def run() -> list[dict]:
    rows = throughput()
    return rows + projection(rows) + replay_share()


if __name__ == "__main__":
    print_tables(run())
