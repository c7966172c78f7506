"""Benchmark of the emotion module's per-step hot path (SPEC §4, §5, §8).

The experiment runner calls ``EmotionModel.step`` once per control step for every robot of a batch, about
3 million times per trial; the target is one step for N = 150 robots in under 100 µs. Run::

    .venv/bin/python benchmarks/bench_emotion.py
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from common import us_per_call

from khepera_emo.emotion import EmotionModel, emotion_reinforcement, sensation_reinforcement
from khepera_emo.triggering import EventDetector

SIZES = (1, 30, 150)
TARGET_US = 100.0  # one step, N = 150


def _us_per_call(fn: Callable[[], object]) -> float:
    return us_per_call(fn, calls=2000)


def run() -> list[dict]:
    """Times the hot-path calls for N = 1, 30, 150 robots.

    Returns:
        One row per (benchmark, N): ``{"benchmark", "N", "us_per_step"}``; ``emotion.step`` rows also carry
        ``"target_us"`` and ``"ok"`` for N = 150.
    """
    rng = np.random.default_rng(0)
    rows = []
    for n in SIZES:
        S = rng.random((n, 8))
        model = EmotionModel()
        model.step(S)
        state = model.step(S)
        detector = EventDetector(n, mode="event")
        dominant, intensity = state.dominant, state.dominant_intensity
        cases = {
            "emotion.step": lambda m=model, s=S: m.step(s),
            "emotion.step(validate=False)": lambda m=model, s=S: m.step(s, validate=False),
            "emotion_reinforcement": lambda st=state: emotion_reinforcement(st),
            "sensation_reinforcement": lambda s=S: sensation_reinforcement(s),
            "EventDetector.update": lambda d=detector, a=dominant, b=intensity: d.update(a, b),
        }
        for name, fn in cases.items():
            row = {"benchmark": name, "N": n, "us_per_step": round(_us_per_call(fn), 2)}
            if name == "emotion.step" and n == 150:
                row["target_us"] = TARGET_US
                row["ok"] = row["us_per_step"] < TARGET_US
            rows.append(row)
    return rows


def _print_table(rows: list[dict]) -> None:
    width = max(len(r["benchmark"]) for r in rows)
    print(f"{'benchmark':<{width}}  {'N':>4}  {'µs/step':>9}")
    for r in rows:
        note = ""
        if "target_us" in r:
            note = f"  (target < {r['target_us']:.0f} µs: {'ok' if r['ok'] else 'MISSED'})"
        print(f"{r['benchmark']:<{width}}  {r['N']:>4}  {r['us_per_step']:>9.2f}{note}")


if __name__ == "__main__":
    _print_table(run())
