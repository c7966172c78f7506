"""The paper's three claims, judged from a run's periods (issue 13): each verdict from the 95 % CI of a
difference against a stated margin, with its p-value. One source for the experiment report (`report`) and the
sweep's table (`sweep_report`).

The verdicts, from each trial's last-half means (`periods.last_half`) — "start" is each trial's first tenth of
its periods (at least one):
    event: event triggering cuts controller iterations without loss — the paper's event-triggered controllers
        trigger less often than its interval-triggered ones (Welch, one-sided) and their energy is not lower by
        more than the margin (non-inferiority: the CI's lower end ≥ −margin; Welch, one-sided, shifted).
        The ratio of the triggering rates is reported beside it with its 95 % CI (delta method on the log of the
        ratio of the two pooled means, Welch's degrees of freedom; paper: ≈ 6): the verdict is "fewer, without
        loss", and the CI says whether the ratio is the paper's.
    collisions: the emotional controller has the fewest collisions — fewer than each other paper controller
        (Welch, one-sided, each; the largest p counts).
    learn: all learn — every paper controller's energy is higher and its collisions lower in the last half than
        at the start (paired over trials) and than the random coordinator's at its own triggers in the last half
        (Welch): `random` for the event-triggered, `random-interval` for the interval-triggered (`random` where
        the run has no `random-interval`, as runs made before it existed); needs `random` in the run. Its four
        parts (energy or collisions, against the start or against random) are reported apart, as
        `learn_<part>_p`. Beside the verdict, not part of it: each paper controller's change from its start to its
        last half against random's own change (Welch over trials, `learn_beyond_random_<statistic>_p`, the
        largest p over the controllers) — a coordinator that does not learn
        also changes from its start (its full charge, a start-up transient), and this separates learning from that.
    feeds: the learning issue's criterion for a learner that learns to feed (not one of the paper's claims) — the
        emotional controller's last-half energy exceeds random's by more than `margins.feeds_energy` (0.10) and its
        deaths are below `margins.feeds_deaths` (half) of random's: Welch, one-sided, each at p < 0.01 (FEEDS_ALPHA).
    objective: learns its objective, per paper controller (`objective/<controller>`) — its last-half emotion statistic
        (the paper's "good measure of its overall performance", §3.5) is above the random coordinator's at its own
        triggers and above its own first tenth, Welch p < 0.01 each (OBJECTIVE_ALPHA); energy and collisions are
        reported beside it, not judged.
A verdict holds when its p-value (the largest of its one-sided tests) is < 0.025 — each difference's 95 % CI then
lies on the claimed side — and is "undecided" when a test has too few trials to say (NaN). Non-finite values (a
distance with no interval to measure) are left out of each test; a sample whose values are all equal has variance
0. A run with fewer than the paper's five controllers is judged on those it has, and its report says how many.
Beside the pooled event
test, `event_pair_*` compares the two controllers that differ only in triggering (emotional − nonemotional-
triggering energy), for a reader who wants triggering alone.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd

from khepera_emo.analysis.significance import largest, paired, ratio_ci, tost, welch
from khepera_emo.config import BEHAVIOURS, DOMINANT_NAMES
from khepera_emo.controllers import CONTROLLERS, random_baseline
from khepera_emo.runs import sweep as sweep_lib
from khepera_emo.runs.periods import STATISTICS, last_half
from khepera_emo.runs.statistics import CAUSE_NAMES

# Each claim is one-sided; at 0.025 a test passes exactly when the two-sided 95 % CI of its difference excludes
# the claimed side (beyond the margin, for non-inferiority), so the p-values and the CIs in the table agree.
ALPHA = 0.025
FEEDS_ALPHA = 0.01  # the learning issue's criterion: Welch p < 0.01
OBJECTIVE_ALPHA = 0.01  # "learns its objective": Welch p < 0.01 against random and against its own start


def _start(periods: pd.DataFrame) -> pd.DataFrame:
    """Each trial's mean of every statistic over the first tenth of its periods (at least one)."""
    n_periods = int(periods["period"].max())
    first = periods[periods["period"] <= max(1, n_periods // 10)]
    return first.groupby(["controller", "trial"], sort=False)[list(STATISTICS)].mean().reset_index()


# The parts of the learn verdict, (statistic)_(against what): the trial's own start, or the random coordinator;
# each with the label the Markdown table gives it.
LEARN_PARTS = {
    "energy_start": "energy vs start",
    "energy_random": "vs random",
    "collisions_start": "collisions vs start",
    "collisions_random": "vs random",
}


def _verdict(p: float) -> str:
    if math.isnan(p):
        return "undecided"
    return "holds" if p < ALPHA else "does not hold"


def claim_verdicts(periods: pd.DataFrame, margins: sweep_lib.Margins) -> dict[str, float | str]:
    """The three verdicts of one run's (or one sweep setting's) periods (see the module's docstring), as one row.

    Args:
        periods: one row per controller, trial and period (`experiment.load_periods`), over the periods every
            trial has closed.
        margins: how large a difference "without loss" tolerates.

    Returns:
        event_*, collisions_*, learn_* (verdicts, differences, CI half-widths, p-values), the pooled triggering
        rates `event_events_pct` and `interval_events_pct` (% of steps), and "controller/statistic" means.
    """
    late = last_half(periods)
    paper = [c for c in late.controller.unique() if c in CONTROLLERS and CONTROLLERS[c].paper]
    of = {c: late[late.controller == c] for c in late.controller.unique()}
    row: dict[str, float | str] = {}

    event = pd.concat([of[c] for c in paper if CONTROLLERS[c].triggering == "event"] or [late.iloc[:0]])
    interval = pd.concat([of[c] for c in paper if CONTROLLERS[c].triggering == "interval"] or [late.iloc[:0]])
    fewer = welch(interval.events_pct, event.events_pct)[2]
    energy, energy_ci, no_loss = welch(event.energy, interval.energy, shift=margins.energy)
    row["event_events_pct"] = float(event.events_pct.mean())
    row["interval_events_pct"] = float(interval.events_pct.mean())
    triggered = len(event) and row["event_events_pct"] > 0  # a short run's last half can hold no event trigger
    row["event_ratio"] = row["interval_events_pct"] / row["event_events_pct"] if triggered else math.nan
    row["event_ratio_low"], row["event_ratio_high"] = ratio_ci(interval.events_pct, event.events_pct)
    row["event_energy_diff"], row["event_energy_ci"] = energy, energy_ci
    row["event_p"] = largest([fewer, no_loss]) if triggered else math.nan  # no trigger to count: undecided
    row["event"] = _verdict(row["event_p"])
    if "emotional" in of and "nonemotional-triggering" in of:
        pair = welch(of["emotional"].energy, of["nonemotional-triggering"].energy, shift=margins.energy)
        row["event_pair_energy_diff"], row["event_pair_energy_ci"], row["event_pair_p"] = pair

    row["paper_controllers"] = len(paper)
    others = [c for c in paper if c != "emotional"]
    tests = {c: welch(of[c].collisions_pct, of["emotional"].collisions_pct) for c in others if "emotional" in of}
    if tests:
        # The closest other: the one whose test is weakest (largest p), the one that decides the verdict.
        closest = max(tests, key=lambda c: (math.isnan(tests[c][2]), tests[c][2]))
        row["collisions_closest"] = closest
        row["collisions_diff"], row["collisions_ci"] = -tests[closest][0], tests[closest][1]  # emotional − it
        row["collisions_p"] = largest([test[2] for test in tests.values()])
    else:
        row["collisions_closest"] = ""
        row["collisions_diff"] = row["collisions_ci"] = row["collisions_p"] = math.nan
    row["collisions"] = _verdict(row["collisions_p"])

    # The learn verdict's four parts, each the largest p over the paper controllers, reported apart so that a
    # reader sees which part fails: energy or collisions, against the start or against random.
    start = _start(periods).set_index(["controller", "trial"])
    parts: dict[str, list[float]] = {part: [] for part in LEARN_PARTS}
    beyond: dict[str, list[float]] = {"energy": [], "collisions": []}
    baselines = {c: baseline_of(c, list(of)) for c in paper}
    row["learn_baselines"] = ", ".join(f"{c}: {baselines[c]}" for c in paper if baselines[c])
    if "random" in of:
        for c in paper:
            random = of[baselines[c]]
            random_trials = random.set_index(["controller", "trial"])[list(STATISTICS)]
            random_change = random_trials - start.loc[random_trials.index]
            trials = of[c].set_index(["controller", "trial"])
            before = start.loc[trials.index]
            parts["energy_start"].append(paired(trials.energy, before.energy)[2])
            parts["energy_random"].append(welch(of[c].energy, random.energy)[2])
            parts["collisions_start"].append(paired(before.collisions_pct, trials.collisions_pct)[2])
            parts["collisions_random"].append(welch(random.collisions_pct, of[c].collisions_pct)[2])
            change = trials[list(STATISTICS)] - before[list(STATISTICS)]
            beyond["energy"].append(welch(change.energy, random_change.energy)[2])
            beyond["collisions"].append(welch(random_change.collisions_pct, change.collisions_pct)[2])
    for part, ps in parts.items():
        row[f"learn_{part}_p"] = largest(ps)
    for statistic, ps in beyond.items():
        row[f"learn_beyond_random_{statistic}_p"] = largest(ps)
    row["learn_p"] = largest([row[f"learn_{part}_p"] for part in LEARN_PARTS])
    row["learn"] = _verdict(row["learn_p"]) if "random" in of else "needs random"
    for c in paper:
        row.update(_objective(c, of, baselines[c], start))
    row.update(_feeds(of, margins))
    for statistic in STATISTICS:
        for c in of:
            row[f"{c}/{statistic}"] = float(of[c][statistic].mean())
    return row


def baseline_of(controller: str, present: list[str]) -> str | None:
    """The random coordinator a paper controller is judged against: the one at its own triggers, or `random` where
    the run has no random coordinator at them (a run made before `random-interval` existed); None without either."""
    return random_baseline(controller, present) or ("random" if "random" in present else None)


def _objective(
    controller: str, of: dict[str, pd.DataFrame], baseline: str | None, start: pd.DataFrame
) -> dict[str, float | str]:
    """ "Learns its objective" for one paper controller (see the module's docstring), as `objective/<controller>*`
    entries: the verdict, its p (the larger of the two tests), each test's difference and p, and the energy and
    collisions differences against the same random coordinator beside them."""
    key = f"objective/{controller}"
    if baseline is None:
        return {key: "needs random"}
    late, random = of[controller], of[baseline]
    first = start.loc[late.set_index(["controller", "trial"]).index]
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


def _feeds(of: dict[str, pd.DataFrame], margins: sweep_lib.Margins) -> dict[str, float | str]:
    """The feeds verdict (see the module's docstring) from the last-half rows of each controller."""
    if "emotional" not in of or "random" not in of or "deaths" not in of["random"]:
        return {"feeds": "needs emotional and random"}
    learner, random = of["emotional"], of["random"]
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


def p_text(value: float) -> str:
    """A p-value for a sentence or a table cell: "p = 0.042", "p < 0.001", or "p: none" when no test could be made."""
    if math.isnan(value):
        return "p: none"
    return "p < 0.001" if value < 0.001 else f"p = {value:.3f}"


def claim_lines(periods: pd.DataFrame, margins: sweep_lib.Margins) -> list[str]:
    """The three verdicts of `claim_verdicts` as sentences for a run's report, each with its numbers."""
    row = claim_verdicts(periods, margins)
    of = {c: CONTROLLERS[c] for c in periods.controller.unique() if c in CONTROLLERS}
    paper = [c for c, spec in of.items() if spec.paper]
    lines = []
    n_paper = sum(spec.paper for spec in CONTROLLERS.values())
    subset = f" (judged on {len(paper)} of the paper's {n_paper} controllers)" if len(paper) < n_paper else ""
    both = any(of[c].triggering == "event" for c in paper) and any(of[c].triggering == "interval" for c in paper)
    if both and math.isnan(row["event_ratio"]):
        lines.append("Event triggering: undecided (no event trigger in the last half: the run is too short to tell).")
    elif both:
        lines.append(
            f"Event triggering: the interval-triggered controllers run the controller {row['event_ratio']:.1f}× "
            f"(95 % CI {row['event_ratio_low']:.1f}–{row['event_ratio_high']:.1f}×) as often as the event-triggered "
            f"ones ({row['interval_events_pct']:.2f} % vs {row['event_events_pct']:.2f} % of steps; paper: ≈ 6×, "
            f"2.9 % vs 0.5 %); energy, event − interval: {row['event_energy_diff']:+.3f} ± "
            f"{row['event_energy_ci']:.3f} (without loss: not below −{margins.energy}); fewer without loss: "
            f"{row['event']} ({p_text(row['event_p'])}){subset}."
        )
    else:
        lines.append("Event triggering: undecided (needs event- and interval-triggered paper controllers).")
    if "emotional" in of and len(paper) > 1:
        means = {c: row[f"{c}/collisions_pct"] for c in paper}
        fewest = min(means, key=means.get)
        lines.append(
            f"Fewest collisions: {fewest} ({means[fewest]:.2f} % of steps); the emotional controller − the closest "
            f"other paper controller ({row['collisions_closest']}): {row['collisions_diff']:+.2f} ± "
            f"{row['collisions_ci']:.2f} %: {row['collisions']} ({p_text(row['collisions_p'])}){subset}."
        )
    else:
        lines.append("Fewest collisions: undecided (needs the emotional controller and another paper controller).")
    if row["learn"] == "needs random":
        present = " ".join(f"--controllers {c}" for c in of)
        lines.append(
            "All learn: undecided (needs the random coordinators: rerun with "
            f"`{present} --controllers random --controllers random-interval`, or `--preset quick`, which has them)."
        )
    else:
        parts = ", ".join(f"{label} {p_text(row[f'learn_{part}_p'])}" for part, label in LEARN_PARTS.items())
        interval = any(of[c].triggering == "interval" for c in paper)
        unmatched = (
            " (the interval-triggered against `random`: no `random-interval` ran)"
            if interval and ("random-interval" not in of)
            else ""
        )
        lines.append(
            "All learn (every paper controller's last-half energy higher and collisions lower than at its start, "
            f"the first tenth of its periods, and than random's): {row['learn']} ({p_text(row['learn_p'])}; "
            f"{parts}; beside it, each paper controller's change from its start against random's own change: "
            f"energy {p_text(row['learn_beyond_random_energy_p'])}, collisions "
            f"{p_text(row['learn_beyond_random_collisions_p'])}){unmatched}{subset}."
        )
    judged = [c for c in paper if f"objective/{c}_p" in row]
    if judged:
        held = [c for c in judged if row[f"objective/{c}"] == "holds"]
        cells = "; ".join(
            f"{c} {row[f'objective/{c}']} (emotion {row[f'objective/{c}_emotion_random']:+.3f} vs "
            f"{row[f'objective/{c}_baseline']}, {p_text(row[f'objective/{c}_emotion_random_p'])}, "
            f"{row[f'objective/{c}_emotion_start']:+.3f} vs its start, "
            f"{p_text(row[f'objective/{c}_emotion_start_p'])}; "
            f"beside it energy {row[f'objective/{c}_energy_random']:+.3f}, collisions "
            f"{row[f'objective/{c}_collisions_random']:+.2f} % vs {row[f'objective/{c}_baseline']})"
            for c in judged
        )
        lines.append(
            f"Learns its objective (last-half emotion above the random coordinator's at the same triggers and above "
            f"its own first tenth, Welch p < {OBJECTIVE_ALPHA} each): {len(held)} of {len(judged)} — {cells}."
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


# --- the ledger: every claim of the paper as a verdict (issue 37; docs/model.md §10) -------------------------------

NEGATIVE = ("sadness", "fear", "anger")  # the adverse dominant emotions of claim 8 (negative valence, Table 2)
PAPER_SCALE = "khepera-emo experiment --preset paper"  # decides every claim about the paper's five controllers
CLAIMS_SCALE = "khepera-emo experiment --preset claims"  # decides the claims that need the controllers beyond them


@dataclasses.dataclass(frozen=True)
class Claim:
    """One claim of the paper and its verdict in a run.

    Attributes:
        number: the claim's number in the ledger (docs/model.md §10).
        name: a few words.
        paper: what the paper says, with its section.
        test: the test, in one sentence.
        verdict: "holds", "does not hold", or "undecided".
        p: the verdict's p-value (the largest of its tests; NaN when undecided).
        effect: the effect sizes, as text.
        decide: for an undecided claim, why, and the command whose run decides it.
    """

    number: int
    name: str
    paper: str
    test: str
    verdict: str
    p: float
    effect: str
    decide: str = ""

    @property
    def line(self) -> str:
        """The claim as one sentence of a report."""
        tail = f" — {self.decide}" if self.verdict == "undecided" and self.decide else ""
        effect = f"; {self.effect}" if self.effect else ""
        return f"Claim {self.number}, {self.name}: {self.verdict} ({p_text(self.p)}{effect}){tail}."


def _claim(number: int, name: str, paper: str, test: str, p: float, effect: str, decide: str = "") -> Claim:
    return Claim(number, name, paper, test, _verdict(p), p, effect, decide if math.isnan(p) else "")


def _needs(number: int, name: str, paper: str, test: str, missing: list[str], command: str) -> Claim:
    """An undecided claim: the run lacks controllers or data, named, and the command that decides it."""
    return Claim(number, name, paper, test, "undecided", math.nan, "", f"needs {', '.join(missing)}: {command}")


def _mean(values: np.ndarray) -> float:
    """The mean of the finite values; NaN, quietly, when there are none (a short run's last half)."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(values.mean()) if len(values) else math.nan


def _slope(x: np.ndarray, y: np.ndarray) -> float:
    """The least-squares slope of y on x over the rows where y is finite (0 for a flat or too short series)."""
    finite = np.isfinite(y)
    x, y = x[finite], y[finite]
    return float(np.polyfit(x, y, 1)[0]) if len(y) > 1 and np.ptp(y) > 0 else 0.0


def last_half_changes(periods: pd.DataFrame, controller: str, statistic: str) -> np.ndarray:
    """Each trial's change of a statistic across the last half of its periods: its least-squares slope per period
    times the half's length in periods."""
    n_periods = int(periods["period"].max())
    half = periods[(periods["period"] > n_periods // 2) & (periods.controller == controller)]
    width = n_periods - n_periods // 2
    return np.array(
        [
            _slope(t["period"].to_numpy(dtype=float), t[statistic].to_numpy(dtype=float)) * width
            for _, t in half.groupby("trial")
        ]
    )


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


def ledger(periods: pd.DataFrame, margins: sweep_lib.Margins) -> list[Claim]:
    """Every claim of the paper (docs/model.md §10) as a verdict on one run's periods, in the ledger's order.

    Each verdict holds when its p (the largest of its one-sided tests) is < 0.025; an equivalence ("no significant
    difference") is a TOST within the stated margin (`margins.same_*`), never a failed difference test. A claim whose
    controllers or data the run lacks is undecided and names the command whose run decides it.
    """
    row = claim_verdicts(periods, margins)
    late = last_half(periods)
    of = {c: late[late.controller == c] for c in late.controller.unique()}
    same = {"emotion": margins.same_emotion, "energy": margins.same_energy, "collisions_pct": margins.same_collisions}

    def has(*names: str) -> list[str]:
        return [n for n in names if n not in of]

    claims: list[Claim] = []

    # 1. Event triggering cuts decisions without loss (Table 4, §3.6).
    paper = "far fewer decisions with event triggering, and no loss of performance (Table 4: 0.5 % against 2.9 %)"
    test = "event- below interval-triggered paper controllers in events %, and energy not lower by more than 0.05"
    ratio = row.get("event_ratio", math.nan)
    effect = f"{ratio:.1f}× fewer, energy {row['event_energy_diff']:+.3f}" if not math.isnan(ratio) else ""
    decide = f"needs event- and interval-triggered paper controllers: {PAPER_SCALE}"
    claims.append(
        _claim(1, "event triggering cuts decisions without loss", paper, test, row["event_p"], effect, decide)
    )

    # 2. Non-emotional triggering avoids obstacles worse (§3.6).
    paper = "the controller with non-emotional triggering performed worse in obstacle avoidance (§3.6)"
    test = "non-emotional triggering above the emotional controller in collisions % (Welch, one-sided)"
    if missing := has("emotional", "nonemotional-triggering"):
        claims.append(_needs(2, "non-emotional triggering collides more", paper, test, missing, PAPER_SCALE))
    else:
        d, half, p = welch(of["nonemotional-triggering"].collisions_pct, of["emotional"].collisions_pct)
        effect = f"{d:+.2f} ± {half:.2f} % of steps"
        claims.append(_claim(2, "non-emotional triggering collides more", paper, test, p, effect))

    # 3. All learn the task (Fig. 11, §3.6).
    paper = "both controllers learn the task: energy kept high, bumps low (Fig. 11, §3.6)"
    test = "each paper controller's energy up and collisions down against its first tenth and against random"
    p = row["learn_p"] if row["learn"] != "needs random" else math.nan
    effect = ", ".join(f"{label} {p_text(row[f'learn_{part}_p'])}" for part, label in LEARN_PARTS.items())
    decide = f"needs random: {PAPER_SCALE}"
    claims.append(_claim(3, "all learn", paper, test, p, effect if not math.isnan(p) else "", decide))

    # 4. Triggering is the main factor of the emotional controller's advantage (§3.6).
    paper = "the main factor of the emotional controller's advantage over the non-emotional one is triggering (§3.6)"
    test = (
        "collisions % rise more when the trigger is swapped than when perception or reinforcement is, and rise "
        "(Welch, one-sided each: triggering-swapped above each other swap and above the emotional controller)"
    )
    swaps = ("nonemotional-perception", "nonemotional-reinforcement", "nonemotional-triggering")
    if missing := has("emotional", *swaps):
        claims.append(_needs(4, "triggering is the main factor", paper, test, missing, PAPER_SCALE))
    else:
        swapped = of["nonemotional-triggering"].collisions_pct
        tests = [welch(swapped, of[c].collisions_pct) for c in ("emotional", *swaps[:2])]
        effects = {c: welch(of[c].collisions_pct, of["emotional"].collisions_pct)[0] for c in swaps}
        effect = "swapping raises collisions by " + ", ".join(
            f"{c.removeprefix('nonemotional-')} {v:+.2f}" for c, v in effects.items()
        )
        if "nonemotional" in of:
            effect += (
                f" (all three: {welch(of['nonemotional'].collisions_pct, of['emotional'].collisions_pct)[0]:+.2f})"
            )
        claims.append(_claim(4, "triggering is the main factor", paper, test, largest([t[2] for t in tests]), effect))

    # 5. The emotional controller collides least (§3.6).
    paper = "the emotional controller has a slight advantage in obstacle avoidance over all the others (§3.6)"
    test = "the emotional controller below each other paper controller in collisions % (Welch, one-sided each)"
    effect = f"{row['collisions_diff']:+.2f} % against {row['collisions_closest']}" if row["collisions_closest"] else ""
    decide = f"needs the emotional controller and another paper controller: {PAPER_SCALE}"
    claims.append(
        _claim(5, "the emotional controller collides least", paper, test, row["collisions_p"], effect, decide)
    )

    # 6 and 7. No significant difference from emotional perception, or from the two reinforcements (§3.6, §3.7).
    for number, other, what in (
        (6, "nonemotional-perception", "emotional perception"),
        (7, "nonemotional-reinforcement", "the reinforcement"),
    ):
        if number == 6:
            paper = "emotional perception: no significant difference, a small advantage in emotion and collisions"
            test = "emotional and non-emotional perception equivalent in emotion (±0.05) and collisions (±0.5 %), TOST"
        else:
            paper = (
                "the two reinforcements: no significant difference in emotion or collisions; the sensation "
                "reinforcement gives higher energy and distance (§3.6)"
            )
            test = (
                "emotional and non-emotional reinforcement equivalent in emotion and collisions (TOST), and the "
                "sensation reinforcement above in energy and distance (Welch, one-sided)"
            )
        name = f"{what} makes no significant difference"
        if missing := has("emotional", other):
            claims.append(_needs(number, name, paper, test, missing, PAPER_SCALE))
            continue
        ps, parts = [], []
        for statistic in ("emotion", "collisions_pct"):
            d, _, p = tost(of["emotional"][statistic], of[other][statistic], same[statistic])
            ps.append(p)
            parts.append(f"{statistic.removesuffix('_pct')} {d:+.3f} (TOST {p_text(p)})")
        if number == 7:
            for statistic in ("energy", "distance"):
                d, _, p = welch(of[other][statistic], of["emotional"][statistic])
                ps.append(p)
                parts.append(f"sensation − emotion {statistic} {d:+.3f} ({p_text(p)})")
        claims.append(_claim(number, name, paper, test, largest(ps), "emotional − other: " + ", ".join(parts)))

    # 8. Triggered more often in adverse situations (§3.7).
    paper = "the robot control is triggered more often in adverse situations (§3.7)"
    test = (
        "the emotional controller's triggers per step while sadness, fear or anger dominates above those while "
        "happiness or nothing does (paired over trials, one-sided)"
    )
    rates = _trigger_rates(periods, "emotional") if "emotional" in of else None
    if rates is None:
        missing = has("emotional") or ["the triggers counted by the dominant emotion (in runs made since issue 37)"]
        command = "khepera-emo experiment --preset quick, or any run with the emotional controller made since"
        claims.append(_needs(8, "triggered more often when adverse", paper, test, missing, command))
    else:
        d, half, p = paired(*rates)
        effect = f"{_mean(rates[0]) * 100:.2f} against {_mean(rates[1]) * 100:.2f} triggers per 100 steps"
        claims.append(_claim(8, "triggered more often when adverse", paper, test, p, effect))

    # 9. Avoid obstacles and seek light run shorter than wall following (§3.7).
    paper = "avoid obstacles and seek light run shorter than wall following, ended by an event at their goal (§3.7)"
    test = "the emotional controller's mean run of avoid and of seek light below wall following's (paired, one-sided)"
    recorded = all(f"{kind}_{b}" in periods for kind in ("selections", "run_length") for b in BEHAVIOURS)
    if missing := has("emotional") or ([] if recorded else ["the behaviours' selections and run lengths"]):
        claims.append(_needs(9, "goal behaviours run shorter", paper, test, missing, PAPER_SCALE))
    else:
        runs = _run_lengths(periods, "emotional")
        wall = runs["wall_following"]
        tests = [paired(wall, runs[b]) for b in ("avoid_obstacles", "seek_light")]
        effect = (
            f"runs of {_mean(runs['avoid_obstacles']):.0f} (avoid), {_mean(runs['seek_light']):.0f} (seek) "
            f"and {_mean(wall):.0f} steps (wall following), means over trials"
        )
        claims.append(_claim(9, "goal behaviours run shorter", paper, test, largest([t[2] for t in tests]), effect))

    # 10. Reinforcement from all the emotions does poorly (§3.7).
    paper = "reinforcement from all the emotions at once, instead of the dominant one, performs poorly (§3.7)"
    test = "the all-emotions controller below the emotional controller in the emotion statistic (Welch, one-sided)"
    if missing := has("emotional", "all-emotions"):
        claims.append(_needs(10, "all-emotions reinforcement does poorly", paper, test, missing, CLAIMS_SCALE))
    else:
        d, half, p = welch(of["emotional"].emotion, of["all-emotions"].emotion)
        energy = welch(of["emotional"].energy, of["all-emotions"].energy)[0]
        effect = f"emotional − all-emotions: emotion {d:+.3f} ± {half:.3f}, energy {energy:+.3f}"
        claims.append(_claim(10, "all-emotions reinforcement does poorly", paper, test, p, effect))

    # 11. Emotions suit behaviour-level control, not action-level (§3.7).
    paper = (
        "choosing primitive actions every step, emotion reinforcement does much worse than sensation reinforcement; "
        "choosing behaviours, the two do alike (§3.7)"
    )
    test = (
        "action-level: sensation above emotion reinforcement in the emotion statistic (Welch, one-sided); "
        "behaviour-level: the two equivalent in emotion (TOST, ±0.05)"
    )
    if missing := has("action-emotion", "action-sensation", "emotional", "nonemotional-reinforcement"):
        built = all(name in CONTROLLERS for name in ("action-emotion", "action-sensation"))
        command = CLAIMS_SCALE if built else "the action-level controllers are not built yet (issue 37 is open on them)"
        claims.append(_needs(11, "emotions suit behaviour-level control", paper, test, missing, command))
    else:
        action = welch(of["action-sensation"].emotion, of["action-emotion"].emotion)
        behaviour = tost(of["emotional"].emotion, of["nonemotional-reinforcement"].emotion, margins.same_emotion)
        effect = (
            f"action-level sensation − emotion {action[0]:+.3f} ({p_text(action[2])}); behaviour-level emotion − "
            f"sensation {behaviour[0]:+.3f} (TOST {p_text(behaviour[2])})"
        )
        claims.append(
            _claim(11, "emotions suit behaviour-level control", paper, test, largest([action[2], behaviour[2]]), effect)
        )

    # 12. Every learner had converged (§3.6).
    paper = "all controllers' learning had converged before the table's values were taken (§3.6)"
    test = (
        "each paper controller's change across the last half within ±0.05 emotion, ±0.05 energy and ±0.5 % "
        "collisions (TOST on the trials' least-squares changes)"
    )
    learners = [c for c in of if c in CONTROLLERS and CONTROLLERS[c].paper]
    if not learners:
        claims.append(_needs(12, "every learner converged", paper, test, ["a paper controller"], PAPER_SCALE))
    else:
        ps, worst = [], ("", "", 0.0)
        for c in learners:
            for statistic, margin in same.items():
                changes = last_half_changes(periods, c, statistic)
                p = tost(changes, np.zeros(len(changes)), margin)[2]
                ps.append(p)
                if abs(np.mean(changes)) / margin > abs(worst[2]):
                    worst = (c, statistic, float(np.mean(changes)) / margin)
        effect = f"the largest change: {worst[0]} {worst[1].removesuffix('_pct')}, {worst[2]:+.2f} of its margin"
        claims.append(_claim(12, "every learner converged", paper, test, largest(ps), effect))
    return claims
