"""Screening the free constants (issue 36, step 2): Morris elementary effects of every free constant on the emotional
controller's five Table 4 statistics, with SALib.

`write_screening` draws a Morris sample over the free constants (`worlds.FREE_CONSTANTS`, each in the unit interval of
its range, on a log scale where it says so) and writes it as a sweep file of explicit settings (`sweep.py`): one
setting per point, each an experiment of the emotional controller alone. `khepera-emo sweep` runs it — resumable like
any sweep — and `analyse_screening` reads each point's last-half means (mean over its trials) and gives, per
statistic and constant, Morris's μ* (the mean absolute elementary effect, in the statistic's units per whole range of
the constant), its bootstrap 95 % CI, μ and σ. A constant moves a statistic when the lower end of its μ* CI is above
the noise floor and μ* is at least a tenth of the largest μ* for that statistic.

The **noise floor** is the μ* that a constant with no effect at all would show. μ* is a mean of absolute values, so
it is never 0, and a CI that excludes 0 says nothing. Each point's statistics are means over a few trials. Their
standard error SE (the trials' spread, median over the points) makes an elementary effect of a null constant
N(0, √2·SE/Δ), with Δ the Morris step in the unit range. Its mean absolute value is √(2/π)·√2·SE/Δ = 2·SE/(√π·Δ).

The sample's units (`morris.json`) are kept beside the sweep: SALib's analysis needs the very points it drew, not the
rounded values the settings hold.
"""

from __future__ import annotations

import json
import math
import pathlib
import warnings
from typing import Any

import numpy as np
import pandas as pd

from khepera_emo.config import DEFAULT_LEARNER
from khepera_emo.runs import results
from khepera_emo.runs.paper_table import scales
from khepera_emo.runs.periods import STATISTICS, default_period, last_half
from khepera_emo.runs.sweep import explicit_sweep_text
from khepera_emo.worlds import FIT_BASE, FREE_CONSTANTS, FreeConstant

MORRIS_FILE = "morris.json"
SWEEP_FILE = "screening.toml"
CONTROLLER = "emotional"
RELEVANT_SHARE = 0.1  # a constant moves a statistic when its μ* is at least this share of the largest μ* (and its
# CI's lower end is above the noise floor, the module's docstring)
KEPT_PER_STATISTIC = 2  # the fit's constants: the surest movers of each statistic (`kept_constants`)


def _problem(constants: tuple[FreeConstant, ...]) -> dict[str, Any]:
    """SALib's problem: each constant in the unit interval of its range."""
    return {"num_vars": len(constants), "names": [c.key for c in constants], "bounds": [[0.0, 1.0]] * len(constants)}


def screening_sweep_text(
    units: np.ndarray,
    constants: tuple[FreeConstant, ...],
    trials: int,
    steps: int,
    seed: int,
    learner: str = DEFAULT_LEARNER,
) -> str:
    """The sweep file of a Morris sample: one explicit setting per point (p000, p001, …), every other value at the
    fit's base (`worlds.FIT_BASE`); the emotional controller alone, one batch per point.

    Args:
        units: (points, constants) the sample in units of each constant's range.
        constants: the free constants, in the sample's column order.
        trials, steps, seed: each point's scale and seed.
        learner: the named learner.
    """
    width = max(3, len(str(len(units) - 1)))
    points = [
        (f"p{index:0{width}d}", {c.key: c.value(float(u)) for c, u in zip(constants, row, strict=True)})
        for index, row in enumerate(units)
    ]
    comment = "Morris screening of the free constants (khepera_emo/runs/screening.py): one setting per point."
    return explicit_sweep_text(comment, [CONTROLLER], trials, steps, seed, learner, FIT_BASE, points)


def write_screening(
    out: str | pathlib.Path,
    trajectories: int = 5,
    levels: int = 4,
    trials: int = 4,
    steps: int = 500_000,
    seed: int = 1,
    sample_seed: int = 36,
    constants: tuple[FreeConstant, ...] = FREE_CONSTANTS,
) -> pathlib.Path:
    """Draws the Morris sample and writes `screening.toml` (the sweep) and `morris.json` (the sample) into `out`.

    Args:
        out: the study's directory (created); the sweep runs in `out/sweep`.
        trajectories: Morris's r: each gives len(constants) + 1 points.
        levels: Morris's p, the grid's levels per constant.
        trials, steps: each point's trials and steps (issue 36: at least 4 × 500,000, where the learner has learned).
        seed: the runs' seed (every point's robots share it: their differences are the constants').
        sample_seed: the Morris sample's seed.
        constants: the constants screened.

    Returns:
        The sweep file's path.

    Raises:
        ValueError: fewer than 2 trajectories, levels or trials (the analysis needs them), or steps that are not a
            multiple of 100.
    """
    from SALib.sample import morris as morris_sample

    for name, value in (("trajectories", trajectories), ("levels", levels), ("trials", trials)):
        if not isinstance(value, int) or value < 2:
            raise ValueError(f"{name}={value!r}: expected an integer >= 2")
    default_period(steps, option="steps")
    problem = _problem(constants)
    units = morris_sample.sample(problem, N=trajectories, num_levels=levels, seed=sample_seed)
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    text = screening_sweep_text(units, constants, trials, steps, seed)
    record = {
        "problem": problem,
        "levels": levels,
        "trajectories": trajectories,
        "sample_seed": sample_seed,
        "units": units.tolist(),
        "constants": [dict(c.__dict__) for c in constants],
    }
    results.write_atomic(out / MORRIS_FILE, json.dumps(record, indent=2).encode())
    results.write_atomic(out / SWEEP_FILE, text.encode())
    return out / SWEEP_FILE


