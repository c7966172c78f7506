"""The fit's report (issue 36): fit.md and fit.csv from a fit's study (`runs/fit.py`).

fit.md sets the best feasible candidates' constants and five statistics beside the paper's emotional row, and says
in sentences what the issue asks of a fit: on which statistics the best lands within `fit.WITHIN_CIS` of the paper's
CIs and how near any candidate came on the others (`reach_line`); whether the food or the forager holds energy back,
and how often the learner starves beside the oracle and random (`supply_line`); whether two missed statistics pull
against each other (`trade_off_line`); which constant moves each missed statistic most, and whether its range
allows the paper's value (`lever_line`); and whether the best fits agree on their constants (`agreement_line`).
"""

from __future__ import annotations

import math
import os
import pathlib
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd

from khepera_emo.runs import results
from khepera_emo.runs.fit import (
    PAPER_ROW,
    PREDICTIONS_DIR,
    STUDY_STEPS,
    STUDY_TRIALS,
    WITHIN_CIS,
    FitSettings,
    best_fits,
    errors,
    open_study,
    scales,
)
from khepera_emo.runs.periods import STATISTICS, default_period
from khepera_emo.worlds import free_constant


def report_fit(directory: str | os.PathLike, say: Callable[[str], None]) -> None:
    """The `fit` command's report: fit.md and fit.csv (`write_fit_report`), then, once the best fits' predictions have
    run (their sweep in `fit.PREDICTIONS_DIR`), predictions.md and predictions.csv (`predictions.write_predictions`).

    Args:
        directory: the fit's directory.
        say: called with each text to print as soon as its files are written: fit.md's Markdown, the files written;
            then predictions.md's Markdown (after a blank line) and its files.

    Raises:
        FileNotFoundError: no fit in `directory`.
        ValueError: a fit.json today's validation refuses (named as its field), or predictions none of whose
            settings has started.
    """
    directory = pathlib.Path(directory)
    say(write_fit_report(directory))
    say(f"written: {directory}/fit.md, fit.csv")
    if (directory / PREDICTIONS_DIR / "sweep.json").is_file():
        from khepera_emo.analysis.predictions import write_predictions

        say("\n" + write_predictions(directory))
        say(f"written: {directory}/predictions.md, predictions.csv")


def write_fit_report(directory: str | os.PathLike, count: int = 5) -> str:
    """Writes fit.md (the best feasible candidates: their constants and five statistics beside the paper's) and fit.csv
    (every finished candidate) into the fit's directory; returns the Markdown."""
    import optuna

    directory = pathlib.Path(directory)
    study, settings = open_study(directory)
    trials = study.get_trials(states=(optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED))
    rows = [
        {
            "candidate": t.number,
            "state": t.state.name.lower(),
            "rejected": t.user_attrs.get("rejected", ""),
            "distance": t.value,
            **t.params,
            **{f"ours:{k}": v for k, v in t.user_attrs.get("statistics", {}).items()},
            **{f"margin:{k}": v for k, v in t.user_attrs.get("budget", {}).items() if k.startswith(("one", "three"))},
        }
        for t in trials
    ]
    results.write_atomic(directory / "fit.csv", pd.DataFrame(rows).to_csv(index=False, float_format="%.6g").encode())
    feasible = best_fits(study, count=len(study.trials))
    best = feasible.head(count)
    printed = " | ".join(f"{PAPER_ROW[s][0]:g} ± {PAPER_ROW[s][1]:g}" for s in STATISTICS)
    lines = [
        f"# The fit: {len(trials)} candidates finished ({sum(t.state.name == 'PRUNED' for t in trials)} pruned, "
        f"{sum('rejected' in t.user_attrs for t in trials)} of them rejected by the food budget before their run)",
        "",
        f"Fitted: {', '.join(settings.constants)}; each candidate {settings.trials} trials × {settings.steps:,} steps "
        "of the emotional controller; distance: the root mean square of each statistic's error over the paper's "
        "95 % CI (or its floor), so 1 is one CI off on average. Feasible: SPEC §2's two food-budget conditions hold."
        + (
            f" Below the study's scale of at least {STUDY_TRIALS} trials × {STUDY_STEPS:,} steps: a trial fit."
            if settings.trials < STUDY_TRIALS or settings.steps < STUDY_STEPS
            else ""
        ),
        "",
        "| candidate | distance | " + " | ".join(settings.constants) + " | " + " | ".join(STATISTICS) + " |",
        "|---" * (2 + len(settings.constants) + len(STATISTICS)) + "|",
        "| the paper | 0 | " + " | ".join("" for _ in settings.constants) + " | " + printed + " |",
    ]
    for row in best.to_dict("records"):
        values = " | ".join(f"{row[k]:.4g}" for k in settings.constants)
        error = errors({s: row[f"ours:{s}"] for s in STATISTICS})
        ours = " | ".join(f"{row[f'ours:{s}']:.3g} ({error[s]:+.1f})" for s in STATISTICS)
        lines.append(f"| {row['candidate']} | {row['distance']:.2f} | {values} | {ours} |")
    if len(best):
        lines += [
            "",
            "In parentheses: (ours − the paper's) over the paper's CI (or its floor).",
            "",
            reach_line(best.iloc[0], feasible),
        ]
        supply = supply_line(feasible, settings)
        if supply:
            lines += ["", supply]
        trade_off = trade_off_line(feasible)
        if trade_off:
            lines += ["", trade_off]
        levers = lever_line(feasible, settings.constants)
        if levers:
            lines += ["", levers]
    if len(best) > 1:
        lines += ["", agreement_line(best, settings.constants)]
    text = "\n".join(lines) + "\n"
    results.write_atomic(directory / "fit.md", text.encode())
    return text


