"""Bad usage on the command line: one line naming the problem, exit code 2 (as typer does for bad options)."""

from __future__ import annotations

from typing import NoReturn

import typer


def fail(message: str) -> NoReturn:
    """Prints `Error: message` to stderr and exits with code 2.

    Raises:
        typer.Exit: always, with code 2.
    """
    typer.echo(f"Error: {message}", err=True)
    raise typer.Exit(code=2)