def point_statistics(sweep_dir: str | pathlib.Path) -> pd.DataFrame:
    """Each finished point's last-half means of the five statistics (and deaths), mean over its trials, with each
    mean's standard error over the trials (`se:<statistic>`), in the sample's order; a point not finished yet is a
    row of NaN."""
    from khepera_emo.runs.experiment import load_periods
    from khepera_emo.runs.sweep import read_sweep_dir

    sweep_dir = pathlib.Path(sweep_dir)
    _, manifest = read_sweep_dir(sweep_dir)
    rows = []
    for entry in manifest["settings"]:
        if not entry["name"].startswith("p"):
            continue  # the sweep's baseline (the fit's base alone: today's world)
        run = sweep_dir / entry["dir"]
        row: dict[str, Any] = {"point": entry["name"]}
        finished = (run / "periods.csv").is_file() or any((run / "parts").glob("*.csv"))
        if finished:  # a point is one batch: its part is written when it ends (periods.csv when the sweep does)
            periods = load_periods(run)
            config = json.loads((run / "manifest.json").read_text())["config"]
            if int(periods["period"].max()) == config["steps"] // config["period"]:
                late = last_half(periods)
                late = late[late.controller == CONTROLLER]
                row |= {name: float(late[name].mean()) for name in (*STATISTICS, "deaths") if name in late}
                row["trials"] = len(late)
                # The standard error of each mean over the point's trials: what the noise floor is made of.
                row |= {f"se:{name}": float(late[name].std(ddof=1) / math.sqrt(len(late))) for name in STATISTICS}
        rows.append(row)
    return pd.DataFrame(rows).sort_values("point", ignore_index=True)


