"""The learner-gap study's table (results/learner-gap, issue 52): each arm's learner, random and the pacing oracle.

An arm is one switch (or a pair) of the study, run as an experiment of the emotional controller and `random` in a
world (`results/learner-gap/<world>/<arm>/`), with the pacing oracle's budget at the same triggers beside it
(`<world>/oracle-<arm>/budget.json`). The table gives, per arm, the last half's energy, deaths per 100,000 steps,
emotion statistic and collisions % with 95 % CIs over trials, and how much of today's learner-to-oracle gap the arm
closes: share = (arm − today) / (today's oracle − today), in energy and in deaths, where "today" is the arm named
`today` of the same world (no switch). An arm may also be a baseline run of a modern learner (`khepera-emo
baseline`: SB3 DQN or PPO on Coordinate-v0, or PPO at the wheels), its controller in the learner's place.

    python -m khepera_emo.analysis.learner_gap results/learner-gap
"""

from __future__ import annotations

import json
import math
import pathlib
import sys

import numpy as np
import pandas as pd

from khepera_emo.analysis.report import confidence_interval
from khepera_emo.runs.experiment import load_periods
from khepera_emo.runs.periods import last_half

COMMAND = "python -m khepera_emo.analysis.learner_gap results/learner-gap --out results/learner-gap/table.md"
BASELINE = "today"  # the arm with no switch, against which each arm's share of the gap is measured
LEARNER, RANDOM = "emotional", "random"
COLUMNS = ("energy", "deaths_per_100k", "emotion", "collisions_pct")


def arm_statistics(run: pathlib.Path) -> dict[str, dict[str, tuple[float, float, int]]]:
    """{controller: {statistic: (mean, 95 % CI half-width, trials)}} over the last half of a finished arm's periods;
    deaths as deaths per 100,000 steps."""
    manifest = json.loads((run / "manifest.json").read_text())
    # Steps per period: an experiment's config, or a baseline's settings (a modern learner's arm, `gym.baseline`).
    period = (manifest.get("config") or manifest["settings"])["period"]
    per_trial = last_half(load_periods(run))
    per_trial["deaths_per_100k"] = per_trial["deaths"] / period * 100_000
    rows: dict[str, dict[str, tuple[float, float, int]]] = {}
    for controller, group in per_trial.groupby("controller", sort=False):
        rows[controller] = {c: (*confidence_interval(group[c].to_numpy()), len(group)) for c in COLUMNS}
    return rows


def oracle_statistics(directory: pathlib.Path) -> dict[str, float] | None:
    """The pacing oracle's last-half energy and deaths per 100,000 steps from a budget.json (pooled over its robots:
    a budget keeps no per-robot values), or None where it has not run."""
    path = directory / "budget.json"
    if not path.is_file():
        return None
    oracle = json.loads(path.read_text())["budgets"]["oracle"]
    energy, deaths = oracle["energy_by_period"], oracle["deaths_by_period"]
    emotion = oracle.get("emotion_by_period")  # recorded since the study began: None in an older budget
    half = len(energy) // 2
    return {
        "energy": float(np.mean(energy[half:])),
        "deaths_per_100k": float(np.mean(deaths[half:])),
        "emotion": float(np.mean(emotion[half:])) if emotion else float("nan"),
        "robots": oracle["robots"],
        "steps": oracle["steps"],
    }


def _share(value: float, today: float, bound: float) -> float:
    gap = bound - today
    return (value - today) / gap if gap and math.isfinite(gap) else float("nan")


