"""Table 4 three ways: the paper, the paper-literal learner (`results/paper/`) and the default learner (this run).

    .venv/bin/python results/paper-v2/compare.py > results/paper-v2/compare.md

Reads the two runs' `table4.csv` (written by `khepera-emo report`), so rerun `report` on both first. Each cell is
paper / paper-literal / default, the mean over trials of each trial's last-half mean; deaths are per 100,000 steps
(the paper reports none). A run that is unfinished says so in its `table4.md`, and so does the header here.
"""

from __future__ import annotations

import json
import math
import pathlib

import pandas as pd

HERE = pathlib.Path(__file__).resolve().parent
LITERAL = HERE.parent / "paper"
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


def _progress(run: pathlib.Path) -> tuple[int, int, int]:
    """(periods every trial has closed, periods planned, steps per period), from the manifest and table4.md."""
    config = json.loads((run / "manifest.json").read_text())["config"]
    planned = config["steps"] // config["period"]
    first = (run / "table4.md").read_text().splitlines()[0]  # "# Table 4 (...): last half of N periods, ..."
    closed = int(first.split("last half of ")[1].split(" periods")[0])
    return closed, planned, config["period"]


def _cell(value: float, decimals: int) -> str:
    return "—" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{decimals}f}"


def main() -> None:
    literal = pd.read_csv(LITERAL / "table4.csv").set_index("controller")
    default = pd.read_csv(HERE / "table4.csv").set_index("controller")
    (lit_closed, planned, period), (def_closed, _, _) = _progress(LITERAL), _progress(HERE)
    per_100k = 100_000 / period
    print(
        f"Table 4, last half: the paper / the paper-literal learner (results/paper, {lit_closed} of {planned} "
        f"periods) / the default learner (results/paper-v2, {def_closed} of {planned} periods"
        f"{'' if def_closed == planned else ', unfinished'}). Deaths per 100,000 steps (the paper reports none).\n"
    )
    headers = ["controller", *(header for _, header, _ in COLUMNS), "deaths per 100,000 steps"]
    print("| " + " | ".join(headers) + " |")
    print("|" + "---|" * len(headers))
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
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
