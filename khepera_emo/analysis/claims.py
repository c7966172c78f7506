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

import math

import numpy as np
import pandas as pd
from scipy import stats

from khepera_emo.controllers import CONTROLLERS, random_baseline
from khepera_emo.runs import sweep as sweep_lib
from khepera_emo.runs.periods import STATISTICS, last_half

LEVEL = 0.95
# Each claim is one-sided; at 0.025 a test passes exactly when the two-sided 95 % CI of its difference excludes
# the claimed side (beyond the margin, for non-inferiority), so the p-values and the CIs in the table agree.
ALPHA = 0.025
FEEDS_ALPHA = 0.01  # the learning issue's criterion: Welch p < 0.01
OBJECTIVE_ALPHA = 0.01  # "learns its objective": Welch p < 0.01 against random and against its own start


def _welch(a: np.ndarray, b: np.ndarray, shift: float = 0.0) -> tuple[float, float, float]:
    """mean(a) − mean(b), the half-width of its Welch CI, and the one-sided p of H0: a − b ≤ −shift."""
    a, b = _finite(a), _finite(b)
    difference = float(a.mean() - b.mean()) if len(a) and len(b) else math.nan
    if len(a) < 2 or len(b) < 2:
        return difference, math.nan, math.nan
    va, vb = _variance(a) / len(a), _variance(b) / len(b)
    se = math.sqrt(va + vb)
    if se == 0:
        return difference, 0.0, 0.0 if difference + shift > 0 else 1.0
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    half = float(stats.t.ppf(0.5 + LEVEL / 2, df) * se)
    p = float(stats.t.sf((difference + shift) / se, df))
    return difference, half, p


def _paired(after: np.ndarray, before: np.ndarray) -> tuple[float, float, float]:
    """mean(after − before) over trials, its CI half-width, and the one-sided p of H0: after − before ≤ 0."""
    differences = _finite(np.asarray(after, dtype=float) - np.asarray(before, dtype=float))
    mean = float(differences.mean()) if len(differences) else math.nan
    if len(differences) < 2:
        return mean, math.nan, math.nan
    sd = math.sqrt(_variance(differences))
    if sd == 0:
        return mean, 0.0, 0.0 if mean > 0 else 1.0
    se = sd / math.sqrt(len(differences))
    half = float(stats.t.ppf(0.5 + LEVEL / 2, len(differences) - 1) * se)
    return mean, half, float(stats.t.sf(mean / se, len(differences) - 1))