def gap_table(world_dir: pathlib.Path) -> pd.DataFrame:
    """One row per finished arm of a world (and per controller: the learner and random), with the statistics, their
    CIs, the arm's own pacing oracle, and the learner's share of today's gap in energy and in deaths."""
    finished = (p for p in world_dir.iterdir() if (p / "periods.csv").is_file())
    arms = sorted(finished, key=lambda p: (p.name != BASELINE, p.name))  # today first, then by name
    today_oracle = oracle_statistics(world_dir / f"oracle-{BASELINE}")
    stats = {arm.name: arm_statistics(arm) for arm in arms}
    today = stats.get(BASELINE, {}).get(LEARNER)
    rows = []
    for arm, controllers in stats.items():
        oracle = oracle_statistics(world_dir / f"oracle-{arm}")
        for controller, values in controllers.items():
            row = {"arm": arm, "controller": controller, "trials": values["energy"][2]}
            for column in COLUMNS:
                row[column], row[f"{column}_ci"] = values[column][:2]
            row["oracle_energy"] = oracle["energy"] if oracle else float("nan")
            row["oracle_deaths_per_100k"] = oracle["deaths_per_100k"] if oracle else float("nan")
            row["oracle_emotion"] = oracle["emotion"] if oracle else float("nan")
            if controller != RANDOM and today and today_oracle:  # a learner: the paper's or a modern one
                for column in ("energy", "deaths_per_100k"):
                    row[f"share_{column}"] = _share(values[column][0], today[column][0], today_oracle[column])
            rows.append(row)
    return pd.DataFrame(rows)


def _cell(value: float, ci: float, digits: int) -> str:
    return "—" if not math.isfinite(value) else f"{value:.{digits}f} ± {ci:.{digits}f}"


def gap_markdown(table: pd.DataFrame, world: str) -> str:
    """The README's table of one world's arms."""
    lines = [
        f"| arm ({world}) | controller | trials | energy | deaths per 100,000 | emotion | collisions % "
        "| oracle energy / deaths / emotion | share of today's gap: energy / deaths |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for _, row in table.iterrows():
        share = "—"
        if row["controller"] != RANDOM and math.isfinite(row.get("share_energy", math.nan)):
            share = f"{row['share_energy']:+.2f} / {row['share_deaths_per_100k']:+.2f}"
        oracle = (
            "—"
            if not math.isfinite(row["oracle_energy"])
            else (
                f"{row['oracle_energy']:.3f} / {row['oracle_deaths_per_100k']:.2f} / "
                + ("—" if not math.isfinite(row["oracle_emotion"]) else f"{row['oracle_emotion']:+.3f}")
            )
        )
        lines.append(
            f"| {row['arm']} | {row['controller']} | {row['trials']} | {_cell(row['energy'], row['energy_ci'], 3)} "
            f"| {_cell(row['deaths_per_100k'], row['deaths_per_100k_ci'], 1)} "
            f"| {_cell(row['emotion'], row['emotion_ci'], 3)} "
            f"| {_cell(row['collisions_pct'], row['collisions_pct_ci'], 2)} | {oracle} | {share} |"
        )
    return "\n".join(lines) + "\n"


def study_markdown(root: pathlib.Path) -> str:
    """Every world's table under the study's directory, each under a heading naming its world."""
    parts = ["# learner-gap: the table of arms", "", f"Written by `{COMMAND}`.", ""]
    for world_dir in sorted(p for p in root.iterdir() if p.is_dir()):
        table = gap_table(world_dir)
        if len(table):
            parts += [f"## {world_dir.name}", "", gap_markdown(table, world_dir.name)]
    return "\n".join(parts)


def main(argv: list[str]) -> None:
    """Prints every world's table under the study's directory (default results/learner-gap), or writes it (--out)."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m khepera_emo.analysis.learner_gap", description=main.__doc__)
    parser.add_argument("root", nargs="?", default="results/learner-gap", help="the study's directory")
    parser.add_argument("--out", help="the Markdown file to write (e.g. results/learner-gap/table.md)")
    arguments = parser.parse_args(argv)
    root = pathlib.Path(arguments.root)
    if not root.is_dir():
        parser.error(f"root={str(root)!r}: expected the study's directory (one folder per world, its arms inside)")
    text = study_markdown(root)
    if arguments.out is None:
        print(text)
    else:
        from khepera_emo.runs.results import write_atomic

        write_atomic(pathlib.Path(arguments.out), text.encode())


if __name__ == "__main__":
    main(sys.argv[1:])
