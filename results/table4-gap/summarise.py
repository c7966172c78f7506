"""The table4-gap sweep in one table: each mechanism beyond the paper against the paper's model, random and Table 4.

    .venv/bin/python results/table4-gap/summarise.py > results/table4-gap/summary.md

Per setting, the last half's mean over trials (`periods.last_half`) of the emotional controller (and of `random` at
the same triggers): the emotion statistic, energy, deaths per 100,000 steps, collisions % and the dominant-emotion
shares; the change of each from the baseline setting (the paper's model with the default learner). Where an
`inspect` of the setting's networks exists (`inspect/<setting directory name>/`): the fed robot's choices, the deaths
by the behaviour running and the share of deaths more than 1,000 steps after the last selection.
"""

from __future__ import annotations

import json
import pathlib

import pandas as pd
from scipy import stats

from khepera_emo.analysis.report import PAPER_TABLE4
from khepera_emo.runs.experiment import load_periods
from khepera_emo.runs.periods import last_half

HERE = pathlib.Path(__file__).resolve().parent
SHARES = ("happiness", "sadness", "anger", "neutral")


def setting_means(run: pathlib.Path) -> pd.DataFrame:
    periods = load_periods(run)  # a finished setting's parts before the whole sweep ends
    period = json.loads((run / "manifest.json").read_text())["config"]["period"]
    late = last_half(periods).groupby("controller").mean(numeric_only=True)
    late["deaths_per_100k"] = late["deaths"] * 100_000 / period
    # The dominant-emotion shares over the same periods (every trial has as many, so the mean over rows is the mean
    # over trials of each trial's mean).
    half = periods[periods.period > periods.period.max() // 2]
    shares = [f"dominant_{name}_pct" for name in SHARES]
    return late.join(half.groupby("controller")[shares].mean())


def inspected(directory: pathlib.Path) -> dict[str, str]:
    """The fed choice and the deaths of an inspect directory, as cells (empty when it has not been inspected)."""
    if not (directory / "inspect.csv").exists():
        return {"fed: avoid / seek / wall": "", "deaths by behaviour (avoid / seek / wall)": "", "> 1,000 steps": ""}
    situations = pd.read_csv(directory / "inspect.csv").set_index("situation")
    fed = situations.loc["fed"]
    deaths = pd.read_csv(directory / "deaths.csv")
    by = deaths.behaviour.value_counts()
    late = (deaths.run > 1_000).mean() if len(deaths) else float("nan")
    return {
        "fed: avoid / seek / wall": " / ".join(
            f"{fed[f'p_{b}']:.2f}" for b in ("avoid_obstacles", "seek_light", "wall_following")
        ),
        "deaths by behaviour (avoid / seek / wall)": " / ".join(
            str(int(by.get(b, 0))) for b in ("avoid_obstacles", "seek_light", "wall_following")
        ),
        "> 1,000 steps": f"{100 * late:.0f} %",
    }


def against_baseline(sweep: dict) -> list[str]:
    """Each setting's emotional controller against the baseline's, Welch over the trials' last-half means."""
    trials = {}
    for entry in sweep["settings"]:
        run = HERE / entry["dir"]
        period = json.loads((run / "manifest.json").read_text())["config"]["period"]
        late = last_half(load_periods(run))
        late = late[late.controller == "emotional"].copy()
        late["deaths"] *= 100_000 / period  # per 100,000 steps
        trials[entry["name"]] = late
    base = trials[sweep["settings"][0]["name"]]
    lines = [
        "| setting | emotion | energy | collisions % | deaths per 100,000 steps |",
        "|---|---|---|---|---|",
    ]
    for name, late in list(trials.items())[1:]:
        cells = []
        for column, digits in (("emotion", 3), ("energy", 3), ("collisions_pct", 2), ("deaths", 1)):
            p = stats.ttest_ind(late[column], base[column], equal_var=False).pvalue
            shown = "p < 0.001" if p < 0.001 else f"p = {p:.3f}"
            cells.append(f"{late[column].mean() - base[column].mean():+.{digits}f} ({shown})")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def main() -> None:
    sweep = json.loads((HERE / "sweep.json").read_text())
    rows, base = [], None
    for entry in sweep["settings"]:
        run = HERE / entry["dir"]
        if not (run / "periods.csv").exists() and not list((run / "parts").glob("*.csv")):
            continue
        late = setting_means(run)
        emotional, random = late.loc["emotional"], late.loc["random"]
        if base is None:
            base = emotional
        rows.append(
            {
                "setting": entry["name"],
                "emotion (random)": f"{emotional.emotion:+.3f} ({random.emotion:+.3f})",
                "Δ emotion": f"{emotional.emotion - base.emotion:+.3f}",
                "energy (random)": f"{emotional.energy:.3f} ({random.energy:.3f})",
                "Δ energy": f"{emotional.energy - base.energy:+.3f}",
                "deaths per 100,000 (random)": f"{emotional.deaths_per_100k:.1f} ({random.deaths_per_100k:.1f})",
                "collisions % (random)": f"{emotional.collisions_pct:.2f} ({random.collisions_pct:.2f})",
                "happy / sad / angry / neutral %": " / ".join(
                    f"{emotional[f'dominant_{name}_pct']:.0f}" for name in SHARES
                ),
                **inspected(HERE / "inspect" / pathlib.Path(entry["dir"]).name),
            }
        )
    paper = PAPER_TABLE4["emotional"]
    columns = list(rows[0]) if rows else []
    print("Last half, mean over 8 trials; the emotional controller (random at the same triggers in brackets); Δ: the")
    pacing = json.loads((HERE.parent / "oracle-150k" / "at-triggers-pacing" / "budget.json").read_text())
    oracle = pacing["budgets"]["oracle"]
    print(
        f"change from the baseline. The paper's Table 4 row: emotion {paper['emotion'][0]}, energy "
        f"{paper['energy'][0]}, collisions {paper['collisions_pct'][0]} %. The pacing oracle (results/oracle-150k/"
        f"at-triggers-pacing/): energy {oracle['mean_energy']:.3f}, {oracle['deaths_per_100k']:.2f} deaths per "
        f"100,000 steps, contact {oracle['contact_pct']:.2f} %.\n"
    )
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for row in rows:
        print("| " + " | ".join(row[c] for c in columns) + " |")
    print("\nThe emotional controller of each setting minus the baseline's, Welch over the 8 trials of each:\n")
    print("\n".join(against_baseline(sweep)))


if __name__ == "__main__":
    main()
