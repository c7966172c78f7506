"""Helpers shared by the benchmarks: timing for a fixed wall time, aligned and Markdown tables, machine facts.

No dependencies beyond the standard library, so `run_all.py` can import it before numpy (and set the thread
variables first).
"""

from __future__ import annotations

import datetime
import importlib.metadata
import os
import pathlib
import platform
import statistics
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pyinstrument.frame import Frame

# Columns printed with these headers (and units); any other key is printed under its own name.
HEADERS = {
    "robot_steps_per_s": "robot-steps/s",
    "pct_of_raw": "% of raw",
    "pct_of_batch": "% of raw batch",
    "pct_of_total": "% of total",
    "cpu_pct": "CPU % of wall",
    "tottime_s": "own s",
    "own_s": "own s",
    "time_s": "s",
    "cumtime_s": "cumulative s",
    "us_per_step": "µs/step",
    "us_per_call": "µs/call",
}


def us_per_call(fn: Callable[[], object], calls: int, repeats: int = 7) -> float:
    """Median over ``repeats`` of the mean time of ``calls`` calls of ``fn``, in microseconds (after a warm-up)."""
    fn()  # warm up (first-call allocation, caches)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - start) / calls * 1e6)
    return statistics.median(times)


_barrier = None  # set in each pool worker by init_worker: the processes of one configuration start timing together


def init_worker(barrier) -> None:
    """Pool initializer: keeps the barrier at which `interleaved_rates` starts timing."""
    global _barrier
    _barrier = barrier


def interleaved_rates(
    setups: Sequence[tuple[Callable[[], object], int]], seconds: float, slice_s: float, warmup: float
) -> list[tuple[float, float]]:
    """Robot-steps/s of several configurations in this process, measured interleaved.

    All are warmed up first; then they take turns of ``slice_s`` seconds until each has run ``seconds``, so a
    load that comes and goes on a shared machine slows them all alike and their ratios hold. In a pool worker
    (see `init_worker`), timing starts at the pool's barrier.

    Args:
        setups: per configuration, its step and the robot-steps one call of it does.

    Returns:
        Per configuration: (robot-steps/s, CPU time of this process as % of wall time).
    """
    for step, _ in setups:
        time_for(step, 0.0, warmup=warmup)
    if _barrier is not None:
        _barrier.wait()
    totals = [[0, 0.0, 0.0] for _ in setups]  # calls, wall s, CPU s
    for _ in range(max(1, round(seconds / slice_s))):
        for i, (step, _) in enumerate(setups):
            for k, value in enumerate(time_for(step, slice_s, warmup=0.0)):
                totals[i][k] += value
    return [
        (calls * robot_steps / wall, 100.0 * cpu / wall)
        for (calls, wall, cpu), (_, robot_steps) in zip(totals, setups, strict=True)
    ]


def set_thread_env() -> None:
    """One thread per process for BLAS/OpenMP (inherited by spawned workers); headless MuJoCo."""
    for key in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[key] = "1"
    os.environ.setdefault("MUJOCO_GL", "disable")


def profile_step(step: Callable[[], object], seconds: float, warmup: float) -> tuple[Frame, int, float, float]:
    """Runs ``step`` under pyinstrument (a sampling profiler: 1 ms samples, no per-call overhead) for about
    ``seconds`` after ``warmup``; returns (the call tree's root frame, calls, wall s, CPU s)."""
    from pyinstrument import Profiler  # the test extra's; imported here so that the timing benchmarks need not

    time_for(step, 0.0, warmup=warmup)
    profiler = Profiler(interval=0.001)
    profiler.start()
    calls, wall, cpu = time_for(step, seconds, warmup=0.0)
    session = profiler.stop()
    return session.root_frame(), calls, wall, cpu


def frame_name(frame: Frame) -> str:
    """A profiled frame as a short label: file:line(Class.function)."""
    where = pathlib.Path(frame.file_path or "?")
    file = f"{where.parent.name}/{where.name}" if "site-packages" in where.parts else where.name
    name = f"{frame.class_name}.{frame.function}" if frame.class_name else frame.function
    return f"{file}:{frame.line_no}({name})"


def _frames(frame: Frame):
    yield frame
    for child in frame.children:
        yield from _frames(child)