def span(values: pd.Series, digits: int) -> str:
    """The range of some values as "min–max", each with `digits` decimals (a range in fit.md's sentences)."""
    return f"{values.min():.{digits}f}–{values.max():.{digits}f}"


def error_table(feasible: pd.DataFrame) -> pd.DataFrame:
    """Each candidate's |error| over the paper's CI (`errors`) per statistic, a row per candidate, indexed as
    `feasible`."""
    rows = [errors({s: row[f"ours:{s}"] for s in STATISTICS}) for _, row in feasible.iterrows()]
    return pd.DataFrame(rows, index=feasible.index, columns=list(STATISTICS)).abs()


def reach(feasible: pd.DataFrame) -> dict[str, tuple[float, int]]:
    """Per statistic, the nearest any of these (feasible, finished) candidates came to the paper's value: the
    smallest |error| over the paper's CI (`errors`), and which candidate came that near."""
    error = error_table(feasible)
    nearest = {}
    for statistic in STATISTICS:
        k = error[statistic].idxmin()
        nearest[statistic] = (float(error.loc[k, statistic]), int(feasible.loc[k, "candidate"]))
    return nearest


def reach_line(best: pd.Series, feasible: pd.DataFrame) -> str:
    """The issue's test of a fit as a sentence of fit.md: on which statistics the best candidate lands within
    `WITHIN_CIS` of the paper's CIs, and, for each statistic it misses, the nearest any feasible candidate came
    (a statistic none brings within reach is one no setting the fit tried reaches)."""
    error = errors({s: best[f"ours:{s}"] for s in STATISTICS})
    inside = [s for s in STATISTICS if abs(error[s]) <= WITHIN_CIS]
    missed = [s for s in STATISTICS if s not in inside]
    text = (
        f"The best candidate ({int(best.candidate)}) lands within {WITHIN_CIS:g} of the paper's CIs on "
        f"{len(inside)} of {len(STATISTICS)} statistics" + (f" ({', '.join(inside)})" if inside else "") + "."
    )
    if not missed:
        return text
    nearest = reach(feasible)
    parts = [f"{s} {nearest[s][0]:.1f} (candidate {nearest[s][1]})" for s in missed]
    never = [s for s in missed if nearest[s][0] > WITHIN_CIS]
    text += (
        f" The nearest any of the {len(feasible)} feasible candidates came on the others, in CIs: {', '.join(parts)}."
    )
    if never:
        text += f" No candidate tried brings {', '.join(never)} within {WITHIN_CIS:g} CIs."
    return text


