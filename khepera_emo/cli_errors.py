"""Bad usage on the command line: one line naming the problem, exit code 2 (as typer does for bad options)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import NoReturn

import typer


def fail(message: str) -> NoReturn:
    """Prints `Error: message` to stderr and exits with code 2.

    Raises:
        typer.Exit: always, with code 2.
    """
    typer.echo(f"Error: {message}", err=True)
    raise typer.Exit(code=2)


def as_typed(error: Exception, fields: Iterable[str], listed: bool = False) -> str:
    """A library error's message with the value it names written as the command line's option: the library names
    a field as its callers write it in Python (`steps=-5: expected …`), the command line's user typed `--steps`.

    Args:
        error: the library's exception, whose message starts with `field=value` when it is about a field.
        fields: the fields that the command's options set (`max_batch` is `--max-batch`).
        listed: also a message that starts with a list of fields given together (`set, learner: …`, as
            `inspection.check_sources_options` names them), each of them one of `fields`: `--set, --learner: …`.

    Returns:
        The message, its leading `field=` written `--field=` when the field is one of `fields` (and with `listed`
        its leading `field, field: ` written `--field, --field: `).
    """
    text = str(error)
    fields = tuple(fields)
    for field in fields:
        if text.startswith(f"{field}="):
            return f"--{field.replace('_', '-')}{text[len(field) :]}"
    names, colon, rest = text.partition(": ")
    if listed and colon and all(name in fields for name in names.split(", ")):
        return ", ".join(f"--{name.replace('_', '-')}" for name in names.split(", ")) + ": " + rest
    return text