def top_functions(root: Frame, top: int, table: str, steps: int | None = None) -> list[dict]:
    """The ``top`` functions by own time (summed over the call tree), as rows of the table named ``table`` (µs per
    step given ``steps``)."""
    own: dict[str, float] = {}
    for frame in _frames(root):
        if frame.total_self_time > 0 and not frame.is_synthetic:
            own[frame_name(frame)] = own.get(frame_name(frame), 0.0) + frame.total_self_time
    rows = []
    for name, seconds in sorted(own.items(), key=lambda item: item[1], reverse=True)[:top]:
        row = {"table": table, "function": name, "own_s": round(seconds, 3), "pct_of_total": _pct(seconds, root)}
        if steps:
            row["us_per_step"] = round(1e6 * seconds / steps, 1)
        rows.append(row)
    return rows


def stages(root: Frame, file: str, function: str, label: str, title: str) -> list[dict]:
    """The direct callees (>= 1 % of the total) and own time of the frames of ``function`` in ``file`` (summed
    over the call tree), as rows of the table named ``title``."""
    under: dict[str, float] = {}
    own = 0.0
    for frame in _frames(root):
        if frame.function == function and (frame.file_path or "").endswith(file):
            for child in frame.children:
                key = "(own time)" if child.is_synthetic else "→ " + frame_name(child)
                under[key] = under.get(key, 0.0) + child.time
            own += frame.time - sum(child.time for child in frame.children)
    under["(own time)"] = under.get("(own time)", 0.0) + own
    big = [(key, t) for key, t in under.items() if t >= 0.01 * root.time or key == "(own time)"]
    return [
        {"table": title, "stage": f"{label} {key}", "time_s": round(t, 3), "pct_of_total": _pct(t, root)}
        for key, t in sorted(big, key=lambda item: item[1], reverse=True)
    ]


def _pct(seconds: float, root: Frame) -> float:
    return round(100.0 * seconds / root.time, 1)


def time_for(
    step: Callable[[], object], seconds: float, warmup: float = 0.5, sync: Callable[[], object] | None = None
) -> tuple[int, float, float]:
    """Calls ``step`` repeatedly for about ``seconds`` of wall time, after ``warmup`` seconds of untimed calls.

    Args:
        step: the call to time.
        seconds: wall time of the timed part.
        warmup: wall time of untimed calls first.
        sync: called between the warm-up and the timed part (e.g. a barrier, so processes time together).

    Returns:
        (calls, elapsed wall seconds, CPU seconds of this process) of the timed part; CPU below wall time means
        the process waited for a core (a busy machine).
    """
    end = time.perf_counter() + warmup
    while time.perf_counter() < end:
        step()
    if sync is not None:
        sync()
    calls = 0
    cpu = time.process_time()
    start = time.perf_counter()
    end = start + seconds
    now = start
    while now < end:
        step()
        calls += 1
        now = time.perf_counter()
    return calls, now - start, time.process_time() - cpu


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "yes" if value else "NO"
    if isinstance(value, float):
        if abs(value) >= 1000:
            return f"{value:,.0f}"
        if abs(value) >= 10:
            return f"{value:.1f}"
        return f"{value:.3g}"
    return str(value)


def _columns(rows: Sequence[dict], skip: Sequence[str] = ("table",)) -> list[str]:
    columns: list[str] = []
    for row in rows:
        columns += [key for key in row if key not in columns and key not in skip]
    return columns


def _grid(rows: Sequence[dict]) -> tuple[list[str], list[list[str]], list[bool]]:
    columns = _columns(rows)
    headers = [HEADERS.get(c, c) for c in columns]
    cells = [[_cell(row.get(c)) for c in columns] for row in rows]
    numeric = [
        all(
            row.get(c) is None or (isinstance(row.get(c), (int, float)) and not isinstance(row.get(c), bool))
            for row in rows
        )
        for c in columns
    ]
    return headers, cells, numeric


def format_table(rows: Sequence[dict]) -> str:
    """Rows of dicts as an aligned plain-text table (columns in first-seen order; numbers right-aligned)."""
    if not rows:
        return "(no rows)"
    headers, cells, numeric = _grid(rows)
    widths = [max(len(h), *(len(r[i]) for r in cells)) for i, h in enumerate(headers)]

    def line(values: Sequence[str]) -> str:
        return "  ".join(v.rjust(w) if num else v.ljust(w) for v, w, num in zip(values, widths, numeric, strict=True))

    out = [line(headers), "  ".join("-" * w for w in widths)]
    out += [line(r) for r in cells]
    return "\n".join(s.rstrip() for s in out)


def markdown_table(rows: Sequence[dict]) -> str:
    """Rows of dicts as a GitHub Markdown table."""
    if not rows:
        return "(no rows)"
    headers, cells, numeric = _grid(rows)
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---:" if n else ":---" for n in numeric) + "|"]
    out += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in cells]
    return "\n".join(out)