def supply_line(feasible: pd.DataFrame, settings: FitSettings) -> str:
    """Whether the food supply or the forager holds energy back, as a sentence of fit.md: the fitted controller's
    energy in each feasible world beside what its food budget's coordinators kept in the same world (SPEC §2's
    privileged oracle and random, `budget.run_at_triggers`). Where the oracle keeps the paper's energy, the world's
    food allows it and the learner's foraging falls short; where it does not, the food budget itself caps energy.
    Empty where no candidate carries the oracle's energy."""
    rows = feasible.dropna(subset=["oracle_energy"])
    if not len(rows):
        return ""
    paper = PAPER_ROW["energy"][0]
    allowed = int((rows.oracle_energy >= paper).sum())

    text = (
        f"Energy beside the food budget's coordinators in the same {len(rows)} feasible worlds (each "
        f"{settings.budget_robots} robots × {settings.budget_steps:,} steps from a full battery): the fitted "
        f"controller kept {span(rows['ours:energy'], 2)}, the privileged oracle {span(rows.oracle_energy, 2)}, random "
        f"{span(rows.random_energy, 2)}. The oracle keeps at least the paper's {paper:g} in {allowed} of them"
    )
    if allowed == len(rows):
        text += ": in each, the food allows the paper's energy, and what falls short is the learner's foraging."
    elif allowed == 0:
        text += ": none of them feeds even the oracle that well, so there the food budget caps energy."
    else:
        text += ": in the others the food budget caps energy below the paper's."
    return text + follow_line(rows) + starvation_line(rows, settings)


def starvation_line(rows: pd.DataFrame, settings: FitSettings) -> str:
    """How often the fitted controller starves beside its food budget's coordinators, as a clause of `supply_line`:
    deaths per robot per 100,000 steps, the learner's over its last half, the oracle's and random's over their
    budget runs. Those start from a full battery, which undercounts their deaths against a steady state, so the
    learner's ratio to random here overstates the steady-state ratio: it is given as an upper bound, never as "about
    as often" (the steady-state ratio, from the fitted worlds' full runs, is predictions.md's). Empty where no
    candidate carries the coordinators' deaths (a study from before the budget kept them)."""
    needed = ["oracle_deaths_per_100k", "random_deaths_per_100k", "ours:deaths"]
    if not set(needed) <= set(rows.columns):
        return ""
    rows = rows.dropna(subset=needed)
    if not len(rows):
        return ""
    ours = rows["ours:deaths"] / default_period(settings.steps) * 100_000  # deaths per period → per 100,000 steps

    random_mean = rows.random_deaths_per_100k.mean()
    if random_mean <= 0:
        verdict = "random did not starve in its budget runs, so they say nothing of how well the learner forages"
    else:
        ratio = ours.mean() / random_mean
        verdict = (
            f"the learner dies {ratio:.2f}× as often as random on the means, which overstates the steady-state ratio "
            "(random's runs start full, so undercount its deaths; predictions.md gives it at steady state)"
        )
    return (
        f" Deaths per robot per 100,000 steps in the same worlds: the learner {span(ours, 1)} over its last half, "
        f"random {span(rows.random_deaths_per_100k, 1)} and the oracle {span(rows.oracle_deaths_per_100k, 1)} over "
        f"their budget runs (which start from a full battery, so undercount): {verdict}."
    )


