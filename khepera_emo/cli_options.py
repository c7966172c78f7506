"""The command line's checks of the options several commands share: each calls the library's one check of its
value (`worlds.check_world`, `config.check_learner`) and turns its error into one named line and exit code 2."""

from __future__ import annotations

from khepera_emo.config import check_learner
from khepera_emo.usage import as_typed, fail
from khepera_emo.worlds import check_world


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
