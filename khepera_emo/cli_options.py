"""The options several commands share, each declared once here, and the command line's checks of them.

A long run's options (`--resume`, `--force`, `--allow-code-change`, `--workers`, `--backend`, `--address`) are
`typing.Annotated` types: a command takes one as `resume: Resume = None`, its name, type and help from here and its
default beside it, so every command that runs into a run directory says the same thing the same way.

Each check calls the library's one check of its value (`worlds.check_world`, `config.check_learner`,
`pool.check_backend`) and turns its error into one named line and exit code 2.
"""

from __future__ import annotations

from typing import Annotated

import typer

from khepera_emo.cli_errors import as_typed, fail
from khepera_emo.config import check_learner
from khepera_emo.worlds import check_world

Resume = Annotated[
    str | None,
    typer.Option("--resume", help="continue the interrupted run (or sweep) in this directory, with its own settings"),
]
Force = Annotated[bool, typer.Option("--force", help="replace an existing --out (or rerun a finished --resume)")]
AllowCodeChange = Annotated[
    bool,
    typer.Option(
        "--allow-code-change",
        help="with --resume: go on although the code or the resolved configs changed since the run started",
    ),
]
# A command whose jobs are its own (a baseline's trials, a screening's points): the default is given beside it.
Workers = Annotated[int, typer.Option("--workers", help="worker processes (0: one per core)")]
# A command that runs experiments' batches: unset, the experiment's own `workers` (a preset's, a sweep file's).
ExperimentWorkers = Annotated[
    int | None,
    typer.Option(
        "--workers",
        help="worker processes for all batches together (0: one per core; default: the preset's or the sweep "
        "file's workers, 0 in every preset)",
    ),
]
Backend = Annotated[str, typer.Option("--backend", help="local (worker processes) | ray")]
Address = Annotated[
    str | None, typer.Option("--address", help="Ray cluster address: auto or HOST:PORT (default: a local Ray)")
]


def check_world_option(world: str) -> str:
    """`--world`'s value, checked by the library's one check (`worlds.check_world`), or one line naming it (exit 2)."""
    try:
        return check_world(world)
    except ValueError as error:
        fail(as_typed(error, ("world",)))


def check_learner_option(learner: str) -> str:
    """`--learner`'s value, checked by the library's one check (`config.check_learner`), or one line naming it (exit
    2)."""
    try:
        return check_learner(learner)
    except ValueError as error:
        fail(as_typed(error, ("learner",)))


def check_backend_option(backend: str) -> str:
    """`--backend`'s value, checked by the pool's one check (`pool.check_backend`: local or ray, and Ray installed
    when asked for), or one line naming the problem (exit 2)."""
    from khepera_emo.runs.pool import check_backend  # here: the commands that take no --backend need no runs/

    try:
        check_backend(backend)
    except ValueError as error:
        fail(as_typed(error, ("backend",)))
    except RuntimeError as error:  # Ray asked for, not installed: the message names the extra
        fail(str(error))
    return backend


def check_workers_option(workers: int | None) -> int | None:
    """`--workers`'s value (None: unset), or one line naming a negative one (exit 2)."""
    if workers is not None and workers < 0:
        fail(f"--workers={workers}: expected an integer >= 0 (0: one per core)")
    return workers