def follow_line(rows: pd.DataFrame) -> str:
    """How closely the learner's energy follows the oracle's across worlds, as a clause of `supply_line`: the least
    squares line through them, and the oracle's energy at which that line reaches the paper's. A slope well below 1
    says a richer supply lifts the learner little. Empty below 3 worlds, or where the oracle's energy does not vary."""
    if len(rows) < 3 or rows.oracle_energy.nunique() < 2:
        return ""
    slope, intercept = np.polyfit(rows.oracle_energy, rows["ours:energy"], 1)
    r = rows.oracle_energy.corr(rows["ours:energy"])
    text = (
        f" Across them the learner's energy follows the oracle's as {intercept:.3f} + {slope:.2f} × the oracle's "
        f"(r = {r:+.2f})"
    )
    if slope <= 0:
        return text + ", so no richer supply on this line lifts it to the paper's."
    needed = (PAPER_ROW["energy"][0] - intercept) / slope
    return (
        text
        + f": the paper's {PAPER_ROW['energy'][0]:g} would need an oracle at {needed:.2f}"
        + (", more than a full battery." if needed > 1 else ".")
    )


def agreement(best: pd.DataFrame, constants: tuple[str, ...]) -> dict[str, float]:
    """How far the best fits (`best_fits`) spread: each fitted constant's range over them as a share of its
    allowed range (on its sampling scale: log where the constant is sampled on a log scale), and each statistic's
    range over them in the paper's CIs (`paper.scales`). Small shares say the fits agree on a constant; a large
    one with small statistics' spreads says the row does not pin that constant down."""
    spread = {}
    for key in constants:
        units = [free_constant(key).unit(float(v)) for v in best[key]]
        spread[key] = max(units) - min(units)
    scale = scales()
    for statistic in STATISTICS:
        column = best[f"ours:{statistic}"]
        spread[statistic] = float(column.max() - column.min()) / scale[statistic]
    return spread


def agreement_line(best: pd.DataFrame, constants: tuple[str, ...]) -> str:
    """`agreement` as a sentence of fit.md."""
    spread = agreement(best, constants)
    shares = ", ".join(f"{key} {100 * spread[key]:.0f} %" for key in constants)
    cis = ", ".join(f"{statistic} {spread[statistic]:.1f}" for statistic in STATISTICS)
    return (
        f"Do the {len(best)} best fits agree? Each constant's spread over them, as a share of its allowed range: "
        f"{shares}. Each statistic's spread, in the paper's CIs: {cis}."
    )


def trade_off(feasible: pd.DataFrame, first: str, second: str) -> dict[str, float | int]:
    """How two statistics pull against each other over the feasible candidates: their correlation, and, for each
    of the two, the candidate nearest the paper on it and how far that candidate is on the other.

    Returns:
        {"r": Pearson's r of the two statistics' values over the candidates (nan for fewer than 3),
        f"{first}_candidate": the candidate nearest on `first`, f"{first}": its |error| there and f"{first}_other":
        its |error| on `second` (both in the paper's CIs), and the same three for `second`}.
    """
    error = error_table(feasible)
    r = feasible[f"ours:{first}"].corr(feasible[f"ours:{second}"]) if len(feasible) >= 3 else float("nan")
    out: dict[str, float | int] = {"r": float(r)}
    for name, other in ((first, second), (second, first)):
        k = error[name].idxmin()
        out[f"{name}_candidate"] = int(feasible.loc[k, "candidate"])
        out[name], out[f"{name}_other"] = float(error.loc[k, name]), float(error.loc[k, other])
    return out


def trade_off_line(feasible: pd.DataFrame) -> str:
    """For each pair of statistics that no feasible candidate brings within `WITHIN_CIS` (`reach`), whether they
    pull against each other, as a sentence of fit.md: their correlation over the candidates, and how far the
    candidate nearest on each is on the other. A pair that moves together, with each one's nearest candidate far on
    the other, is a trade-off of the worlds the fit chose among, not a shortfall of one candidate; a correlation
    alone does not show that, so the line gives both. Empty where fewer than two statistics are out of reach."""
    nearest = reach(feasible)
    never = [s for s in STATISTICS if nearest[s][0] > WITHIN_CIS]
    parts = []
    for i, first in enumerate(never):
        for second in never[i + 1 :]:
            pull = trade_off(feasible, first, second)
            sides = [
                f"the nearest on {name} (candidate {pull[f'{name}_candidate']}, {pull[name]:.1f} CIs off) is "
                f"{pull[f'{name}_other']:.1f} CIs off on {other}"
                for name, other in ((first, second), (second, first))
            ]
            parts.append(
                f"{first} and {second}: r = {pull['r']:+.2f} over the {len(feasible)} feasible candidates; "
                + "; ".join(sides)
            )
    if not parts:
        return ""
    return "Out of reach together? " + ". ".join(parts) + "."