def _version(package: str) -> str:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def machine_info() -> dict[str, str]:
    """Facts about the machine and software that the numbers depend on."""
    from khepera_emo.runs import results  # here, not at the top: this module is imported before numpy

    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        usable = os.cpu_count() or 0
    return {
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "cpu": results.cpu()["model"] or platform.machine(),
        "cores": f"{usable} usable of {os.cpu_count()}",
        "python": platform.python_version(),
        "mujoco": _version("mujoco"),
        "dm_control": _version("dm_control"),
        "numpy": _version("numpy"),
        "torch": _version("torch"),
        "threads": ", ".join(f"{k}={os.environ.get(k, '')}" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")),
    }


def print_tables(rows: Sequence[dict]) -> None:
    """Prints rows as tables: those with a "table" key under that title, the rest as "throughput"."""
    tables: dict[str, list[dict]] = {}
    for row in rows:
        tables.setdefault(row.get("table", "throughput"), []).append(row)
    for title, table in tables.items():
        print(f"\n{title}\n{format_table(table)}")


def serve_turns(steps: dict[str, tuple[Callable[[], object], int]], connection) -> None:
    """A worker's side of `turns_across_commits`: runs each turn it is sent, ``(name, seconds)``, and answers
    ``(robot-steps, wall s, CPU s)``; returns on ``None``.

    Args:
        steps: name → (a step, the robot-steps one call of it does).
        connection: the worker's end of its pipe.
    """
    for step, _ in steps.values():
        step()  # warm up: compiled kernels, first allocations
    connection.send(("ready", str(pathlib.Path(importlib.import_module("khepera_emo").__file__).parent)))
    while True:
        message = connection.recv()
        if message is None:
            return
        name, seconds = message
        step, robot_steps = steps[name]
        calls, wall, cpu = time_for(step, seconds, warmup=0.0)
        connection.send((calls * robot_steps, wall, cpu))


def turns_across_commits(
    commit: str, worker: Callable, jobs: Sequence[tuple[str, str]], seconds: float, slice_s: float
) -> dict[tuple[str, str], tuple[float, float]]:
    """Robot-steps/s of a commit's code against today's, timed in turns in one run.

    The commit is checked out into a temporary git worktree. Two spawned workers, `worker(root, connection)`, import
    `khepera_emo` from that tree ("commit") and from this one ("today") and serve turns (`serve_turns`). The parent
    gives the jobs turns of ``slice_s`` seconds, one at a time, until each has run ``seconds``: a load coming and
    going on a shared machine slows both alike and the ratio holds.

    Args:
        commit: the git commit to compare with.
        worker: a module-level function (spawned), called with (the root to import from, its pipe's end).
        jobs: ("commit" or "today", the name of one of that worker's steps), in turn order.

    Returns:
        Per job: (robot-steps/s, CPU % of wall).

    Raises:
        RuntimeError: a worker imported `khepera_emo` from elsewhere than its root.
    """
    import multiprocessing
    import shutil
    import subprocess
    import tempfile

    repo = pathlib.Path(__file__).resolve().parent.parent
    tree = pathlib.Path(tempfile.mkdtemp(prefix="khepera-bench-"))
    subprocess.run(["git", "-C", str(repo), "worktree", "add", "--detach", str(tree), commit], check=True)
    context = multiprocessing.get_context("spawn")
    workers = {}
    try:
        for label, root in (("commit", tree), ("today", repo)):
            parent, child = context.Pipe()
            process = context.Process(target=worker, args=(str(root), child), daemon=True)
            process.start()
            while not parent.poll(1.0):  # a worker that fails while building has printed why: do not wait for it
                if not process.is_alive():
                    raise RuntimeError(f"the {label} worker (code of {root}) exited before it was ready")
            _, where = parent.recv()
            if not where.startswith(str(root)):
                raise RuntimeError(f"the {label} worker imported khepera_emo from {where}, not {root}")
            workers[label] = (process, parent)
        totals = {job: [0, 0.0, 0.0] for job in jobs}
        for _ in range(max(1, round(seconds / slice_s))):
            for job in jobs:
                connection = workers[job[0]][1]
                connection.send((job[1], slice_s))
                for i, value in enumerate(connection.recv()):
                    totals[job][i] += value
    finally:
        for process, connection in workers.values():
            connection.send(None)
            process.join(timeout=30)
        subprocess.run(["git", "-C", str(repo), "worktree", "remove", "--force", str(tree)], check=False)
        shutil.rmtree(tree, ignore_errors=True)
    return {job: (steps / wall, 100.0 * cpu / wall) for job, (steps, wall, cpu) in totals.items()}
