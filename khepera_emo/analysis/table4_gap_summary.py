"""The table4-gap sweep in one table: each mechanism beyond the paper against the paper's model, random and Table 4.

Per setting, the last half's mean over trials (`periods.last_half`) of the emotional controller (and of `random` at
the same triggers): the emotion statistic, energy, deaths per 100,000 steps, collisions % and the dominant-emotion
shares; the change of each from the baseline setting (the paper's model with the default learner). Where an
`inspect` of the setting's networks exists (`inspect/<setting directory name>/`): the fed robot's choices, the deaths
by the behaviour running and the share of deaths more than 1,000 steps after the last selection. Then each setting's
emotional controller against the baseline's (Welch over trials).

    python -m khepera_emo.analysis.table4_gap_summary results/table4-gap   # writes results/table4-gap/summary.md
"""

from __future__ import annotations

import argparse
import json
import pathlib

import pandas as pd
from scipy import stats

from khepera_emo.analysis.ledger import p_text
from khepera_emo.runs.experiment import load_periods
from khepera_emo.runs.paper_table import PAPER_TABLE4
from khepera_emo.runs.periods import last_half

SHARES = ("happiness", "sadness", "anger", "neutral")
BEHAVIOURS = ("avoid_obstacles", "seek_light", "wall_following")
INSPECTED = ("fed: avoid / seek / wall", "deaths by behaviour (avoid / seek / wall)", "> 1,000 steps")
OUTPUT = "summary.md"


def _period(run: pathlib.Path) -> int:
    return json.loads((run / "manifest.json").read_text())["config"]["period"]


def setting_means(run: pathlib.Path) -> pd.DataFrame:
    """Per controller: the last half's means over trials, deaths per 100,000 steps and the dominant-emotion shares."""
    periods = load_periods(run)  # a finished setting's parts before the whole sweep ends
    late = last_half(periods).groupby("controller").mean(numeric_only=True)
    late["deaths_per_100k"] = late["deaths"] * 100_000 / _period(run)
    # The dominant-emotion shares over the same periods (every trial has as many, so the mean over rows is the mean
    # over trials of each trial's mean); `last_half` keeps only Table 4's statistics.
    half = periods[periods.period > periods.period.max() // 2]
    shares = [f"dominant_{name}_pct" for name in SHARES]
    return late.join(half.groupby("controller")[shares].mean())


def inspected(directory: pathlib.Path) -> dict[str, str]:
    """The fed choice and the deaths of an inspect directory, as cells (empty when it has not been inspected)."""
    if not (directory / "inspect.csv").exists():
        return dict.fromkeys(INSPECTED, "")
    fed = pd.read_csv(directory / "inspect.csv").set_index("situation").loc["fed"]
    deaths = pd.read_csv(directory / "deaths.csv")
    by = deaths.behaviour.value_counts()
    late = (deaths.run > 1_000).mean() if len(deaths) else float("nan")
    cells = (
        " / ".join(f"{fed[f'p_{b}']:.2f}" for b in BEHAVIOURS),
        " / ".join(str(int(by.get(b, 0))) for b in BEHAVIOURS),
        f"{100 * late:.0f} %",
    )
    return dict(zip(INSPECTED, cells, strict=True))


def against_baseline(sweep_dir: pathlib.Path, sweep: dict) -> list[str]:
    """Each setting's emotional controller against the baseline's, Welch over the trials' last-half means."""
    trials = {}
    for entry in sweep["settings"]:
        run = sweep_dir / entry["dir"]
        late = last_half(load_periods(run))
        late = late[late.controller == "emotional"].copy()
        late["deaths"] *= 100_000 / _period(run)  # per 100,000 steps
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
            cells.append(f"{late[column].mean() - base[column].mean():+.{digits}f} ({p_text(p)})")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def summary_markdown(sweep_dir: pathlib.Path, oracle_dir: pathlib.Path) -> str:
    """The sweep's summary as Markdown.

    Args:
        sweep_dir: the table4-gap sweep's directory (its sweep.json, settings/ and inspect/).
        oracle_dir: the pacing oracle's budget directory, whose energy, deaths and contact the header quotes.

    Returns:
        The header, the table of settings and the Welch table, each line ending in a newline.
    """
    sweep = json.loads((sweep_dir / "sweep.json").read_text())
    rows, base = [], None
    for entry in sweep["settings"]:
        run = sweep_dir / entry["dir"]
        if not (run / "periods.csv").exists() and not list((run / "parts").glob("*.csv")):
            continue  # a setting not yet begun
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
                **inspected(sweep_dir / "inspect" / pathlib.Path(entry["dir"]).name),
            }
        )
    paper = PAPER_TABLE4["emotional"]
    oracle = json.loads((oracle_dir / "budget.json").read_text())["budgets"]["oracle"]
    columns = list(rows[0]) if rows else []
    lines = [
        "Last half, mean over 8 trials; the emotional controller (random at the same triggers in brackets); Δ: the",
        f"change from the baseline. The paper's Table 4 row: emotion {paper['emotion'][0]}, energy "
        f"{paper['energy'][0]}, collisions {paper['collisions_pct'][0]} %. The pacing oracle ({oracle_dir.as_posix()}/"
        f"): energy {oracle['mean_energy']:.3f}, {oracle['deaths_per_100k']:.2f} deaths per "
        f"100,000 steps, contact {oracle['contact_pct']:.2f} %.\n",
        "| " + " | ".join(columns) + " |",
        "|" + "---|" * len(columns),
        *("| " + " | ".join(row[c] for c in columns) + " |" for row in rows),
        "\nThe emotional controller of each setting minus the baseline's, Welch over the 8 trials of each:\n",
        *against_baseline(sweep_dir, sweep),
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    """Writes the table4-gap sweep's summary into its directory (or --out)."""
    parser = argparse.ArgumentParser(prog="python -m khepera_emo.analysis.table4_gap_summary", description=main.__doc__)
    parser.add_argument("sweep", nargs="?", default="results/table4-gap", help="the sweep's directory")
    parser.add_argument(
        "--oracle", default="results/oracle-150k/at-triggers-pacing", help="the pacing oracle's budget directory"
    )
    parser.add_argument("--out", help=f"the file to write (default: SWEEP/{OUTPUT})")
    args = parser.parse_args(argv)
    sweep = pathlib.Path(args.sweep)
    out = pathlib.Path(args.out) if args.out else sweep / OUTPUT
    out.write_text(summary_markdown(sweep, pathlib.Path(args.oracle)), encoding="utf-8")


if __name__ == "__main__":
    main()