def lever(feasible: pd.DataFrame, statistic: str, constants: tuple[str, ...]) -> dict[str, Any] | None:
    """The fitted constant a statistic follows most over the feasible candidates, and where a line through them
    brings the statistic within `WITHIN_CIS` of the paper's value (from the side the candidates lie on).

    Each constant is taken on its sampling scale (`FreeConstant.unit`: 0 its low end, 1 its high end, log where it
    is sampled so), and the line is least squares. A line says what one constant would do with the others as the
    candidates had them; it is a hypothesis for the next run, not a prediction.

    Returns:
        {"key": the constant, "r": Pearson's r, "unit": where the line comes within reach (outside [0, 1]: beyond
        the range; nan where the line is flat), "value": that place in the constant's units, and "others": each other
        statistic's error over the paper's CI that its own line on the same constant gives there}; None where no
        fitted constant varies over the candidates, or the statistic does not.
    """
    units = {key: feasible[key].map(lambda v, key=key: free_constant(key).unit(float(v))) for key in constants}
    ours = feasible[f"ours:{statistic}"]
    r = {key: u.corr(ours) for key, u in units.items() if u.nunique() > 1 and ours.nunique() > 1}
    if not r:
        return None
    key = max(r, key=lambda k: abs(r[k]))
    slope, intercept = np.polyfit(units[key], ours, 1)
    paper, side = PAPER_ROW[statistic][0], np.sign(ours.mean() - PAPER_ROW[statistic][0])
    unit = (paper + side * WITHIN_CIS * scales()[statistic] - intercept) / slope if slope else math.nan
    others = {}
    if math.isfinite(unit):
        at = {s: float(np.polyval(np.polyfit(units[key], feasible[f"ours:{s}"], 1), unit)) for s in STATISTICS}
        others = {s: error for s, error in errors(at).items() if s != statistic}
    value = free_constant(key).extrapolated(unit)
    return {"key": key, "r": float(r[key]), "unit": float(unit), "value": value, "others": others}


def lever_line(feasible: pd.DataFrame, constants: tuple[str, ...]) -> str:
    """For each statistic no feasible candidate brings within `WITHIN_CIS` (`reach`), the constant that moves it
    most and what the line along it says (`lever`), as a sentence of fit.md: within the constant's range, the fit
    could go there and the other statistics' lines say what it would cost; beyond it, no allowed value of that
    constant reaches the paper's. Empty below 3 feasible candidates or where every statistic is within reach."""
    if len(feasible) < 3:
        return ""
    nearest = reach(feasible)
    parts = []
    for statistic in (s for s in STATISTICS if nearest[s][0] > WITHIN_CIS):
        found = lever(feasible, statistic, constants)
        if found is None:
            parts.append(f"{statistic} follows no fitted constant (over these candidates, none varies, or it does not)")
            continue
        constant = free_constant(found["key"])
        text = f"{statistic} follows {found['key']} most (r = {found['r']:+.2f})"
        if not math.isfinite(found["unit"]):
            parts.append(text + ", and not along a line")
            continue
        where = "within" if -1e-9 <= found["unit"] <= 1 + 1e-9 else "beyond"  # a line's rounding at an end is in
        costs = ", ".join(f"{other} {error:+.1f}" for other, error in found["others"].items())
        parts.append(
            f"{text}: its line comes within {WITHIN_CIS:g} CIs at {found['value']:.3g}, {where} the range "
            f"({constant.low:g}–{constant.high:g}), where the other statistics' lines give, in CIs: {costs}"
        )
    if not parts:
        return ""
    return (
        f"What would bring them within reach? Along the fitted constant each follows most over the {len(feasible)} "
        "feasible candidates (a least-squares line on its sampling scale; a hypothesis, not a prediction): "
        + "; ".join(parts)
        + "."
    )