def analyse_screening(study: str | pathlib.Path, sweep_dir: str | pathlib.Path | None = None) -> pd.DataFrame:
    """Morris's indices of every constant on every statistic, over the points run so far (whole trajectories only).

    Args:
        study: the directory `write_screening` wrote (morris.json).
        sweep_dir: the sweep's directory (default `study/sweep`).

    Returns:
        One row per (statistic, constant): mu_star, mu_star_conf (the half-width of its bootstrap 95 % CI), mu,
        sigma, share (μ* over the largest μ* of that statistic), noise_floor (the μ* of a constant with no effect;
        0 where the points carry no standard errors), moves (the rule of the module's docstring), and the
        trajectories used.

    Raises:
        FileNotFoundError: no morris.json in `study`.
        ValueError: no whole trajectory finished yet.
    """
    from SALib.analyze import morris as morris_analyze

    study = pathlib.Path(study)
    record = json.loads((study / MORRIS_FILE).read_text())
    problem, units = record["problem"], np.asarray(record["units"])
    per = problem["num_vars"] + 1
    points = point_statistics(sweep_dir or study / "sweep")
    done = points[list(STATISTICS)].notna().all(axis=1).to_numpy()
    whole = [t for t in range(len(units) // per) if done[t * per : (t + 1) * per].all()]
    if not whole:
        raise ValueError(f"{study}: no Morris trajectory has finished all its {per} points yet")
    rows = np.concatenate([np.arange(t * per, (t + 1) * per) for t in whole])
    delta = record["levels"] / (2 * (record["levels"] - 1))  # SALib's Morris step, in the unit range
    table = []
    for statistic in STATISTICS:
        y = points[statistic].to_numpy()[rows]
        se = points[f"se:{statistic}"].to_numpy()[rows] if f"se:{statistic}" in points else np.zeros(len(rows))
        floor = 2.0 * float(np.nanmedian(se)) / (math.sqrt(math.pi) * delta)
        with warnings.catch_warnings():
            # One trajectory has one effect per constant: no σ and no CI (SALib divides by zero); they read NaN.
            warnings.simplefilter("ignore", RuntimeWarning)
            indices = morris_analyze.analyze(
                problem,
                units[rows],
                y,
                num_levels=record["levels"],
                num_resamples=1000,
                seed=36,
                print_to_console=False,
            )
        if len(whole) < 2:
            indices["mu_star_conf"] = np.full(len(indices["mu_star"]), math.nan)
            indices["sigma"] = np.full(len(indices["mu_star"]), math.nan)
        largest = float(np.max(indices["mu_star"])) or math.nan
        for k, name in enumerate(problem["names"]):
            mu_star, conf = float(indices["mu_star"][k]), float(indices["mu_star_conf"][k])
            table.append(
                {
                    "statistic": statistic,
                    "constant": name,
                    "mu_star": mu_star,
                    "mu_star_conf": conf,
                    "mu": float(indices["mu"][k]),
                    "sigma": float(indices["sigma"][k]),
                    "share": mu_star / largest,
                    "noise_floor": floor,
                    "moves": bool(mu_star - conf > floor and mu_star >= RELEVANT_SHARE * largest),  # NaN CI: False
                    "trajectories": len(whole),
                }
            )
    return pd.DataFrame(table)


def kept_constants(indices: pd.DataFrame, per_statistic: int = KEPT_PER_STATISTIC) -> list[str]:
    """The constants a fit of the emotional row should move: for each statistic, the `per_statistic` constants that
    move it (`moves`) with the largest lower end of μ*'s CI, counted in the paper's CIs of that statistic
    (`paper_table.scales`) — so that each statistic has its surest movers and the fit has few constants.

    Against the paper's tight CIs (0.01 in emotion and energy), every constant moves some statistic by several of
    them over its range; "matters to the objective" cannot prune, so the rule keeps the few surest per statistic.

    Returns:
        The kept constants, in the order of `worlds.FREE_CONSTANTS`.
    """
    scale = scales("emotional")
    low = (indices.mu_star - indices.mu_star_conf.fillna(indices.mu_star)) / indices.statistic.map(scale)
    ranked = indices.assign(low=low)[indices.moves]
    kept = set()
    for _, group in ranked.groupby("statistic"):
        kept |= set(group.sort_values("low", ascending=False).constant.head(per_statistic))
    return [c.key for c in FREE_CONSTANTS if c.key in kept]


def screening_markdown(indices: pd.DataFrame, points: pd.DataFrame) -> str:
    """The screening's table: one row per constant, one column per statistic (μ* ± its CI, bold where it moves the
    statistic), and a last column naming the statistics it moves."""
    constants = list(dict.fromkeys(indices.constant))
    header = "| constant | " + " | ".join(STATISTICS) + " | shown to move |"
    lines = [header, "|---" * (len(STATISTICS) + 2) + "|"]
    for name in constants:
        cells, moved = [], []
        for statistic in STATISTICS:
            row = indices[(indices.constant == name) & (indices.statistic == statistic)].iloc[0]
            cell = f"{row.mu_star:.3g} ± {row.mu_star_conf:.2g}"
            cells.append(f"**{cell}**" if row.moves else cell)
            if row.moves:
                moved.append(statistic)
        lines.append(f"| `{name}` | " + " | ".join(cells) + f" | {', '.join(moved) or 'none shown'} |")
    floors = indices.drop_duplicates("statistic").set_index("statistic").noise_floor
    lines.append("| noise floor (no effect) | " + " | ".join(f"{floors[s]:.3g}" for s in STATISTICS) + " | |")
    finished = int(points[list(STATISTICS)].notna().all(axis=1).sum())
    trajectories = int(indices.trajectories.iloc[0])
    lines += [
        "",
        f"μ* ± the half-width of its bootstrap 95 % CI, in each statistic's units per whole range of the constant; "
        "bold: the constant moves the statistic (its CI's lower end above the noise floor, the μ* of a constant with "
        f"no effect given the points' trial-to-trial standard errors, and μ* ≥ {RELEVANT_SHARE:g} of the statistic's "
        "largest). "
        f"{trajectories} Morris trajectories ({finished} of {len(points)} points finished). "
        "'none shown' is not 'no effect': a μ* with a wide CI (a few trajectories, an effect that depends on the "
        "other constants: large σ) may still move a statistic by several of the paper's CIs.",
    ]
    if trajectories < 2:
        lines.append("One trajectory is one elementary effect per constant: no CI yet, and no verdict on what moves.")
    else:
        kept = kept_constants(indices)
        lines += [
            "",
            f"The fit's constants by `kept_constants` (for each statistic the {KEPT_PER_STATISTIC} that move it with "
            f"the largest lower end of μ*'s CI, in the paper's CIs): {', '.join(f'`{k}`' for k in kept) or 'none'}.",
        ]
    return "\n".join(lines)


def write_screening_report(study: str | pathlib.Path) -> str:
    """Writes screening.md, screening.csv (the indices) and points.csv (each point's statistics) into `study`;
    returns the Markdown."""
    study = pathlib.Path(study)
    indices = analyse_screening(study)
    points = point_statistics(study / "sweep")
    record = json.loads((study / MORRIS_FILE).read_text())
    units = pd.DataFrame(record["units"], columns=[f"unit:{n}" for n in record["problem"]["names"]])
    results.write_atomic(study / "screening.csv", indices.to_csv(index=False, float_format="%.6g").encode())
    joined = pd.concat([points, units.iloc[: len(points)]], axis=1)
    results.write_atomic(study / "points.csv", joined.to_csv(index=False, float_format="%.6g").encode())
    text = "# Morris screening of the free constants: the emotional controller's Table 4 statistics\n\n"
    text += screening_markdown(indices, points) + "\n"
    results.write_atomic(study / "screening.md", text.encode())
    return text
