"""A sweep's batches at the commit before issue 50 and today's, side by side in one run (issue 50, item 5).

The sweep: 16 world settings (`world.c_motor` at 16 values in its free range), each with 2 emotional and 2 random
robots, as `khepera-emo sweep` runs them: the robots of one setting form one batch (a sweep file's `workers = 1`),
so each step runs 16 batches of 4 robots. Both workers build the same 16 batches (trials of 10,000,000 steps, so
that no period closes while timing; 200 warm-up steps) and a turn steps each batch by `CHUNK` steps in turn, as the
sweep's pool does with its settings; the parent gives the two workers turns of 0.25 s, one at a time, for
``BENCH_SECONDS`` (default 3 s) each (`common.turns_across_commits`). Today's worker also times one batch of the
same 64 robots in one setting: what the sweep would run at if its settings shared a batch (the aim of issue 50's
mixed batches: ≥ 2× the sweep of the commit before it). Run::

    .venv/bin/python benchmarks/bench_sweep.py
"""

from __future__ import annotations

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
REPO = pathlib.Path(__file__).resolve().parent.parent


def _setting_batches(root: str) -> list:
    """The sweep's 16 batches with the code imported from `root` (today's `Setup`, or the configs as keywords)."""
    import inspect

    from khepera_emo.runs.trial import TrialBatch

    values = [C_MOTOR[0] + (C_MOTOR[1] - C_MOTOR[0]) * k / (SETTINGS - 1) for k in range(SETTINGS)]
    # Told apart by TrialBatch's signature: an editable install may lend today's modules to an older tree.
    if "setup" in inspect.signature(TrialBatch).parameters:
        from khepera_emo.run_setup import Setup

        def batch(c_motor: float) -> TrialBatch:
            setup = Setup.resolve((("world.c_motor", c_motor),))
            return TrialBatch(list(ROBOTS), 10_000_000, 50_000, 1, setup=setup)
    else:  # before the Setup: the four configs as keywords
        from khepera_emo.runs.overrides import section_configs

        def batch(c_motor: float) -> TrialBatch:
            configs = section_configs((("world.c_motor", c_motor),))
            keywords = {f"{name}_config": config for name, config in configs.items()}
            return TrialBatch(list(ROBOTS), 10_000_000, 50_000, 1, **keywords)

    return [batch(value) for value in values]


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
    if root == str(REPO):
        full = TrialBatch(list(ROBOTS) * SETTINGS, 10_000_000, 50_000, 1)
        full.run(until=WARMUP_STEPS)
        steps["one batch"] = (lambda: full.run(until=full.step + CHUNK), SETTINGS * len(ROBOTS) * CHUNK)
    serve_turns(steps, connection)


def run() -> list[dict]:
    """Interleaved robot-steps/s of the sweep at the commit before issue 50 and today, and of one full batch."""
    jobs = [("commit", "sweep"), ("today", "sweep"), ("today", "one batch")]
    measured = turns_across_commits(BASELINE_COMMIT, _worker, jobs, SECONDS, SLICE)
    (old, old_cpu), (new, new_cpu), (full, full_cpu) = (measured[job] for job in jobs)
    robots = SETTINGS * len(ROBOTS)
    rows = [
        {
            "code": f"{BASELINE_COMMIT}: {SETTINGS} batches of {len(ROBOTS)}",
            "robots": robots,
            "robot-steps/s": round(old),
            "CPU % of wall": round(old_cpu),
        },
        {
            "code": f"today: {SETTINGS} batches of {len(ROBOTS)}",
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
    ]
    rows += [
        {"table": "ratios", "measure": f"today's sweep / {BASELINE_COMMIT}'s (aim ≥ 2)", "value": round(new / old, 2)},
        {
            "table": "ratios",
            "measure": "one full batch / today's sweep (what mixed batches could gain)",
            "value": round(full / new, 2),
        },
    ]
    return rows


if __name__ == "__main__":
    set_thread_env()
    print_tables(run())
