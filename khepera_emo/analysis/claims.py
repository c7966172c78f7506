"""A run's (or a sweep setting's) verdicts as one row: the ledger's claims that a sweep's table prints (1, 3 and 5),
and two criteria of ours beside the paper's. One source for the sweep's table (`sweep_report`) and the report's
sentences on our criteria (`report`); the paper's claims themselves are judged in `ledger`, once.

The row, from each trial's last-half means (`periods.last_half`) — "start" is each trial's first tenth of its
periods (at least one):
    event: the ledger's claim 1 (event triggering cuts decisions without loss), with the ratio of the triggering
        rates and its 95 % CI (delta method on the log of the ratio of the two pooled means, Welch's degrees of
        freedom; paper ≈ 6) and the energy difference, event − interval.
    collisions: the ledger's claim 5 (the emotional controller collides less than each other paper controller),
        with the difference against the closest other (the one whose test decides).
    learn: the ledger's claim 3 (every paper controller better in its last half than at its start and than the
        random coordinator at its own triggers, in energy and in collisions), its four parts' p-values apart
        (`learn_<part>_p`), and beside it each controller's change from its start against random's own change
        (`learn_beyond_random_<statistic>_p`): a coordinator that does not learn also changes from its start (its
        full charge, a start-up transient), and this separates learning from that.
    feeds: the learning issue's criterion for a learner that learns to feed (not one of the paper's claims) — the
        emotional controller's last-half energy exceeds random's by more than `margins.feeds_energy` (0.10) and its
        deaths are below `margins.feeds_deaths` (half) of random's: Welch, one-sided, each at p < 0.01 (FEEDS_ALPHA).
    objective: learns its objective, per paper controller (`objective/<controller>`) — its last-half emotion statistic
        (the paper's "good measure of its overall performance", §3.5) is above the random coordinator's at its own
        triggers and above its own first tenth, Welch p < 0.01 each (OBJECTIVE_ALPHA); energy and collisions are
        reported beside it, not judged.
A claim whose controllers the run lacks is "undecided" ("needs random" for learn without the random coordinator).
"""

from __future__ import annotations

import math

import pandas as pd

from khepera_emo.analysis import evidence as evidence_lib
from khepera_emo.analysis import ledger
from khepera_emo.analysis.evidence import baseline_of
from khepera_emo.analysis.ledger import LEARN_PARTS, p_text
from khepera_emo.analysis.significance import largest, welch
from khepera_emo.runs import sweep as sweep_lib
from khepera_emo.runs.periods import STATISTICS

FEEDS_ALPHA = 0.01  # the learning issue's criterion: Welch p < 0.01
OBJECTIVE_ALPHA = 0.01  # "learns its objective": Welch p < 0.01 against random and against its own start
_BY_NUMBER = {spec.number: spec for spec in ledger.CLAIMS}
_EVENT_VALUES = {  # the row's names of claim 1's numbers
    "event_ratio": "ratio",
    "event_ratio_low": "ratio_low",
    "event_ratio_high": "ratio_high",
    "event_energy_diff": "energy_diff",
    "event_energy_ci": "energy_ci",
    "event_events_pct": "event_events_pct",
    "interval_events_pct": "interval_events_pct",
}

__all__ = ["LEARN_PARTS", "baseline_of", "claim_lines", "claim_verdicts", "p_text"]


def claim_verdicts(periods: pd.DataFrame, margins: sweep_lib.Margins) -> dict[str, float | str]:
    """The row of one run's (or one sweep setting's) periods (see the module's docstring).

    Args:
        periods: one row per controller, trial and period (`experiment.load_periods`), over the periods every
            trial has closed.
        margins: the claims' margins.

    Returns:
        event_*, collisions_*, learn_* (verdicts, differences, CI half-widths, p-values), objective/*, feeds_*,
        `paper_controllers` (how many of the five the run has) and "controller/statistic" means.
    """
    ev = evidence_lib.from_periods(periods)
    row: dict[str, float | str] = {"paper_controllers": len(ev.paper_controllers())}

    event = ledger.judge(_BY_NUMBER[1], ev, margins)
    row["event"], row["event_p"] = event.verdict, event.p
    for name, value in _EVENT_VALUES.items():
        row[name] = event.values.get(value, math.nan)
    if "emotional" in ev.late and "nonemotional-triggering" in ev.late:
        pair = welch(ev.late["emotional"].energy, ev.late["nonemotional-triggering"].energy, shift=margins.energy)
        row["event_pair_energy_diff"], row["event_pair_energy_ci"], row["event_pair_p"] = pair

    collisions = ledger.judge(_BY_NUMBER[5], ev, margins)
    row["collisions"], row["collisions_p"] = collisions.verdict, collisions.p
    row["collisions_closest"] = collisions.values.get("closest", "")
    row["collisions_diff"] = collisions.values.get("diff", math.nan)
    row["collisions_ci"] = collisions.values.get("ci", math.nan)

    learn = ledger.judge(_BY_NUMBER[3], ev, margins)
    row["learn"] = "needs random" if "random" in learn.missing else learn.verdict
    row["learn_p"] = learn.p
    for part in LEARN_PARTS:
        row[f"learn_{part}_p"] = learn.values.get(f"{part}_p", math.nan)
    for statistic in ("energy", "collisions"):
        row[f"learn_beyond_random_{statistic}_p"] = learn.values.get(f"beyond_random_{statistic}_p", math.nan)
    row["learn_baselines"] = learn.values.get("baselines", "")

    for c in ev.paper_controllers():
        row.update(_objective(c, ev, baseline_of(c, list(ev.late))))
    row.update(_feeds(ev, margins))
    for statistic in STATISTICS:
        for c, late in ev.late.items():
            row[f"{c}/{statistic}"] = float(late[statistic].mean())
    return row


