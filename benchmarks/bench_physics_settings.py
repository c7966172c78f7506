"""Physics settings against the fidelity suite (issue 10): which of them passes, and how fast its physics runs.

For each candidate setting (timestep × substeps per 50 ms control step, and solver or contact options), the
measures of `khepera_emo.arena.fidelity.evaluate` against the 1 ms reference, whether each passes the suite's frozen
tolerances, and the raw physics throughput of `mujoco.batch.Batch(N = 75)` stepping the runner's model with the
setting, as robot-steps/s and as a ratio to the runner's current setting — all timed interleaved in one process
(`common.interleaved_rates`), so the ratios hold on a shared machine. Run::

    .venv/bin/python benchmarks/bench_physics_settings.py
"""

from __future__ import annotations

import os

import mujoco.batch
import numpy as np
from common import interleaved_rates, print_tables, set_thread_env

from khepera_emo.arena import fidelity
from khepera_emo.arena.world import BatchedWorld

SECONDS = float(os.environ.get("BENCH_SECONDS", "3.0"))
N = 75
CANDIDATES = (
    fidelity.current_setting(),
    fidelity.PhysicsSetting(0.05 / 4),
    fidelity.PhysicsSetting(0.05 / 3),
    fidelity.PhysicsSetting(0.025),
    fidelity.PhysicsSetting(0.05),
    fidelity.PhysicsSetting(0.01, (("iterations", 10), ("tolerance", 1e-6))),
    fidelity.PhysicsSetting(0.0125, (("iterations", 10), ("tolerance", 1e-6))),
)


def _physics_step(setting: fidelity.PhysicsSetting):
    """A step of N robots' raw physics with the setting, from the runner's start poses, random wheel targets."""
    model = fidelity.build_model(setting)
    batch = mujoco.batch.Batch(model, N, nthread=1)
    start = BatchedWorld(N, seed=0)
    start.reset()
    batch.bind("qpos")[...] = np.asarray(start._qpos)
    batch.forward(np.arange(N))
    ctrl = batch.bind("ctrl")
    rng = np.random.default_rng(0)
    actuators = start.layout.actuators

    def step() -> None:
        ctrl[:, actuators] = rng.uniform(-fidelity.V_MAX, fidelity.V_MAX, (N, 2))  # m/s, up to full speed
        batch.step(nstep=setting.substeps)

    return step


def run() -> list[dict]:
    """One row per candidate: the suite's measures, passed or not, and its physics throughput."""
    rates = interleaved_rates([(_physics_step(s), N) for s in CANDIDATES], SECONDS, 0.25, 0.5)
    reference = fidelity.evaluate(fidelity.REFERENCE)["traces"]
    rows = []
    for setting, (rate, _) in zip(CANDIDATES, rates, strict=True):
        result = fidelity.evaluate(setting, reference)
        m, ok = result["measures"], result["passes"]
        failed = [name for name, passed in ok.items() if not passed]
        rows.append(
            {
                "setting": setting.label(),
                "physics robot-steps/s": round(rate),
                "× current": round(rate / rates[0][0], 2),
                "speed %": round(100 * m["speed_error"], 2),
                "spin %": round(100 * m["turn_error"], 2),
                "straight mm": round(m["straight_mm"], 2),
                "curve mm": round(m["curve_mm"], 2),
                "servo overshoot %": round(100 * m["servo_overshoot"], 1),
                "contact step ±": m["contact_step_offset"],
                "depth mm": round(m["depth_mm"], 2),
                "passes": "yes" if not failed else "no: " + ", ".join(failed),
            }
        )
    return rows


if __name__ == "__main__":
    set_thread_env()
    print_tables(run())
