"""Where the MJCF files are. A module of its own, with no heavy imports, so that the code hash (`runs.results`)
reads the same path as the model builder (`arena.model`) without loading MuJoCo."""

from __future__ import annotations

import pathlib


def _models_dir() -> pathlib.Path:
    """Where the MJCF files are: the repository's models/ beside the package (a clone, or the editable install), else
    khepera_emo/models/ inside it (a wheel carries them there as package data: pyproject maps khepera_emo.models to
    models/). The one place that decides it: `arena.model` builds from it and `runs.results` hashes it."""
    package = pathlib.Path(__file__).resolve().parents[1]  # khepera_emo/ (this file is khepera_emo/arena/paths.py)
    beside, inside = package.parent / "models", package / "models"
    found = [d for d in (beside, inside) if (d / "arena.xml").is_file() and (d / "khepera.xml").is_file()]
    return found[0] if found else beside  # neither: the loaders' error names the repository's path


MODELS_DIR = _models_dir()
