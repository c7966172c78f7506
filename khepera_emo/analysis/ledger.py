"""The ledger: every claim of the paper (§3.6, §3.7) as one small judge, in one registry (docs/model.md §10).

Each judge reads an `evidence.Evidence` and returns its parts, each a test with its own verdict. The report, each
run's `claims.csv`, the README's ledger and the table of docs/model.md §10 all render from `CLAIMS`. Every claim is
judged three times, on three kinds of evidence:
    - the run: its trials' last-half means (and its periods, for the tests that need them);
    - the paper's own Table 4 (`evidence.table4`): a test that the paper's numbers fail where the paper says the
      claim holds does not encode the claim, unless docs/model.md §10 says why the paper overstated (the
      `overstated` of its entry); a claim Table 4 has no data for is undecided there, and says so;
    - the null control (`evidence.null_control`): the random coordinator at each learner's triggers in its place. A
      claim the null control passes is about the mechanism (triggering, the world), not about learning.

A part of a claim is directional (Welch or paired, one-sided), a non-inferiority (one-sided with the margin), or an
equivalence ("no significant difference": two one-sided tests within the margin, TOST, Schuirmann 1987). A
directional part holds when its p < 0.025 (its 95 % CI lies on the claimed side) and otherwise does not hold. An
equivalence holds when its TOST p < 0.025, does not hold when the two differ (two-sided Welch p < 0.05), and is
undecided when neither: the data can tell the difference from neither zero nor the margin. A claim holds when every
part holds, does not hold when a part does not, and is undecided otherwise, or when the evidence lacks the
controllers or the data it needs; its p is the largest of its parts'. The margins are `sweep.Margins`, from Table 4
by the rule of docs/model.md §10.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import pathlib
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from khepera_emo.analysis import evidence as evidence_lib
from khepera_emo.analysis.evidence import Evidence, baseline_of
from khepera_emo.analysis.significance import contrast, different, largest, paired, ratio_ci, tost, welch
from khepera_emo.compared_controllers import CONTROLLERS
from khepera_emo.config import BEHAVIOURS, DOMINANT_NAMES
from khepera_emo.runs.statistics import CAUSE_NAMES
from khepera_emo.runs.sweep import Margins

ALPHA = 0.025  # one-sided: a part holds exactly when its 95 % CI excludes the other side (beyond the margin)
HOLDS, FAILS, UNDECIDED = "holds", "does not hold", "undecided"
NEGATIVE = ("sadness", "fear", "anger")  # the adverse dominant emotions of claim 8 (negative valence, Table 2)
PAPER_SCALE = "khepera-emo experiment --preset paper"  # decides every claim about the paper's five controllers
CLAIMS_SCALE = "khepera-emo experiment --preset claims"  # decides the claims that need the controllers beyond them
TABLE4_HAS_NO = "Table 4 gives each controller's last-half means only"
TASK_MEASURES = ("energy", "collisions", "deaths")
PAPER_FIVE = tuple(
    c for c in CONTROLLERS if CONTROLLERS[c].paper
)  # Table 3's five, in the registry's order  # claims 10 and 11's task measures beside the emotion statistic


def p_text(value: float) -> str:
    """A p-value for a sentence or a table cell: "p = 0.042", "p < 0.001", or "p: none" when no test could be made."""
    if math.isnan(value):
        return "p: none"
    return "p < 0.001" if value < 0.001 else f"p = {value:.3f}"


@dataclasses.dataclass(frozen=True)
class Part:
    """One test of a claim: what it compares, its verdict, its p and its numbers as text."""

    label: str
    verdict: str
    p: float
    text: str


def _directional_verdict(p: float) -> str:
    return UNDECIDED if math.isnan(p) else (HOLDS if p < ALPHA else FAILS)


def above(label: str, a: np.ndarray, b: np.ndarray, shift: float = 0.0, digits: int = 3) -> Part:
    """a above b (Welch, one-sided); with shift m > 0, a not below b by m or more (non-inferiority)."""
    d, half, p = welch(a, b, shift=shift)
    margin = f", margin {shift:.{digits}f}" if shift else ""
    return Part(label, _directional_verdict(p), p, f"{label} {d:+.{digits}f} ± {half:.{digits}f}{margin} ({p_text(p)})")


def paired_above(label: str, after: np.ndarray, before: np.ndarray, digits: int = 3) -> Part:
    """after above before, trial by trial (paired, one-sided)."""
    d, half, p = paired(after, before)
    return Part(label, _directional_verdict(p), p, f"{label} {d:+.{digits}f} ± {half:.{digits}f} ({p_text(p)})")


def equivalent(label: str, a: np.ndarray, b: np.ndarray, margin: float, digits: int = 3) -> Part:
    """a and b within ±margin (TOST); does not hold where they differ (two-sided Welch p < 0.05)."""
    d, half, p = tost(a, b, margin)
    p_different = different(a, b)
    if math.isnan(p):
        verdict = UNDECIDED
    elif p < ALPHA:
        verdict = HOLDS
    else:
        verdict = FAILS if p_different < 2 * ALPHA else UNDECIDED
    text = (
        f"{label} {d:+.{digits}f} ± {half:.{digits}f} within ±{margin:.{digits}f} (TOST {p_text(p)}; "
        f"differ: {p_text(p_different)})"
    )
    return Part(label, verdict, p, text)


def worst(parts: Sequence[Part]) -> Part:
    """The part that decides: a failing one (of largest p) if any, else the first that cannot be made, else the one
    of largest p (as `combined` decides: one part that does not hold makes the claim not hold)."""
    return max(
        parts,
        key=lambda part: (part.verdict == FAILS, math.isnan(part.p), part.p if not math.isnan(part.p) else 0.0),
    )


def combined(verdicts: Sequence[str]) -> str:
    """A claim's verdict from its parts': holds if all hold; does not hold if any does not; else undecided."""
    if not verdicts:
        return UNDECIDED
    if FAILS in verdicts:
        return FAILS
    return HOLDS if all(v == HOLDS for v in verdicts) else UNDECIDED


@dataclasses.dataclass(frozen=True)
class Outcome:
    """What a judge found in one evidence.

    Attributes:
        parts: its tests; the verdict is theirs combined (`combined`).
        missing: what the evidence lacks to judge it (controllers, or data); non-empty makes it undecided.
        partial: for a claim about every paper controller (3, 12), those the evidence lacks: a part that does not
            hold still refutes it, but parts that all hold leave it undecided, for the controllers not seen.
        task: the task measures' verdicts beside it (claims 10 and 11), by measure.
        note: numbers beside the parts (an effect size, a ratio), as text.
        values: the numbers the sweep's table prints (`claims.claim_verdicts`), by name.
    """

    parts: tuple[Part, ...] = ()
    missing: tuple[str, ...] = ()
    partial: tuple[str, ...] = ()
    task: dict[str, Part] = dataclasses.field(default_factory=dict)
    note: str = ""
    values: dict[str, float | str] = dataclasses.field(default_factory=dict)

    @property
    def verdict(self) -> str:
        if self.missing:
            return UNDECIDED
        verdict = combined([part.verdict for part in self.parts])
        return UNDECIDED if self.partial and verdict == HOLDS else verdict

    @property
    def p(self) -> float:
        return math.nan if self.missing else largest([part.p for part in self.parts])

    @property
    def effect(self) -> str:
        return "; ".join(filter(None, [*(part.text for part in self.parts), self.note]))


def _lacks(ev: Evidence, *controllers: str) -> Outcome | None:
    """An undecided outcome naming the controllers the evidence lacks; None when it has them all."""
    missing = ev.missing(*controllers)
    where = " (not in Table 4)" if ev.source == evidence_lib.PAPER else ""
    return Outcome(missing=(", ".join(missing) + where,)) if missing else None


# --- the judges, one per claim ----------------------------------------------------------------------------------


def _event(ev: Evidence, m: Margins) -> Outcome:
    """1: the event-triggered paper controllers trigger less often, and lose nothing beyond the margins.

    The verdict needs all five (pooled means of a subset would be another comparison); the decisions' ratio and the
    energy difference (`values`, the sweep's table) are given whenever both kinds of trigger are there.
    """
    paper = ev.paper_controllers()
    event = [ev.late[c] for c in paper if CONTROLLERS[c].triggering == "event"]
    interval = [ev.late[c] for c in paper if CONTROLLERS[c].triggering == "interval"]
    if not (event and interval):
        return _lacks(ev, *PAPER_FIVE)
    e, i = pd.concat(event), pd.concat(interval)
    if not e.events_pct.mean() > 0:  # a short run's last half can hold no event trigger
        return Outcome(missing=("an event trigger in the last half (the run is too short to tell)",))
    ratio = float(i.events_pct.mean() / e.events_pct.mean())
    low, high = ratio_ci(i.events_pct, e.events_pct)
    energy, energy_ci, _ = welch(e.energy, i.energy)
    values = {
        "ratio": ratio,
        "ratio_low": low,
        "ratio_high": high,
        "event_events_pct": float(e.events_pct.mean()),
        "interval_events_pct": float(i.events_pct.mean()),
        "energy_diff": energy,
        "energy_ci": energy_ci,
    }
    if lacks := _lacks(ev, *PAPER_FIVE):
        return dataclasses.replace(lacks, values=values)
    parts = (
        above("interval − event events %", i.events_pct, e.events_pct, digits=2),
        above("event − interval emotion", e.emotion, i.emotion, shift=m.same_emotion),
        above("event − interval energy", e.energy, i.energy, shift=m.energy),
        above("interval − event collisions %", i.collisions_pct, e.collisions_pct, shift=m.same_collisions, digits=2),
    )
    note = f"{ratio:.1f}× fewer decisions (95 % CI {low:.1f}–{high:.1f}×; paper ≈ 6×)"
    return Outcome(parts, note=note, values=values)


def _triggering_collides_more(ev: Evidence, m: Margins) -> Outcome:
    """2: non-emotional triggering collides more than the emotional controller."""
    if lacks := _lacks(ev, "emotional", "nonemotional-triggering"):
        return lacks
    late = ev.late
    return Outcome(
        (above("collisions %", late["nonemotional-triggering"].collisions_pct, late["emotional"].collisions_pct, 0, 2),)
    )


LEARN_PARTS = {  # the learn claim's parts: (statistic)_(against what), with the label the sweep's table gives each
    "energy_start": "energy vs start",
    "energy_random": "vs random",
    "collisions_start": "collisions vs start",
    "collisions_random": "vs random",
}


def _learn(ev: Evidence, m: Margins) -> Outcome:
    """3: every paper controller better in energy and collisions in its last half than at its start and than the
    random coordinator at its own triggers."""
    paper = ev.paper_controllers()
    if not paper:
        return Outcome(missing=("a paper controller",))
    if ev.periods is None:
        return Outcome(missing=(f"each trial's start and the random coordinators ({TABLE4_HAS_NO})",))
    if "random" not in ev.late:
        return Outcome(missing=("random",))
    found: dict[str, list[Part]] = {part: [] for part in LEARN_PARTS}
    beyond: dict[str, list[float]] = {"energy": [], "collisions": []}
    for c in paper:
        late, start = ev.late[c], ev.start(c)
        random = ev.late[baseline_of(c, list(ev.late))]
        random_start = ev.start(baseline_of(c, list(ev.late)))
        found["energy_start"].append(paired_above(f"{c} energy vs start", late.energy, start.energy))
        found["energy_random"].append(above(f"{c} energy vs random", late.energy, random.energy))
        found["collisions_start"].append(
            paired_above(f"{c} collisions vs start", start.collisions_pct, late.collisions_pct, 2)
        )
        found["collisions_random"].append(
            above(f"{c} collisions vs random", random.collisions_pct, late.collisions_pct, digits=2)
        )
        change = late.energy.to_numpy() - start.energy.to_numpy()
        random_change = random.energy.to_numpy() - random_start.energy.to_numpy()
        beyond["energy"].append(welch(change, random_change)[2])
        change = late.collisions_pct.to_numpy() - start.collisions_pct.to_numpy()
        random_change = random.collisions_pct.to_numpy() - random_start.collisions_pct.to_numpy()
        beyond["collisions"].append(welch(random_change, change)[2])
    parts = tuple(worst(found[part]) for part in LEARN_PARTS)
    values: dict[str, float | str] = {f"{part}_p": worst(found[part]).p for part in LEARN_PARTS}
    unseen = tuple(ev.missing(*PAPER_FIVE))
    values.update({f"beyond_random_{s}_p": largest(ps) for s, ps in beyond.items()})
    values["baselines"] = ", ".join(f"{c}: {baseline_of(c, list(ev.late))}" for c in paper)
    interval = any(CONTROLLERS[c].triggering == "interval" for c in paper)
    unmatched = " (the interval-triggered against `random`: no `random-interval` ran)"
    note = (
        f"beside it, each controller's change from its start against random's own change: energy "
        f"{p_text(values['beyond_random_energy_p'])}, collisions {p_text(values['beyond_random_collisions_p'])}"
        f"{unmatched if interval and 'random-interval' not in ev.late else ''}"
    )
    return Outcome(parts, partial=unseen, note=note, values=values)


def _triggering_main_factor(ev: Evidence, m: Margins) -> Outcome:
    """4: the emotional controller collides less than the non-emotional one, and swapping its trigger alone accounts
    for at least half of that advantage."""
    if lacks := _lacks(ev, "emotional", "nonemotional-triggering", "nonemotional"):
        return lacks
    emotional, swapped = ev.late["emotional"].collisions_pct, ev.late["nonemotional-triggering"].collisions_pct
    nonemotional = ev.late["nonemotional"].collisions_pct
    advantage = above("non-emotional − emotional collisions %", nonemotional, emotional, digits=2)
    share, half, p = contrast([swapped, nonemotional, emotional], [1.0, -0.5, -0.5])
    main = Part(
        "the trigger swap's rise − ½ the advantage",
        _directional_verdict(p),
        p,
        f"the trigger swap's rise − ½ the advantage {share:+.2f} ± {half:.2f} % ({p_text(p)})",
    )
    rises = {
        c.removeprefix("nonemotional-"): welch(ev.late[c].collisions_pct, emotional)[0]
        for c in ("nonemotional-perception", "nonemotional-reinforcement", "nonemotional-triggering")
        if c in ev.late
    }
    note = "each swap's rise: " + ", ".join(f"{c} {v:+.2f}" for c, v in rises.items())
    return Outcome((advantage, main), note=note)


def _collides_least(ev: Evidence, m: Margins) -> Outcome:
    """5: the emotional controller collides less than each of the other four paper controllers."""
    others = [c for c in CONTROLLERS if CONTROLLERS[c].paper and c != "emotional"]
    if lacks := _lacks(ev, "emotional", *others):
        return lacks
    emotional = ev.late["emotional"].collisions_pct
    parts = tuple(
        above(f"{c} − emotional collisions %", ev.late[c].collisions_pct, emotional, digits=2) for c in others
    )
    closest = others[parts.index(worst(parts))]  # the one whose test is weakest decides the verdict
    diff, half, _ = welch(emotional, ev.late[closest].collisions_pct)
    return Outcome(parts, values={"closest": closest, "diff": diff, "ci": half})


def _no_difference(other: str, with_task: bool) -> Callable[[Evidence, Margins], Outcome]:
    """6 and 7: the emotional controller and `other` equivalent in emotion and collisions; for the reinforcement (7),
    the sensation reinforcement also above in energy and distance."""

    def judge(ev: Evidence, m: Margins) -> Outcome:
        if lacks := _lacks(ev, "emotional", other):
            return lacks
        mine, theirs = ev.late["emotional"], ev.late[other]
        parts = [
            equivalent("emotional − other emotion", mine.emotion, theirs.emotion, m.same_emotion),
            equivalent("collisions %", mine.collisions_pct, theirs.collisions_pct, m.same_collisions, 2),
        ]
        if with_task:
            parts.append(above("sensation − emotion reinforcement energy", theirs.energy, mine.energy))
            parts.append(above("distance", theirs.distance, mine.distance, digits=2))
        return Outcome(tuple(parts))

    return judge


def _trigger_rates(periods: pd.DataFrame, controller: str) -> tuple[np.ndarray, np.ndarray] | None:
    """Each trial's last-half triggers per step while its dominant emotion is adverse (sadness, fear, anger) and
    while it is not (happiness or none); None when the run did not count triggers by the dominant emotion."""
    columns = [c for c in periods.columns if c.startswith("triggers_by_")]
    if not columns:
        return None
    n_periods = int(periods["period"].max())
    late = periods[(periods["period"] > n_periods // 2) & (periods.controller == controller)]
    adverse, other = [], []
    causes = [f"triggers_{cause}" for cause in CAUSE_NAMES]
    for _, trial in late.groupby("trial"):
        # A period's steps: its triggers over its share of steps with a trigger (every period has the same length).
        triggered = trial[causes].to_numpy().sum(axis=1)
        some = (trial.events_pct > 0).to_numpy()
        if not some.any():  # no trigger in the trial's last half (a short run): it says nothing here
            adverse.append(math.nan)
            other.append(math.nan)
            continue
        period_steps = float(np.median(100.0 * triggered[some] / trial.events_pct.to_numpy()[some]))
        steps = {e: trial[f"dominant_{e}_pct"].sum() / 100.0 * period_steps for e in DOMINANT_NAMES}
        fired = {e: trial[[c for c in columns if c.endswith(f"_in_{e}")]].to_numpy().sum() for e in DOMINANT_NAMES}
        bad = [e for e in DOMINANT_NAMES if e in NEGATIVE]
        good = [e for e in DOMINANT_NAMES if e not in NEGATIVE]
        in_bad, in_good = sum(steps[e] for e in bad), sum(steps[e] for e in good)
        adverse.append(sum(fired[e] for e in bad) / in_bad if in_bad > 0 else math.nan)
        other.append(sum(fired[e] for e in good) / in_good if in_good > 0 else math.nan)
    return np.array(adverse), np.array(other)


def _adverse(ev: Evidence, m: Margins) -> Outcome:
    """8: the emotional controller triggered more often while an adverse emotion dominates."""
    if lacks := _lacks(ev, "emotional"):
        return lacks
    rates = _trigger_rates(ev.periods, "emotional") if ev.periods is not None else None
    if rates is None:
        what = TABLE4_HAS_NO if ev.periods is None else "in runs made since issue 37"
        return Outcome(missing=(f"the triggers counted by the dominant emotion ({what})",))
    part = paired_above("adverse − other triggers per 100 steps", rates[0] * 100, rates[1] * 100, 2)
    return Outcome((part,))


def _run_lengths(periods: pd.DataFrame, controller: str) -> dict[str, np.ndarray]:
    """Each trial's mean run of each behaviour over the last half: the steps it drove over its selections (NaN for a
    behaviour never selected there)."""
    n_periods = int(periods["period"].max())
    late = periods[(periods["period"] > n_periods // 2) & (periods.controller == controller)]
    lengths: dict[str, list[float]] = {b: [] for b in BEHAVIOURS}
    for _, trial in late.groupby("trial"):
        for b in BEHAVIOURS:
            selections = trial[f"selections_{b}"].to_numpy(dtype=float)
            steps = np.nansum(trial[f"run_length_{b}"].to_numpy(dtype=float) * selections)
            lengths[b].append(steps / selections.sum() if selections.sum() > 0 else math.nan)
    return {b: np.array(v) for b, v in lengths.items()}


def _goal_runs_shorter(ev: Evidence, m: Margins) -> Outcome:
    """9: the emotional controller's runs of avoid obstacles and of seek light shorter than wall following's."""
    if lacks := _lacks(ev, "emotional"):
        return lacks
    recorded = ev.periods is not None and all(
        f"{kind}_{b}" in ev.periods for kind in ("selections", "run_length") for b in BEHAVIOURS
    )
    if not recorded:
        what = TABLE4_HAS_NO if ev.periods is None else "the run did not record them"
        return Outcome(missing=(f"the behaviours' selections and run lengths ({what})",))
    runs = _run_lengths(ev.periods, "emotional")
    wall = runs["wall_following"]
    parts = tuple(paired_above(f"wall following − {b} run, steps", wall, runs[b], 0) for b in BEHAVIOURS[:2])
    return Outcome(parts)


def _all_emotions_poor(ev: Evidence, m: Margins) -> Outcome:
    """10: the all-emotions controller below the emotional one in the emotion statistic; the task measures beside."""
    if lacks := _lacks(ev, "emotional", "all-emotions"):
        return lacks
    mine, theirs = ev.late["emotional"], ev.late["all-emotions"]
    task = {
        "energy": above("emotional − all-emotions energy", mine.energy, theirs.energy),
        "collisions": above("all-emotions − emotional collisions %", theirs.collisions_pct, mine.collisions_pct, 0, 2),
        "deaths": above("all-emotions − emotional deaths per period", theirs.deaths, mine.deaths, digits=2),
    }
    return Outcome((above("emotional − all-emotions emotion", mine.emotion, theirs.emotion),), task=task)


def _behaviour_level(ev: Evidence, m: Margins) -> Outcome:
    """11: at the action level the sensation reinforcement above the emotion reinforcement in the emotion statistic;
    at the behaviour level the two alike in emotion (claim 7's equivalence); the action level's task measures
    beside."""
    if lacks := _lacks(ev, "action-emotion", "action-sensation", "emotional", "nonemotional-reinforcement"):
        return lacks
    emotion, sensation = ev.late["action-emotion"], ev.late["action-sensation"]
    behaviour = equivalent(
        "behaviour level emotion − sensation reinforcement emotion",
        ev.late["emotional"].emotion,
        ev.late["nonemotional-reinforcement"].emotion,
        m.same_emotion,
    )
    task = {
        "energy": above("action level sensation − emotion energy", sensation.energy, emotion.energy),
        "collisions": above("emotion − sensation collisions %", emotion.collisions_pct, sensation.collisions_pct, 0, 2),
        "deaths": above("emotion − sensation deaths per period", emotion.deaths, sensation.deaths, digits=2),
    }
    action = above("action level sensation − emotion reinforcement emotion", sensation.emotion, emotion.emotion)
    return Outcome((action, behaviour), task=task)


CONVERGED = ("emotion", "events_pct", "energy", "collisions_pct")  # claim 12's statistics


def convergence_margins(m: Margins) -> dict[str, float]:
    """Claim 12's margin for each statistic: how far it may move across the last half."""
    return {
        "emotion": m.same_emotion,
        "events_pct": m.same_events,
        "energy": m.same_energy,
        "collisions_pct": m.same_collisions,
    }


def _slope(x: np.ndarray, y: np.ndarray) -> float:
    """The least-squares slope of y on x over the rows where y is finite (0 for a flat or too short series)."""
    finite = np.isfinite(y)
    x, y = x[finite], y[finite]
    return float(np.polyfit(x, y, 1)[0]) if len(y) > 1 and np.ptp(y) > 0 else 0.0


def last_half_changes(periods: pd.DataFrame, controller: str, statistic: str) -> np.ndarray:
    """Each trial's change of a statistic across the last half of its periods: its least-squares slope per period
    times the half's span, from its first period to its last (one fewer than its periods)."""
    n_periods = int(periods["period"].max())
    half = periods[(periods["period"] > n_periods // 2) & (periods.controller == controller)]
    width = n_periods - n_periods // 2 - 1
    return np.array(
        [
            _slope(t["period"].to_numpy(dtype=float), t[statistic].to_numpy(dtype=float)) * width
            for _, t in half.groupby("trial")
        ]
    )


def _converged(ev: Evidence, m: Margins) -> Outcome:
    """12: each paper controller's change across the last half within the margins, in emotion, events, energy and
    collisions (TOST on its trials' least-squares changes)."""
    learners = ev.paper_controllers()
    if not learners:
        return Outcome(missing=("a paper controller",))
    if ev.periods is None:
        return Outcome(missing=(f"each trial's periods ({TABLE4_HAS_NO}; the paper cites Figure 11)",))
    parts = []
    for c in learners:
        for statistic, margin in convergence_margins(m).items():
            changes = last_half_changes(ev.periods, c, statistic)
            parts.append(equivalent(f"{c} {statistic.removesuffix('_pct')} change", changes, 0 * changes, margin))
    moving = [part.label.removesuffix(" change") for part in parts if part.verdict != HOLDS]
    note = f"not within the margin: {', '.join(moving)}" if moving else "every change within its margin"
    unseen = tuple(ev.missing(*PAPER_FIVE))
    kept = (worst(parts),) if not moving else tuple(p for p in parts if p.verdict != HOLDS)
    return Outcome(kept, partial=unseen, note=note)


# --- the registry -----------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class ClaimSpec:
    """One claim of the paper: its words, its test, its judge.

    Attributes:
        number: its place in the ledger (docs/model.md §10).
        name: a few words.
        paper: what the paper says, with its section.
        test: the test, in one sentence.
        judge: the test itself, on an evidence with the margins.
        decide: the command whose run decides it where a run lacks what it needs.
        shares: the claims whose tests this one also makes (their verdicts are not independent).
        on_table4: where the paper's own Table 4 does not pass the test although the paper says the claim holds,
            why (docs/model.md §10): the paper overstated, or its numbers cannot decide the test; empty where it
            passes, or where Table 4 has no data for it.
    """

    number: int
    name: str
    paper: str
    test: str
    judge: Callable[[Evidence, Margins], Outcome]
    decide: str = PAPER_SCALE
    shares: tuple[int, ...] = ()
    on_table4: str = ""


CLAIMS: tuple[ClaimSpec, ...] = (
    ClaimSpec(
        1,
        "event triggering cuts decisions without loss",
        "far fewer decisions with event triggering, with no loss of performance (Table 4: 0.5 % against 2.9 %; §3.6)",
        "the event-triggered paper controllers below the interval-triggered in events % (Welch, one-sided), and not "
        "worse by the margin or more in emotion, energy or collisions (non-inferiority, one-sided each)",
        _event,
    ),
    ClaimSpec(
        2,
        "non-emotional triggering collides more",
        "the controller with non-emotional triggering performed worse in obstacle avoidance (§3.6)",
        "non-emotional triggering above the emotional controller in collisions % (Welch, one-sided)",
        _triggering_collides_more,
        shares=(5,),
    ),
    ClaimSpec(
        3,
        "all learn",
        "both controllers learn the task: energy kept high, bumps low (Fig. 11, §3.6)",
        "each paper controller's energy up and collisions down against its first tenth (paired) and against the "
        "random coordinator at its own triggers (Welch), one-sided each",
        _learn,
        decide=(
            "rerun with the random coordinators (`--controllers random --controllers random-interval`), or "
            f"`--preset quick` or `{PAPER_SCALE}`, which have them"
        ),
    ),
    ClaimSpec(
        4,
        "triggering is the main factor",
        "the main factor of the emotional controller's advantage over the non-emotional one is triggering (§3.6)",
        "the non-emotional controller above the emotional one in collisions % (Welch, one-sided), and the "
        "triggering-swapped controller's rise over the emotional one at least half of that advantage (Welch "
        "contrast, one-sided)",
        _triggering_main_factor,
        shares=(5,),
    ),
    ClaimSpec(
        5,
        "the emotional controller collides least",
        "the emotional controller has a slight advantage in obstacle avoidance over all the others (§3.6)",
        "the emotional controller below each of the other four paper controllers in collisions % (Welch, one-sided "
        "each)",
        _collides_least,
        shares=(2, 4),
        on_table4=(
            "the paper overstated: against the perception- and the reinforcement-swapped controllers Table 4's own "
            "gaps (0.6 ± 0.75 and 1.0 ± 1.1 %, p = 0.058 and 0.041) are ones the paper itself calls nonsignificant "
            '(§3.6, claims 6 and 7); its "slight advantage over all the others" is a '
            "statement about means, and a significance test is what a verdict needs"
        ),
    ),
    ClaimSpec(
        6,
        "emotional perception makes no significant difference",
        "emotional perception: a small nonsignificant advantage in emotion and collisions (§3.6, §3.7)",
        "emotional and non-emotional perception equivalent in emotion and in collisions % (TOST within the "
        "margins; does not hold where they differ, Welch two-sided)",
        _no_difference("nonemotional-perception", with_task=False),
        on_table4=(
            'Table 4 cannot decide it: the paper\'s "no significant difference" is a difference test that did not '
            "reject (emotion +0.02 ± 0.03, collisions −0.6 ± 0.75 %, p = 0.20 and 0.12); those CIs hold no difference "
            "and differences beyond the margins alike, so an equivalence is more than its data show"
        ),
    ),
    ClaimSpec(
        7,
        "the reinforcement makes no significant difference",
        "the two reinforcements: no significant difference in emotion or collisions; the sensation reinforcement "
        "gives higher energy and distance (§3.6)",
        "emotional and non-emotional reinforcement equivalent in emotion and collisions % (TOST), and the sensation "
        "reinforcement above in energy and in distance (Welch, one-sided)",
        _no_difference("nonemotional-reinforcement", with_task=True),
        shares=(11,),
        on_table4=(
            "Table 4 cannot decide it: the energy and distance parts hold (p < 0.001), but the equivalences are "
            "difference tests that did not reject (emotion +0.02 ± 0.02, collisions −1.0 ± 1.1 %, p = 0.07 and "
            "0.08), whose CIs hold differences beyond the margins"
        ),
    ),
    ClaimSpec(
        8,
        "triggered more often when adverse",
        "the robot control is triggered more often in adverse situations (§3.7)",
        "the emotional controller's triggers per step while sadness, fear or anger dominates above those while "
        "happiness or nothing does (paired over trials, one-sided)",
        _adverse,
        decide="khepera-emo experiment --preset quick, or any run with the emotional controller made since issue 37",
    ),
    ClaimSpec(
        9,
        "goal behaviours run shorter",
        "avoid obstacles and seek light run shorter than wall following, ended by an event at their goal (§3.7)",
        "the emotional controller's mean run of avoid obstacles and of seek light below wall following's (paired, "
        "one-sided each)",
        _goal_runs_shorter,
    ),
    ClaimSpec(
        10,
        "all-emotions reinforcement does poorly",
        "reinforcement from all the emotions at once, instead of the dominant one, performs poorly (§3.7)",
        "the all-emotions controller below the emotional controller in the emotion statistic (Welch, one-sided); "
        "beside it, a verdict on each task measure: energy, collisions, deaths",
        _all_emotions_poor,
        decide=CLAIMS_SCALE,
    ),
    ClaimSpec(
        11,
        "emotions suit behaviour-level control",
        "choosing primitive actions every step, emotion reinforcement does much worse than sensation reinforcement; "
        "choosing behaviours, the two do alike (§3.7)",
        "action level: sensation above emotion reinforcement in the emotion statistic (Welch, one-sided); behaviour "
        "level: the two equivalent in emotion (TOST, claim 7's); beside it, a verdict on each action-level task "
        "measure: energy, collisions, deaths",
        _behaviour_level,
        decide=CLAIMS_SCALE,
        shares=(7,),
    ),
    ClaimSpec(
        12,
        "every learner converged",
        "all controllers' learning had converged before the table's values were taken (§3.6)",
        "each paper controller's change across the last half within the margins in emotion, events %, energy and "
        "collisions % (TOST on its trials' least-squares changes; does not hold where a change differs from 0)",
        _converged,
    ),
)


@dataclasses.dataclass(frozen=True)
class Claim:
    """One claim's verdicts: in the run, on the paper's own Table 4, and in the null control.

    Attributes:
        number, name, paper, test: the claim's (`ClaimSpec`).
        verdict, p, effect: the run's verdict, its p (the largest of its parts'), and each part's numbers as text.
        decide: for an undecided verdict, what the run lacks and the command whose run decides it.
        paper_verdict, paper_p: the same test on the paper's Table 4 (`evidence.table4`).
        null_verdict, null_p: the same test on the null control (`evidence.null_control`).
        about: "the mechanism" where the run's verdict holds and the null control's does too (a non-learner earns
            it), else "".
        shares: the claims whose tests this one also makes, as "2, 4".
        task_energy, task_collisions, task_deaths: the task measures' verdicts beside it (claims 10 and 11).
    """

    number: int
    name: str
    paper: str
    test: str
    verdict: str
    p: float
    effect: str
    decide: str
    paper_verdict: str
    paper_p: float
    null_verdict: str
    null_p: float
    about: str
    shares: str
    task_energy: str = ""
    task_collisions: str = ""
    task_deaths: str = ""

    @property
    def line(self) -> str:
        """The claim as one sentence of a report."""
        tail = f" — {self.decide}" if self.verdict == UNDECIDED and self.decide else ""
        effect = f"; {self.effect}" if self.effect else ""
        task = ", ".join(f"{m} {getattr(self, f'task_{m}')}" for m in TASK_MEASURES if getattr(self, f"task_{m}"))
        task = f" Task measures: {task}." if task else ""
        about = " It is about the mechanism: the null control passes it too." if self.about else ""
        shares = f" It shares tests with claim{'s' if ',' in self.shares else ''} {self.shares}." if self.shares else ""
        return (
            f"Claim {self.number}, {self.name}: {self.verdict} ({p_text(self.p)}{effect}){tail}.{task} On the paper's "
            f"Table 4: {self.paper_verdict}; null control: {self.null_verdict}.{about}{shares}"
        )


def _decide_text(outcome: Outcome, spec: ClaimSpec) -> str:
    lacking = outcome.missing or (outcome.partial if outcome.verdict == UNDECIDED else ())
    return f"needs {', '.join(lacking)}: {spec.decide}" if lacking else ""


def judge(spec: ClaimSpec, ev: Evidence, margins: Margins) -> Outcome:
    """One claim's outcome on one evidence."""
    return spec.judge(ev, margins)


def paper_outcomes(margins: Margins | None = None) -> dict[int, Outcome]:
    """Every claim judged on the paper's own Table 4, by number."""
    paper = evidence_lib.table4()
    return {spec.number: judge(spec, paper, margins or Margins()) for spec in CLAIMS}


def ledger(periods: pd.DataFrame, margins: Margins | None = None) -> list[Claim]:
    """Every claim of the paper as verdicts on one run's periods, on Table 4 and on the null control, in order."""
    margins = margins or Margins()
    run, null = evidence_lib.from_periods(periods), evidence_lib.null_control(periods)
    on_paper = paper_outcomes(margins)
    claims = []
    for spec in CLAIMS:
        outcome, nulled = judge(spec, run, margins), judge(spec, null, margins)
        task = {f"task_{m}": outcome.task[m].verdict for m in TASK_MEASURES if m in outcome.task}
        claims.append(
            Claim(
                spec.number,
                spec.name,
                spec.paper,
                spec.test,
                outcome.verdict,
                outcome.p,
                outcome.effect + "".join(f"; {part.text}" for part in outcome.task.values()),
                _decide_text(outcome, spec),
                on_paper[spec.number].verdict,
                on_paper[spec.number].p,
                nulled.verdict,
                nulled.p,
                "the mechanism" if nulled.verdict == HOLDS and outcome.verdict == HOLDS else "",
                ", ".join(map(str, spec.shares)),
                **task,
            )
        )
    return claims


def frame(claims: Sequence[Claim]) -> pd.DataFrame:
    """The ledger as claims.csv's table: one row per claim, every field but the paper's words and the test."""
    rows = [{k: v for k, v in dataclasses.asdict(c).items() if k not in ("paper", "test")} for c in claims]
    return pd.DataFrame(rows)


def markdown(claims: Sequence[Claim]) -> str:
    """The ledger as a report's table: each claim's verdict in the run, on Table 4 and in the null control."""
    lines = [
        "| # | claim | this run | p | the paper's Table 4 | null control (random in the learners' places) |",
        "|---|---|---|---|---|---|",
    ]
    for c in claims:
        about = " (about the mechanism)" if c.about else ""
        lines.append(
            f"| {c.number} | {c.name} | {c.verdict} | {p_text(c.p)} | {c.paper_verdict} | {c.null_verdict}{about} |"
        )
    return "\n".join(lines)


def section10_markdown(margins: Margins | None = None) -> str:
    """docs/model.md §10's table of the claims, from the registry: the paper's words, the test, and the verdict on
    the paper's own Table 4 (with why the paper overstated, where it did)."""
    on_paper = paper_outcomes(margins)
    lines = ["| # | the paper says | the test | on the paper's Table 4 |", "|---|---|---|---|"]
    for spec in CLAIMS:
        outcome = on_paper[spec.number]
        verdict = outcome.verdict if not outcome.missing else f"undecided: needs {', '.join(outcome.missing)}"
        if outcome.verdict != UNDECIDED or not outcome.missing:
            verdict += f" ({p_text(outcome.p)})"
        if spec.on_table4:
            verdict += f"; {spec.on_table4}"
        shares = f" (shares tests with claim{'s' if len(spec.shares) > 1 else ''} " if spec.shares else ""
        shares += ", ".join(map(str, spec.shares)) + ")" if spec.shares else ""
        lines.append(f"| {spec.number} | {spec.paper} | {spec.test}{shares} | {verdict} |")
    return "\n".join(lines)


MECHANISM_MARK = "†"  # a verdict the null control earns too (about the mechanism), in the README's ledger


WORDS = {"holds": "holds", "does not hold": "fails", "undecided": "—"}  # the README's ledger, in a word (— undecided)


def _cell(verdict: str, p: float, about: bool = False, words: bool = False) -> str:
    mark = f" {MECHANISM_MARK}" if about else ""
    if words:
        return f"{WORDS[verdict]}{mark}"
    return f"{verdict}{mark} ({p_text(p)})" if not math.isnan(p) else f"{verdict}{mark}"


def runs_markdown(runs: Mapping[str, pathlib.Path], margins: Margins | None = None, words: bool = False) -> str:
    """The ledger: each claim's verdict and p on the paper's own Table 4 and in each run's claims.csv.

    Args:
        runs: a column label (a Markdown link, say) → the run directory whose claims.csv it shows.
        margins: the margins of the Table 4 column (the runs' are in their claims.csv).
        words: each verdict in a word (holds, fails; — undecided) and † without its p: the README's ledger;
            docs/results.md's gives each p.

    Raises:
        FileNotFoundError: a run without claims.csv (`khepera-emo report` writes it).
    """
    tables = {}
    for label, run in runs.items():
        path = pathlib.Path(run) / "claims.csv"
        if not path.exists():
            raise FileNotFoundError(f"{path}: no claims.csv (run `khepera-emo report {run}` first)")
        tables[label] = pd.read_csv(path, keep_default_na=False, na_values=[""]).set_index("number")
    on_paper = paper_outcomes(margins)
    lines = [
        "| # | claim | the paper's Table 4 | " + " | ".join(tables) + " |",
        "|---|---|---|" + "---|" * len(tables),
    ]
    for spec in CLAIMS:
        cells = [_cell(on_paper[spec.number].verdict, on_paper[spec.number].p, words=words)]
        for table in tables.values():
            row = table.loc[spec.number]
            cells.append(_cell(row.verdict, float(row.p), isinstance(row.about, str) and bool(row.about), words))
        lines.append(f"| {spec.number} | {spec.name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Prints docs/model.md §10's table (`--section10`) or the ledger over the named runs (`--words`: the README's)."""
    parser = argparse.ArgumentParser(prog="python -m khepera_emo.analysis.ledger", description=main.__doc__)
    parser.add_argument("--section10", action="store_true", help="docs/model.md §10's table of the claims")
    parser.add_argument("--words", action="store_true", help="each verdict in a word, without its p (the README's)")
    parser.add_argument("runs", nargs="*", help="run directories, each as LABEL=PATH, for a ledger")
    args = parser.parse_args(argv)
    if args.section10:
        print(section10_markdown())
        return
    runs = {}
    for item in args.runs:
        label, sep, path = item.rpartition("=")
        if not sep:
            parser.error(f"run {item!r}: expected LABEL=PATH")
        runs[label] = pathlib.Path(path)
    print(runs_markdown(runs, words=args.words))


if __name__ == "__main__":
    main()
