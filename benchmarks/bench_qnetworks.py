"""Benchmark of the Q-networks' trigger-step calls (SPEC §7).

The networks run only on trigger steps (0.5–3 % of steps, SPEC §8), batched over the robots triggered on a step.
This times one ``values()`` + one ``update()`` call, the separate calls, and the whole of SPEC §7's trigger
(``QNetworks.trigger``: values, update, values, select) with the default learner (whose trigger also replays four
stored transitions) and with the paper-literal learner (none), for M = 1, 10, 75 triggered robots out of N = 150,
with torch on one thread (one worker process per core). Run::

    .venv/bin/python benchmarks/bench_qnetworks.py
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
import torch
from common import us_per_call

from khepera_emo.config import LITERAL_LEARNER, learner_config
from khepera_emo.qnetworks import QNetworks, select

N = 150
SIZES = (1, 10, 75)


def _us_per_call(fn: Callable[[], object]) -> float:
    return us_per_call(fn, calls=500)


def run() -> list[dict]:
    """Times the trigger-step calls for M = 1, 10, 75 triggered robots out of N = 150.

    Returns:
        One row per (benchmark, M): ``{"benchmark", "N", "M", "us_per_call"}``.
    """
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        rng = np.random.default_rng(0)
        rows = []
        for m in SIZES:
            q = QNetworks(N, seed=0)  # the default learner
            literal = QNetworks(N, seed=0, config=learner_config(LITERAL_LEARNER))
            robots = np.sort(rng.choice(N, size=m, replace=False))
            states, prev_states = rng.random((m, 8)), rng.random((m, 8))
            behaviours = rng.integers(0, 3, m)
            rewards, uniforms = rng.uniform(-1, 1, m), rng.random(m)
            # Small targets keep the weights (and so tanh) in their ordinary range over thousands of steps.
            targets = rng.uniform(-0.2, 0.2, m)
            q_values = q.values(states, robots)

            def values_and_update(q=q, r=robots, s=states, b=behaviours, t=targets) -> None:
                q.values(s, r)
                q.update(r, s, b, t)

            cases = {
                "values+update": values_and_update,
                "values": lambda q=q, r=robots, s=states: q.values(s, r),
                "update": lambda q=q, r=robots, s=states, b=behaviours, t=targets: q.update(r, s, b, t),
                "select": lambda qv=q_values, u=uniforms: select(qv, u, 0.1),
                "trigger (SPEC §7)": functools.partial(
                    q.trigger, robots, states, rewards, uniforms, prev_states, behaviours
                ),
                "trigger, paper-literal learner": functools.partial(
                    literal.trigger, robots, states, rewards, uniforms, prev_states, behaviours
                ),
            }
            for name, fn in cases.items():
                rows.append({"benchmark": name, "N": N, "M": m, "us_per_call": round(_us_per_call(fn), 1)})
        return rows
    finally:
        torch.set_num_threads(threads)


def _print_table(rows: list[dict]) -> None:
    width = max(len(r["benchmark"]) for r in rows)
    print(f"torch {torch.__version__}, 1 thread, N = {N} robots")
    print(f"{'benchmark':<{width}}  {'M':>4}  {'µs/call':>9}")
    for r in rows:
        print(f"{r['benchmark']:<{width}}  {r['M']:>4}  {r['us_per_call']:>9.1f}")


if __name__ == "__main__":
    _print_table(run())
