"""Cost of recording a run to MCAP, reading it back and writing its replay page.

The issue's bound: recording must not slow a run by more than 2×. Rows, for one robot of the emotional
controller run for ``BENCH_RECORD_STEPS`` steps (default 5,000) through `trial.run_batch`:

- ``run``: `run_batch` with no hook — the reference;
- ``record``: `recording.record` — the same run with every step written (zstd chunks), plus building the
  scene and the metadata; ``slowdown`` is its wall time over the reference's (the two runs alternate, best of
  ``REPEATS``, so a load coming and going on a shared machine hits both alike);
- ``read``: `log_reader.read_recording` of that file;
- ``html``: `replay.render_html` of it (default frame limit), and the page's size;
- ``html (extrapolated to 50,000 steps)``: the page's size for a 50,000-step run, from the per-frame size
  measured here (beyond the frame limit the page stops growing).

Run::

    .venv/bin/python benchmarks/bench_recording.py
"""

from __future__ import annotations

import os
import pathlib
import tempfile
import time

from common import format_table

from khepera_emo.media import log_reader, recording, replay
from khepera_emo.runs import trial

STEPS = int(os.environ.get("BENCH_RECORD_STEPS", "5000"))
REPEATS = 2
SEED = 1
TARGET_SLOWDOWN = 2.0
PAPER_RUN = 50_000


def _timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def run() -> list[dict]:
    """Times a run with and without recording, then reading and rendering the log.

    Returns:
        Rows ``{"benchmark", "steps", "seconds", "us_per_step", ...}``; the record row carries ``slowdown`` and
        ``ok`` (under 2×), the file rows ``MB``.
    """
    period = recording.recording_period(STEPS)
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "bench.mcap"
        plain, recorded = [], []
        for _ in range(REPEATS):
            plain.append(_timed(lambda: trial.run_batch(["emotional"], STEPS, period, SEED)))
            recorded.append(_timed(lambda: recording.record(path, "emotional", STEPS, SEED)))
        base, with_log = min(plain), min(recorded)
        size = path.stat().st_size
        log = None

        def read():
            nonlocal log
            log = log_reader.read_recording(path)

        read_s = _timed(read)
        page = ""

        def render():
            nonlocal page
            page = replay.render_html(log)

        html_s = _timed(render)
        empty = replay.render_html(log, max_frames=2)
        frames = min(len(log), replay.DEFAULT_MAX_FRAMES)
        per_frame = (len(page) - len(empty)) / max(frames - 2, 1)
        paper_frames = min(PAPER_RUN, replay.DEFAULT_MAX_FRAMES)
        rows = [
            {"benchmark": "run", "steps": STEPS, "seconds": base, "us_per_step": base / STEPS * 1e6},
            {
                "benchmark": "record",
                "steps": STEPS,
                "seconds": with_log,
                "us_per_step": with_log / STEPS * 1e6,
                "slowdown": with_log / base,
                "target": TARGET_SLOWDOWN,
                "ok": with_log / base < TARGET_SLOWDOWN,
                "MB": size / 1e6,
                "bytes_per_step": size / STEPS,
            },
            {"benchmark": "read", "steps": STEPS, "seconds": read_s, "us_per_step": read_s / STEPS * 1e6},
            {"benchmark": "html", "steps": STEPS, "seconds": html_s, "MB": len(page.encode()) / 1e6},
            {
                "benchmark": f"html (extrapolated to {PAPER_RUN:,} steps)",
                "steps": PAPER_RUN,
                "MB": (len(empty) + per_frame * paper_frames) / 1e6,
            },
        ]
    return rows


if __name__ == "__main__":
    print(format_table(run()))