def _finite(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    return values[np.isfinite(values)]


def _variance(values: np.ndarray) -> float:
    """The sample variance (ddof 1), exactly 0 when every value is the same (numpy's can be 1e-34 then)."""
    return 0.0 if np.ptp(values) == 0 else float(values.var(ddof=1))


def _ratio_ci(numerator: np.ndarray, denominator: np.ndarray) -> tuple[float, float]:
    """The 95 % CI of mean(numerator) / mean(denominator): the delta method on the log of the ratio, with Welch's
    degrees of freedom; NaN where a sample has fewer than two values or a mean is not positive."""
    a, b = _finite(numerator), _finite(denominator)
    if len(a) < 2 or len(b) < 2 or a.mean() <= 0 or b.mean() <= 0:
        return math.nan, math.nan
    ratio = a.mean() / b.mean()
    va, vb = _variance(a) / len(a) / a.mean() ** 2, _variance(b) / len(b) / b.mean() ** 2  # of log(mean)
    if va + vb == 0:
        return float(ratio), float(ratio)
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    half = float(stats.t.ppf(0.5 + LEVEL / 2, df) * math.sqrt(va + vb))
    return float(ratio * math.exp(-half)), float(ratio * math.exp(half))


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


def _largest(ps: list[float]) -> float:
    """The largest of some p-values: NaN when there are none or one is NaN (a test could not be made)."""
    return math.nan if not ps or any(math.isnan(p) for p in ps) else max(ps)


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
    fewer = _welch(interval.events_pct, event.events_pct)[2]
    energy, energy_ci, no_loss = _welch(event.energy, interval.energy, shift=margins.energy)
    row["event_events_pct"] = float(event.events_pct.mean())
    row["interval_events_pct"] = float(interval.events_pct.mean())
    triggered = len(event) and row["event_events_pct"] > 0  # a short run's last half can hold no event trigger
    row["event_ratio"] = row["interval_events_pct"] / row["event_events_pct"] if triggered else math.nan
    row["event_ratio_low"], row["event_ratio_high"] = _ratio_ci(interval.events_pct, event.events_pct)
    row["event_energy_diff"], row["event_energy_ci"] = energy, energy_ci
    row["event_p"] = _largest([fewer, no_loss]) if triggered else math.nan  # no trigger to count: undecided
    row["event"] = _verdict(row["event_p"])
    if "emotional" in of and "nonemotional-triggering" in of:
        pair = _welch(of["emotional"].energy, of["nonemotional-triggering"].energy, shift=margins.energy)
        row["event_pair_energy_diff"], row["event_pair_energy_ci"], row["event_pair_p"] = pair

    row["paper_controllers"] = len(paper)
    others = [c for c in paper if c != "emotional"]
    tests = {c: _welch(of[c].collisions_pct, of["emotional"].collisions_pct) for c in others if "emotional" in of}
    if tests:
        # The closest other: the one whose test is weakest (largest p), the one that decides the verdict.
        closest = max(tests, key=lambda c: (math.isnan(tests[c][2]), tests[c][2]))
        row["collisions_closest"] = closest
        row["collisions_diff"], row["collisions_ci"] = -tests[closest][0], tests[closest][1]  # emotional − it
        row["collisions_p"] = _largest([test[2] for test in tests.values()])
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
            parts["energy_start"].append(_paired(trials.energy, before.energy)[2])
            parts["energy_random"].append(_welch(of[c].energy, random.energy)[2])
            parts["collisions_start"].append(_paired(before.collisions_pct, trials.collisions_pct)[2])
            parts["collisions_random"].append(_welch(random.collisions_pct, of[c].collisions_pct)[2])
            change = trials[list(STATISTICS)] - before[list(STATISTICS)]
            beyond["energy"].append(_welch(change.energy, random_change.energy)[2])
            beyond["collisions"].append(_welch(random_change.collisions_pct, change.collisions_pct)[2])
    for part, ps in parts.items():
        row[f"learn_{part}_p"] = _largest(ps)
    for statistic, ps in beyond.items():
        row[f"learn_beyond_random_{statistic}_p"] = _largest(ps)
    row["learn_p"] = _largest([row[f"learn_{part}_p"] for part in LEARN_PARTS])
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
    emotion_random, _, p_random = _welch(late.emotion, random.emotion)
    emotion_start, _, p_start = _welch(late.emotion.to_numpy(), first.emotion.to_numpy())
    p = _largest([p_random, p_start])
    verdict = "undecided" if math.isnan(p) else ("holds" if p < OBJECTIVE_ALPHA else "does not hold")
    return {
        key: verdict,
        f"{key}_p": p,
        f"{key}_baseline": baseline,
        f"{key}_emotion_random": emotion_random,
        f"{key}_emotion_random_p": p_random,
        f"{key}_emotion_start": emotion_start,
        f"{key}_emotion_start_p": p_start,
        f"{key}_energy_random": _welch(late.energy, random.energy)[0],
        f"{key}_collisions_random": _welch(late.collisions_pct, random.collisions_pct)[0],
    }


def _feeds(of: dict[str, pd.DataFrame], margins: sweep_lib.Margins) -> dict[str, float | str]:
    """The feeds verdict (see the module's docstring) from the last-half rows of each controller."""
    if "emotional" not in of or "random" not in of or "deaths" not in of["random"]:
        return {"feeds": "needs emotional and random"}
    learner, random = of["emotional"], of["random"]
    energy, energy_ci, energy_p = _welch(learner.energy, random.energy, shift=-margins.feeds_energy)
    # H0: deaths ≥ feeds_deaths × random's, i.e. feeds_deaths · d_random − d_learner ≤ 0.
    _, _, deaths_p = _welch(margins.feeds_deaths * random.deaths.to_numpy(), learner.deaths.to_numpy())
    random_deaths = float(random.deaths.mean())
    p = _largest([energy_p, deaths_p])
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