def _objective(controller: str, ev: evidence_lib.Evidence, baseline: str | None) -> dict[str, float | str]:
    """ "Learns its objective" for one paper controller (see the module's docstring), as `objective/<controller>*`
    entries: the verdict, its p (the larger of the two tests), each test's difference and p, and the energy and
    collisions differences against the same random coordinator beside them."""
    key = f"objective/{controller}"
    if baseline is None:
        return {key: "needs random"}
    late, random, first = ev.late[controller], ev.late[baseline], ev.start(controller)
    emotion_random, _, p_random = welch(late.emotion, random.emotion)
    emotion_start, _, p_start = welch(late.emotion.to_numpy(), first.emotion.to_numpy())
    p = largest([p_random, p_start])
    verdict = "undecided" if math.isnan(p) else ("holds" if p < OBJECTIVE_ALPHA else "does not hold")
    return {
        key: verdict,
        f"{key}_p": p,
        f"{key}_baseline": baseline,
        f"{key}_emotion_random": emotion_random,
        f"{key}_emotion_random_p": p_random,
        f"{key}_emotion_start": emotion_start,
        f"{key}_emotion_start_p": p_start,
        f"{key}_energy_random": welch(late.energy, random.energy)[0],
        f"{key}_collisions_random": welch(late.collisions_pct, random.collisions_pct)[0],
    }


def _feeds(ev: evidence_lib.Evidence, margins: sweep_lib.Margins) -> dict[str, float | str]:
    """The feeds verdict (see the module's docstring) from the last-half rows of each controller."""
    if "emotional" not in ev.late or "random" not in ev.late or "deaths" not in ev.late["random"]:
        return {"feeds": "needs emotional and random"}
    learner, random = ev.late["emotional"], ev.late["random"]
    energy, energy_ci, energy_p = welch(learner.energy, random.energy, shift=-margins.feeds_energy)
    # H0: deaths ≥ feeds_deaths × random's, i.e. feeds_deaths · d_random − d_learner ≤ 0.
    _, _, deaths_p = welch(margins.feeds_deaths * random.deaths.to_numpy(), learner.deaths.to_numpy())
    random_deaths = float(random.deaths.mean())
    p = largest([energy_p, deaths_p])
    verdict = "undecided" if math.isnan(p) else ("holds" if p < FEEDS_ALPHA else "does not hold")
    return {
        "feeds": verdict,
        "feeds_p": p,
        "feeds_energy_diff": energy,
        "feeds_energy_ci": energy_ci,
        "feeds_energy_p": energy_p,
        "feeds_deaths_ratio": float(learner.deaths.mean()) / random_deaths if random_deaths > 0 else math.nan,
        "feeds_deaths_p": deaths_p,
    }


def claim_lines(periods: pd.DataFrame, margins: sweep_lib.Margins) -> list[str]:
    """Our two criteria beside the paper's claims (objective, feeds), as sentences for a run's report, each with its
    numbers; the paper's claims are the ledger's (`ledger.ledger`)."""
    row = claim_verdicts(periods, margins)
    paper = [c for c in periods.controller.unique() if f"objective/{c}_p" in row]
    lines = []
    if paper:
        held = [c for c in paper if row[f"objective/{c}"] == "holds"]
        cells = "; ".join(
            f"{c} {row[f'objective/{c}']} (emotion {row[f'objective/{c}_emotion_random']:+.3f} vs "
            f"{row[f'objective/{c}_baseline']}, {p_text(row[f'objective/{c}_emotion_random_p'])}, "
            f"{row[f'objective/{c}_emotion_start']:+.3f} vs its start, "
            f"{p_text(row[f'objective/{c}_emotion_start_p'])}; "
            f"beside it energy {row[f'objective/{c}_energy_random']:+.3f}, collisions "
            f"{row[f'objective/{c}_collisions_random']:+.2f} % vs {row[f'objective/{c}_baseline']})"
            for c in paper
        )
        lines.append(
            f"Learns its objective (last-half emotion above the random coordinator's at the same triggers and above "
            f"its own first tenth, Welch p < {OBJECTIVE_ALPHA} each): {len(held)} of {len(paper)} — {cells}."
        )
    if row["feeds"] not in ("needs emotional and random",):
        lines.append(
            f"Feeds (the learning issue's criterion, not the paper's: the emotional controller's energy more than "
            f"{margins.feeds_energy} above random's, its deaths below {margins.feeds_deaths} of random's, p < "
            f"{FEEDS_ALPHA}): {row['feeds']} ({p_text(row['feeds_p'])}; energy − random's "
            f"{row['feeds_energy_diff']:+.3f} ± {row['feeds_energy_ci']:.3f}, {p_text(row['feeds_energy_p'])}; deaths "
            f"{row['feeds_deaths_ratio']:.2f}× random's, {p_text(row['feeds_deaths_p'])})."
        )
    return lines
