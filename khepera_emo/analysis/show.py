"""`show`: one call for the notebooks' tables, text and figures — rich in a notebook, plain text as a script.

`IPython.display.display` outside a kernel prints an object's repr, so a notebook run as `python notebooks/x.py`
printed `<IPython.core.display.Markdown object>` where a table should be. `show` displays in a kernel and prints
text everywhere else.
"""

from __future__ import annotations

import pathlib
from typing import Any

import pandas as pd

__all__ = ["show", "in_notebook"]

_IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".svg")


def in_notebook() -> bool:
    """Whether this code runs in a Jupyter kernel (IPython's kernel app), not as a plain script or in a terminal."""
    try:
        from IPython import get_ipython
    except ImportError:  # IPython comes with the notebooks extra; a script needs none of it
        return False
    shell = get_ipython()
    return shell is not None and "IPKernelApp" in getattr(shell, "config", {})


def show(item: Any, markdown: bool = True) -> None:
    """Shows a table, a text or a figure: displayed in a notebook, printed as text in a script.

    Args:
        item: a DataFrame (a table), a str (Markdown text: a table, a list, a sentence) or a path of an image
            (`pathlib.Path` ending .png, .jpg, .svg), or anything else a notebook can display.
        markdown: a str is Markdown (rendered in a notebook); False shows it as plain text there too.
    """
    image = isinstance(item, pathlib.Path) and item.suffix.lower() in _IMAGE_SUFFIXES
    if in_notebook():
        from IPython.display import Image, Markdown, display

        if image:
            display(Image(filename=str(item)))
        elif isinstance(item, str) and markdown:
            display(Markdown(item))
        else:
            display(item)
        return
    if image:
        print(f"figure: {item}")
    elif isinstance(item, pd.DataFrame):
        print(item.to_string())
    else:
        print(item)
