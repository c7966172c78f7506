"""`make bench`: every benchmark of benchmarks/bench_*.py in one run on this machine, as tables.

Each module's ``run() -> list[dict]`` gives rows; rows with a ``table`` key form their own table (titled by
it), the rest the module's main table. Prints a machine header and the tables, and writes the same as
Markdown to benchmarks/latest.md (overwritten each run) for pasting into the README. Run::

    .venv/bin/python benchmarks/run_all.py [module ...]    # e.g. bench_world; default: all of them

One thread per process for BLAS/OpenMP: set here, before any benchmark imports numpy or torch.
"""

from __future__ import annotations

import importlib
import os
import pathlib
import sys
import time
import traceback

from common import format_table, machine_info, markdown_table  # standard library only: no numpy yet

for _key in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_key] = "1"
os.environ.setdefault("MUJOCO_GL", "disable")

HERE = pathlib.Path(__file__).resolve().parent

# The benchmark modules, in the order they run; any other benchmarks/bench_*.py runs after them.
MODULES = ("bench_world", "bench_emotion", "bench_qnetworks")
LATEST = HERE / "latest.md"


def _modules(names: list[str]) -> list[str]:
    if names:
        return names
    found = sorted(p.stem for p in HERE.glob("bench_*.py"))
    return list(MODULES) + [name for name in found if name not in MODULES]


def _tables(name: str, rows: list[dict]) -> dict[str, list[dict]]:
    tables: dict[str, list[dict]] = {}
    for row in rows:
        title = row.get("table")
        tables.setdefault(f"{name}: {title}" if title else name, []).append(row)
    return tables


def main(argv: list[str]) -> int:
    info = machine_info()
    header = "  ".join(f"{k}: {v}" for k, v in info.items())
    print(f"khepera-emo benchmarks\n{header}", flush=True)
    markdown = ["# khepera-emo benchmarks", "", *(f"- {k}: {v}" for k, v in info.items())]
    failed = False
    for name in _modules(argv):
        start = time.perf_counter()
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as error:
            if error.name != name:
                raise
            note = f"{name}: not found (benchmarks/{name}.py missing), skipped"
            print(f"\n{note}", flush=True)
            markdown += ["", f"_{note}_"]
            continue
        print(f"\n[{name}] running ...", flush=True)
        try:
            rows = module.run()
        except Exception:  # one broken benchmark must not hide the others' numbers
            failed = True
            traceback.print_exc()
            note = f"{name}: FAILED (see the traceback above)"
            print(note, flush=True)
            markdown += ["", f"_{note}_"]
            continue
        elapsed = time.perf_counter() - start
        for title, table in _tables(name, rows).items():
            print(f"\n## {title}\n{format_table(table)}", flush=True)
            markdown += ["", f"## {title}", "", markdown_table(table)]
        print(f"\n[{name}] {elapsed:.0f} s", flush=True)
    LATEST.write_text("\n".join(markdown) + "\n", encoding="utf-8")
    print(f"\nwrote {LATEST.relative_to(HERE.parent)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
