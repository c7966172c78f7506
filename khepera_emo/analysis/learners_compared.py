"""Table 4 three ways: the paper, the paper-literal learner (`results/paper/`) and the default (`results/paper-v2/`).

Each cell is paper / paper-literal / default, the mean over trials of each trial's last-half mean, as the two runs'
`table4.csv` give it (written by `khepera-emo report`, so rerun `report` on both first); deaths are per 100,000
steps (the paper reports none). A run that is unfinished says so in its `table4.md`, and so does the header here.

    python -m khepera_emo.analysis.learners_compared results/paper results/paper-v2   # writes paper-v2/compare.md
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib

import pandas as pd

ORDER = (
    "emotional",
    "nonemotional-perception",
    "nonemotional-reinforcement",
    "nonemotional-triggering",
    "nonemotional",
    "random",
    "random-interval",
)
COLUMNS = (  # (table4.csv column, header, decimals)
    ("emotion", "emotion", 2),
    ("energy", "energy", 2),
    ("collisions_pct", "collisions %", 2),
    ("events_pct", "controller runs, % of steps", 2),
)
OUTPUT = "compare.md"  # written into the default learner's run directory


def _progress(run: pathlib.Path) -> tuple[int, int, int]:
    """(periods every trial has closed, periods planned, steps per period), from the manifest and table4.md."""
    config = json.loads((run / "manifest.json").read_text())["config"]
    planned = config["steps"] // config["period"]
    # The report's first line says how far the run got: "# Table 4 (...): last half of N periods, ...".
    first = (run / "table4.md").read_text().splitlines()[0]
    closed = int(first.split("last half of ")[1].split(" periods")[0])
    return closed, planned, config["period"]


def _cell(value: float, decimals: int) -> str:
    return "—" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{decimals}f}"


def compare_markdown(literal_run: pathlib.Path, default_run: pathlib.Path) -> str:
    """The comparison as Markdown.

    Args:
        literal_run: the paper-literal learner's run directory; the paper's values are read from its table4.csv.
        default_run: the default learner's run directory.

    Returns:
        The table with its header sentence, each line ending in a newline.
    """
    literal = pd.read_csv(literal_run / "table4.csv").set_index("controller")
    default = pd.read_csv(default_run / "table4.csv").set_index("controller")
    (lit_closed, planned, period), (def_closed, _, _) = _progress(literal_run), _progress(default_run)
    per_100k = 100_000 / period
    lines = [
        f"Table 4, last half: the paper / the paper-literal learner ({literal_run.as_posix()}, {lit_closed} of "
        f"{planned} periods) / the default learner ({default_run.as_posix()}, {def_closed} of {planned} periods"
        f"{'' if def_closed == planned else ', unfinished'}). Deaths per 100,000 steps (the paper reports none).\n"
    ]
    headers = ["controller", *(header for _, header, _ in COLUMNS), "deaths per 100,000 steps"]
    lines += ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for controller in ORDER:
        cells = [controller]
        for column, _, decimals in COLUMNS:
            paper = literal.loc[controller, f"{column}_paper"] if controller in literal.index else float("nan")
            ours = [
                table.loc[controller, column] if controller in table.index else float("nan")
                for table in (literal, default)
            ]
            cells.append(" / ".join(_cell(value, decimals) for value in (paper, *ours)))
        deaths = [
            table.loc[controller, "deaths"] * per_100k if controller in table.index else float("nan")
            for table in (literal, default)
        ]
        cells.append("— / " + " / ".join(_cell(value, 1) for value in deaths))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    """Writes Table 4 three ways into the default learner's run directory (or --out)."""
    parser = argparse.ArgumentParser(prog="python -m khepera_emo.analysis.learners_compared", description=main.__doc__)
    parser.add_argument("literal", nargs="?", default="results/paper", help="the paper-literal learner's run")
    parser.add_argument("default", nargs="?", default="results/paper-v2", help="the default learner's run")
    parser.add_argument("--out", help=f"the file to write (default: DEFAULT/{OUTPUT})")
    args = parser.parse_args(argv)
    literal, default = pathlib.Path(args.literal), pathlib.Path(args.default)
    out = pathlib.Path(args.out) if args.out else default / OUTPUT
    out.write_text(compare_markdown(literal, default), encoding="utf-8")


if __name__ == "__main__":
    main()
