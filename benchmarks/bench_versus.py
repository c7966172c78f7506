"""The full pipeline of commit 2bb293d against today's, side by side in one run (issue 10, part 4).

Commit 2bb293d is main before issues 7/9 and 10 (3-ray IR, the old behaviours). The benchmark checks it out into a
temporary git worktree, then runs two worker processes — one importing that commit's `khepera_emo`, one today's —
each with `trial.TrialBatch` of N = 75 emotional robots (the `paper` preset's batch on two workers; trials of
10,000,000 steps so that no period closes while timing, 200 warm-up steps). The parent gives them turns of 0.25 s,
one at a time, for ``BENCH_SECONDS`` (default 3 s) each, so a load coming and going on a shared machine slows both
alike and the ratio holds; today's worker also times raw physics of today's model (`mujoco.batch.Batch`, the same
N and substeps) in the same turns. Rows: robot-steps/s of each, today's over 2bb293d's, today's pipeline as a
share of raw physics, and the `paper` preset's projected wall time on two cores (4.5 × 10⁸ robot-steps over
twice the one-process rate: it assumes the two cores scale, which bench_pipeline's two-process rows measure).
Run::

    .venv/bin/python benchmarks/bench_versus.py
"""

from __future__ import annotations

import os
import pathlib
import sys

from common import print_tables, serve_turns, set_thread_env, turns_across_commits

BASELINE_COMMIT = "2bb293d"
SECONDS = float(os.environ.get("BENCH_SECONDS", "3.0"))
SLICE = 0.25
N = 75
WARMUP_STEPS = 200
CHUNK = 5  # control steps per call of a pipeline
PAPER_ROBOT_STEPS = 5 * 30 * 3_000_000
REPO = pathlib.Path(__file__).resolve().parent.parent


def _worker(root: str, connection) -> None:
    """Imports `khepera_emo` from `root`, builds the batch (and, today's, raw physics) and serves turns."""
    sys.path.insert(0, root)
    os.environ["MUJOCO_GL"] = "disable"
    import mujoco.batch
    import numpy as np
    import torch

    torch.set_num_threads(1)
    try:
        from khepera_emo.arena import model as model_lib
        from khepera_emo.runs.trial import TrialBatch
    except ImportError:  # the baseline commit's package, before its layers became folders (issue 31)
        from khepera_emo.trial import TrialBatch

        from khepera_emo import model as model_lib

    batch = TrialBatch(["emotional"] * N, 10_000_000, 50_000, 1)
    batch.run(until=WARMUP_STEPS)
    steps = {"pipeline": (lambda: batch.run(until=batch.step + CHUNK), N * CHUNK)}
    if root == str(REPO):  # today's worker also times raw physics of today's model
        model = model_lib.compile_mjcf(model_lib.build_world_mjcf(0.05))
        raw = mujoco.batch.Batch(model, N, nthread=1)
        raw.bind("qpos")[...] = np.asarray(batch.world._qpos)
        raw.forward(np.arange(N))
        ctrl, rng = raw.bind("ctrl"), np.random.default_rng(0)
        layout, v_max = batch.world.layout, batch.world.config.v_max
        substeps = layout.n_substeps

        def physics() -> None:
            ctrl[:, layout.actuators] = rng.uniform(-v_max, v_max, (N, 2))  # m/s, as the world's command
            raw.step(nstep=substeps)

        steps["raw physics"] = (physics, N)
    serve_turns(steps, connection)


def run() -> list[dict]:
    """Interleaved robot-steps/s of 2bb293d's pipeline, today's, and today's raw physics; ratio; projection."""
    jobs = [("commit", "pipeline"), ("today", "pipeline"), ("today", "raw physics")]
    measured = turns_across_commits(BASELINE_COMMIT, _worker, jobs, SECONDS, SLICE)
    (old, old_cpu), (new, new_cpu), (raw, raw_cpu) = (measured[job] for job in jobs)
    rows = [
        {"code": f"{BASELINE_COMMIT} pipeline", "N": N, "robot-steps/s": round(old), "CPU % of wall": round(old_cpu)},
        {"code": "today's pipeline", "N": N, "robot-steps/s": round(new), "CPU % of wall": round(new_cpu)},
        {"code": "today's raw physics", "N": N, "robot-steps/s": round(raw), "CPU % of wall": round(raw_cpu)},
    ]
    rows += [
        {
            "table": "ratios and projection",
            "measure": f"today / {BASELINE_COMMIT} (aim ≥ 2, 2.5)",
            "value": round(new / old, 2),
        },
        {
            "table": "ratios and projection",
            "measure": "today's pipeline / raw physics, % (aim ≥ 70)",
            "value": round(100 * new / raw),
        },
        {
            "table": "ratios and projection",
            "measure": "paper preset on 2 cores at this rate, h (aim < 3)",
            "value": round(PAPER_ROBOT_STEPS / (2 * new) / 3600, 1),
        },
    ]
    return rows


if __name__ == "__main__":
    set_thread_env()
    print_tables(run())
