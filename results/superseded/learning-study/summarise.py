"""One table of every round and every setting of the learning study (results/superseded/learning-study*/).

    .venv/bin/python results/superseded/learning-study/summarise.py > results/superseded/learning-study/summary.md

Per setting: the last half's mean over trials (`periods.last_half`) of the emotion statistic, energy, deaths per
period and collisions % for the emotional controller and for `random` at the same triggers (every setting ran both),
with the periods' length. The oracle rows come from `khepera-emo budget` (results/oracle-150k/).
"""

from __future__ import annotations

import json
import pathlib

import pandas as pd

from khepera_emo.runs.periods import last_half

RESULTS = pathlib.Path(__file__).resolve().parents[1]
ROUNDS = (
    ("1", "learning-study"),
    ("2", "learning-study-2"),
    ("2, replicate", "learning-study-2-stay-seed2"),
    ("2, replicate", "learning-study-2-drift-stay-seed3"),
    ("3M", "learning-study-3m"),
    ("4", "learning-study-4"),
)
ORACLES = ("at-triggers", "at-triggers-pacing", "at-triggers-seek-when-fed", "at-triggers-search-when-fed")


def setting_rows(round_name: str, directory: pathlib.Path) -> list[dict]:
    sweep = json.loads((directory / "sweep.json").read_text())
    rows = []
    for entry in sweep["settings"]:
        run = directory / entry["dir"]
        manifest = json.loads((run / "manifest.json").read_text())
        periods = pd.read_csv(run / "periods.csv")
        late = last_half(periods).groupby("controller")[["emotion", "energy", "deaths", "collisions_pct"]].mean()
        config = manifest["config"]
        emotional, random = late.loc["emotional"], late.loc["random"]
        per_100k = 100_000 / config["period"]  # deaths are counted per period
        rows.append(
            {
                "round": round_name,
                "setting": f"{directory.name}/{entry['name']}",
                "scale": f"{config['trials']} × {config['steps']:,}, seed {config['seed']}",
                "emotion": f"{emotional.emotion:+.3f} ({random.emotion:+.3f})",
                "energy": f"{emotional.energy:.3f} ({random.energy:.3f})",
                "Δ energy": f"{emotional.energy - random.energy:+.3f}",
                "deaths per 100,000 steps": f"{per_100k * emotional.deaths:.1f} ({per_100k * random.deaths:.1f})",
                "collisions %": f"{emotional.collisions_pct:.2f} ({random.collisions_pct:.2f})",
            }
        )
    return rows


def oracle_rows() -> list[str]:
    lines = [
        "| oracle (`khepera-emo budget`, 150,000 steps) | mean E | deaths per 100,000 steps |",
        "|---|---|---|",
    ]
    for name in ORACLES:
        path = RESULTS / "oracle-150k" / name / "budget.json"
        if not path.exists():
            continue
        budget = json.loads(path.read_text())
        for who, measured in budget["budgets"].items():
            label = name if who == "oracle" else f"{name}: random at the same triggers"
            lines.append(f"| {label} | {measured['mean_energy']:.3f} | {measured['deaths_per_100k']:.2f} |")
    return lines


def main() -> None:
    rows = [row for name, directory in ROUNDS for row in setting_rows(name, RESULTS / directory)]
    columns = list(dict.fromkeys(key for row in rows for key in row))
    print("Last half, mean over trials; each cell: emotional (random at the same triggers).\n")
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for row in rows:
        print("| " + " | ".join(str(row.get(column, "")) for column in columns) + " |")
    print()
    print("\n".join(oracle_rows()))


if __name__ == "__main__":
    main()
