"""The ledger (`ledger.ledger`): every claim of the paper holds on periods built to hold it, fails on periods built
to fail it, and is undecided without its controllers or data, naming the command that decides it; each test passes
the paper's own Table 4 where the paper says the claim holds, or docs/model.md §10 says why not; the null control
says which verdicts a non-learner earns too."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from khepera_emo.analysis import evidence, ledger
from khepera_emo.behaviours import BEHAVIOURS
from khepera_emo.compared_controllers import CONTROLLERS
from khepera_emo.runs.paper_table import FLOORS, PAPER_TABLE4
from khepera_emo.runs.statistics import CAUSE_NAMES, trigger_kind_column
from khepera_emo.runs.sweep import Margins

PAPER = (
    "emotional",
    "nonemotional-perception",
    "nonemotional-reinforcement",
    "nonemotional-triggering",
    "nonemotional",
)
BASE = {"emotion": 0.1, "energy": 0.6, "collisions_pct": 1.0, "distance": 2.0}
PERIOD_STEPS = 1_000


def _periods(
    levels: dict[str, dict[str, float]] | None = None,
    controllers: tuple[str, ...] = (*PAPER, "random", "random-interval"),
    trials: int = 8,
    n_periods: int = 20,
    adverse: float = 2.0,
    calm: float = 1.0,
    runs: dict[str, float] | None = None,
    trend: float = 0.0,
    kinds: bool = True,
    noise: float = 0.005,
    learned: float = 0.0,
    events: dict[str, float] | None = None,
) -> pd.DataFrame:
    """Synthetic periods: each controller's statistics at BASE changed by `levels[controller]`, with small noise.

    Args:
        adverse, calm: the emotional controller's triggers per 100 steps while a negative emotion dominates, and
            while happiness or none does (claim 8).
        runs: each behaviour's mean run length, steps (claim 9).
        trend: every statistic's change per period in the last half (claim 12).
        kinds: the triggers counted by the dominant emotion (runs since issue 37) are in the table.
        noise: each trial's offset of every statistic (SD), and a tenth of it period by period.
        learned: how much better than its start every learner ends, in energy (and a tenth of it, in collisions %),
            reached after its first tenth of periods (claim 3); the random coordinators stay where the learners start.
        events: each named controller's events % in place of the one its triggers add up to (claim 1).
    """
    rng = np.random.default_rng(7)
    levels = levels or {}
    runs = runs or {"avoid_obstacles": 20.0, "seek_light": 30.0, "wall_following": 500.0}
    rows = []
    for controller in controllers:
        for trial in range(trials):
            offset = {statistic: rng.normal(0, noise) for statistic in BASE}
            for period in range(1, n_periods + 1):
                late = period - n_periods // 2 if period > n_periods // 2 else 0
                row = {"controller": controller, "trial": trial, "period": period, "deaths": 0.0}
                for statistic, base in BASE.items():
                    shift = levels.get(controller, {}).get(statistic, 0.0)
                    row[statistic] = base + shift + offset[statistic] + trend * late + rng.normal(0, noise / 10)
                learning = CONTROLLERS[controller].learning
                if learned and (not learning or period <= n_periods // 10):  # random stays where learners start
                    row["energy"] -= learned
                    row["collisions_pct"] += learned / 10
                shares = {"happiness": 30.0, "sadness": 30.0, "fear": 5.0, "anger": 5.0, "neutral": 30.0}
                triggers = {e: (adverse if e in ledger.NEGATIVE else calm) * share / 100 for e, share in shares.items()}
                for e, share in shares.items():
                    row[f"dominant_{e}_pct"] = share
                    for c, cause in enumerate(CAUSE_NAMES):
                        count = triggers[e] / 100 * PERIOD_STEPS if c == 0 else 0.0  # all by a change of the dominant
                        if kinds:
                            row[trigger_kind_column(e, cause)] = count
                for c, cause in enumerate(CAUSE_NAMES):
                    row[f"triggers_{cause}"] = sum(triggers.values()) / 100 * PERIOD_STEPS if c == 0 else 0.0
                row["events_pct"] = (events or {}).get(controller, sum(triggers.values()))
                for b in BEHAVIOURS:
                    row[f"selections_{b}"] = 10.0
                    row[f"run_length_{b}"] = runs[b] * (1 + rng.normal(0, 0.05))
                rows.append(row)
    return pd.DataFrame(rows)


def _claim(periods: pd.DataFrame, number: int) -> ledger.Claim:
    found = ledger.ledger(periods, Margins())
    assert [c.number for c in found] == list(range(1, 13))
    return found[number - 1]


EXTRA = ("all-emotions", "action-emotion", "action-sensation", "action-random")


def test_every_claim_has_its_statement_and_test():
    for claim in ledger.ledger(_periods(), Margins()):
        assert claim.paper and claim.test and claim.name
        for verdict in (claim.verdict, claim.paper_verdict, claim.null_verdict):
            assert verdict in (ledger.HOLDS, ledger.FAILS, ledger.UNDECIDED)


@pytest.mark.parametrize(
    ("number", "holding", "failing"),
    [
        # 2: non-emotional triggering collides more than the emotional controller.
        (
            2,
            {"nonemotional-triggering": {"collisions_pct": 0.5}},
            {"nonemotional-triggering": {"collisions_pct": -0.5}},
        ),
        # 4: the non-emotional controller collides more, and the trigger swap alone makes at least half of that.
        (
            4,
            {"nonemotional": {"collisions_pct": 1.0}, "nonemotional-triggering": {"collisions_pct": 0.8}},
            {"nonemotional": {"collisions_pct": 1.0}, "nonemotional-triggering": {"collisions_pct": 0.1}},
        ),
        # 5: the emotional controller collides less than each of the other four.
        (
            5,
            {c: {"collisions_pct": 0.3} for c in PAPER[1:]},
            {**{c: {"collisions_pct": 0.3} for c in PAPER[1:]}, "nonemotional-perception": {"collisions_pct": -0.2}},
        ),
        # 6: emotional perception changes neither emotion nor collisions (within the margins).
        (6, {"nonemotional-perception": {"emotion": -0.01}}, {"nonemotional-perception": {"emotion": -0.2}}),
        # 7: … nor does the reinforcement, and the sensation reinforcement travels and keeps energy more.
        (
            7,
            {"nonemotional-reinforcement": {"energy": 0.1, "distance": 0.5}},
            {"nonemotional-reinforcement": {"energy": 0.1, "distance": 0.5, "collisions_pct": 2.0}},
        ),
        # 10: reinforcement from all the emotions does worse than from the dominant one.
        (10, {"all-emotions": {"emotion": -0.2}}, {"all-emotions": {"emotion": 0.1}}),
        # 11: at the action level emotion reinforcement does worse; at the behaviour level alike.
        (
            11,
            {"action-emotion": {"emotion": -0.3}},
            {"action-emotion": {"emotion": -0.3}, "nonemotional-reinforcement": {"emotion": 0.3}},
        ),
    ],
)
def test_a_comparison_holds_when_built_to_and_fails_when_not(number, holding, failing):
    controllers = (*PAPER, "random", "random-interval", *EXTRA)
    assert _claim(_periods(holding, controllers), number).verdict == ledger.HOLDS
    assert _claim(_periods(failing, controllers), number).verdict == ledger.FAILS


def test_event_triggering_holds_with_fewer_decisions_and_fails_on_a_loss_in_emotion():
    interval = [c for c in PAPER if CONTROLLERS[c].triggering == "interval"]
    fewer = {c: 3.0 for c in interval} | {c: 0.5 for c in PAPER if c not in interval}
    assert _claim(_periods(events=fewer), 1).verdict == ledger.HOLDS
    # The paper's measure of overall performance is emotion (§3.5): a loss in it beyond the margin fails the claim,
    # though energy and collisions are unchanged.
    lose = {c: {"emotion": -0.08} for c in PAPER if c not in interval}
    claim = _claim(_periods(lose, events=fewer), 1)
    assert claim.verdict == ledger.FAILS
    parts = ledger.CLAIMS[0].judge(evidence.from_periods(_periods(lose, events=fewer)), Margins()).parts
    assert {p.label: p.verdict for p in parts} == {
        "interval − event events %": ledger.HOLDS,
        "event − interval emotion": ledger.FAILS,
        "event − interval energy": ledger.HOLDS,
        "interval − event collisions %": ledger.HOLDS,
    }
    assert _claim(_periods(events=dict.fromkeys(PAPER, 1.0)), 1).verdict == ledger.FAILS  # no fewer decisions


def test_learning_holds_when_the_learners_improve_and_fails_when_they_end_where_they_start():
    assert _claim(_periods(learned=0.1, n_periods=40), 3).verdict == ledger.HOLDS
    assert _claim(_periods(learned=0.0, n_periods=40), 3).verdict == ledger.FAILS


def test_triggered_more_often_in_adverse_situations():
    assert _claim(_periods(adverse=2.0, calm=1.0), 8).verdict == ledger.HOLDS
    assert _claim(_periods(adverse=1.0, calm=2.0), 8).verdict == ledger.FAILS
    undecided = _claim(_periods(kinds=False), 8)
    assert undecided.verdict == ledger.UNDECIDED and "khepera-emo experiment" in undecided.decide


def test_goal_behaviours_run_shorter_than_wall_following():
    assert _claim(_periods(), 9).verdict == ledger.HOLDS
    long_seek = {"avoid_obstacles": 20.0, "seek_light": 900.0, "wall_following": 500.0}
    assert _claim(_periods(runs=long_seek), 9).verdict == ledger.FAILS


def test_convergence_is_an_equivalence_of_the_last_half_to_no_change_in_every_statistic():
    assert _claim(_periods(trend=0.0), 12).verdict == ledger.HOLDS
    assert _claim(_periods(trend=0.02), 12).verdict == ledger.FAILS  # 0.2 across the half: beyond every margin
    # events % is one of its statistics: a drift of the decisions alone fails it.
    periods = _periods()
    late = periods.period > periods.period.max() // 2
    periods.loc[late, "events_pct"] += 0.05 * (periods.loc[late, "period"] - periods.period.max() // 2)
    claim = _claim(periods, 12)
    assert claim.verdict == ledger.FAILS and "events change" in claim.effect


@pytest.mark.parametrize(
    ("number", "needs", "command"),
    [
        (2, "nonemotional-triggering", "--preset paper"),
        (4, "nonemotional-triggering", "--preset paper"),
        (5, "nonemotional-perception", "--preset paper"),
        (6, "nonemotional-perception", "--preset paper"),
        (7, "nonemotional-reinforcement", "--preset paper"),
        (10, "all-emotions", "--preset claims"),
        (11, "action-emotion", "--preset claims"),
    ],
)
def test_a_claim_without_its_controllers_is_undecided_and_names_the_run_that_decides_it(number, needs, command):
    claim = _claim(_periods(controllers=("emotional", "nonemotional", "random")), number)
    assert claim.verdict == ledger.UNDECIDED and needs in claim.decide and command in claim.decide
    assert "undecided" in claim.line and command in claim.line


def test_an_equivalence_is_three_way():
    rng = np.random.default_rng(3)
    same = rng.normal(0.0, 0.001, 30)
    assert ledger.equivalent("x", same + 0.005, same, margin=0.028).verdict == ledger.HOLDS
    assert ledger.equivalent("x", same + 0.2, same, margin=0.028).verdict == ledger.FAILS
    # Three noisy trials each: no difference is found (two-sided p far from small), and the TOST cannot show the two
    # within the margin either; "no significant difference" is then undecided, neither shown nor refuted.
    a, b = rng.normal(0.0, 0.2, 3), rng.normal(0.0, 0.2, 3)
    part = ledger.equivalent("x", a, b, margin=0.028)
    assert part.verdict == ledger.UNDECIDED and part.p > ledger.ALPHA


def test_no_difference_found_is_not_equivalence_shown():
    claim = _claim(_periods(trials=3, controllers=PAPER, noise=0.2), 6)
    assert claim.verdict == ledger.UNDECIDED and claim.p > ledger.ALPHA


def test_claims_10_and_11_give_a_verdict_on_each_task_measure():
    controllers = (*PAPER, "random", "random-interval", *EXTRA)
    poorer = {"all-emotions": {"emotion": -0.2, "energy": -0.2, "collisions_pct": 1.0}}
    claim = _claim(_periods(poorer, controllers), 10)
    # Deaths: none in either (a tie), so "more deaths" does not hold.
    assert (claim.task_energy, claim.task_collisions, claim.task_deaths) == (ledger.HOLDS, ledger.HOLDS, ledger.FAILS)
    assert "Task measures: energy holds, collisions holds" in claim.line
    # Poorer in emotion only: the emotion verdict holds, the task measures do not.
    claim = _claim(_periods({"all-emotions": {"emotion": -0.2}}, controllers), 10)
    assert claim.verdict == ledger.HOLDS and (claim.task_energy, claim.task_collisions) == (ledger.FAILS, ledger.FAILS)


# --- the paper's own Table 4 ------------------------------------------------------------------------------------


def test_table4_evidence_has_the_papers_means_and_cis():
    paper = evidence.table4()
    t = stats.t.ppf(0.975, evidence.PAPER_TRIALS - 1)
    for controller, cells in PAPER_TABLE4.items():
        rows = paper.late[controller]
        assert len(rows) == evidence.PAPER_TRIALS
        for statistic, (mean, ci) in cells.items():
            values = rows[statistic].to_numpy()
            assert values.mean() == pytest.approx(mean, abs=1e-12)
            half = t * values.std(ddof=1) / np.sqrt(len(values))
            assert half == pytest.approx(max(ci, FLOORS[statistic]), rel=1e-9)


def test_on_table4_the_paper_passes_the_tests_it_can_decide():
    on_paper = ledger.paper_outcomes()
    verdicts = {n: o.verdict for n, o in on_paper.items()}
    assert {n for n, v in verdicts.items() if v == ledger.HOLDS} == {1, 2, 4}
    assert verdicts[5] == ledger.FAILS
    # Every claim the paper says holds (all twelve) either holds on its Table 4, lacks Table 4's data (it names
    # them), or has docs/model.md §10's reason why not.
    for spec in ledger.CLAIMS:
        outcome = on_paper[spec.number]
        if outcome.verdict == ledger.HOLDS:
            assert not spec.on_table4
        elif outcome.missing:
            assert any("Table 4" in m for m in outcome.missing)
        else:
            assert spec.on_table4, f"claim {spec.number} fails the paper's own numbers without a reason"


def test_the_claims_the_paper_overstated_fail_on_its_numbers_for_the_reason_given():
    closest = ledger.paper_outcomes()[5]
    failing = [part for part in closest.parts if part.verdict != ledger.HOLDS]
    assert [p.label.split(" − ")[0] for p in failing] == ["nonemotional-perception", "nonemotional-reinforcement"]
    assert [round(p.p, 3) for p in failing] == [0.058, 0.041]
    assert "0.058" in ledger.CLAIMS[4].on_table4 and "0.041" in ledger.CLAIMS[4].on_table4


# --- the null control -------------------------------------------------------------------------------------------


def test_the_null_control_puts_random_in_each_learners_place_with_trials_of_its_own():
    periods = _periods({"random-interval": {"collisions_pct": 0.7}})
    null = evidence.null_control(periods)
    seen: dict[str, set] = {}
    for controller in (*PAPER, "random", "random-interval"):
        source = controller if not CONTROLLERS[controller].learning else CONTROLLERS[controller].triggering
        source = {"event": "random", "interval": "random-interval"}.get(source, source)
        mine = null.periods[null.periods.controller == controller]
        theirs = periods[(periods.controller == source) & periods.trial.isin(mine.trial.unique())]
        assert len(mine) and np.array_equal(mine.collisions_pct.to_numpy(), theirs.collisions_pct.to_numpy())
        trials = set(mine.trial)
        assert not trials & seen.setdefault(source, set()), f"{controller} shares a trial of {source}"
        seen[source] |= trials
    # Two learners at the same triggers are two independent samples of the non-learner, never one sample twice.
    a, b = (null.late[c].emotion.to_numpy() for c in ("emotional", "nonemotional-perception"))
    assert len(a) and len(b) and not np.array_equal(a, b)
    assert evidence.null_control(periods[periods.controller == "emotional"]).late == {}


def test_a_verdict_the_null_control_earns_too_is_about_the_mechanism():
    # Interval triggering collides more whoever chooses: the learners do, and the random coordinator does too.
    mechanism = {"nonemotional-triggering": {"collisions_pct": 0.6}, "random-interval": {"collisions_pct": 0.6}}
    claim = _claim(_periods(mechanism), 2)
    assert claim.verdict == claim.null_verdict == ledger.HOLDS and claim.about == "the mechanism"
    assert "about the mechanism" in claim.line
    learned = _claim(_periods({"nonemotional-triggering": {"collisions_pct": 0.6}}), 2)
    assert learned.verdict == ledger.HOLDS and learned.null_verdict == ledger.FAILS and not learned.about


def test_claims_csv_has_every_verdict_beside_its_p():
    table = ledger.frame(ledger.ledger(_periods()))
    assert list(table.number) == list(range(1, 13))
    for column in ("verdict", "p", "effect", "decide", "paper_verdict", "paper_p", "null_verdict", "null_p", "about"):
        assert column in table.columns
    assert {"shares", "task_energy", "task_collisions", "task_deaths"} <= set(table.columns)


def test_the_action_levels_task_measures_get_their_own_verdicts():
    controllers = (*PAPER, "random", "random-interval", *EXTRA)
    worse = {"action-emotion": {"emotion": -0.3, "collisions_pct": 3.0, "energy": -0.1}}
    claim = _claim(_periods(worse, controllers), 11)
    assert (claim.task_energy, claim.task_collisions, claim.task_deaths) == (ledger.HOLDS, ledger.HOLDS, ledger.FAILS)
    alike = _claim(_periods({"action-emotion": {"emotion": -0.3}}, controllers), 11)
    assert alike.verdict == ledger.HOLDS and (alike.task_energy, alike.task_collisions) == (ledger.FAILS, ledger.FAILS)


def test_a_claim_about_every_paper_controller_is_not_held_on_some_of_them():
    # Claims 3 and 12 are about every paper controller: on two of the five, parts that all hold leave them
    # undecided, naming the others; a part that fails refutes them all the same.
    few = ("emotional", "nonemotional", "random", "random-interval")
    for number, built in ((3, _periods(learned=0.1, n_periods=40, controllers=few)), (12, _periods(controllers=few))):
        claim = _claim(built, number)
        assert claim.verdict == ledger.UNDECIDED and "nonemotional-perception" in claim.decide, number
    assert _claim(_periods(learned=0.0, n_periods=40, controllers=few), 3).verdict == ledger.FAILS
    assert _claim(_periods(trend=0.02, controllers=few), 12).verdict == ledger.FAILS
    # Claim 1 compares pooled means: on a subset it is another comparison, so it is undecided.
    assert _claim(_periods(controllers=few), 1).verdict == ledger.UNDECIDED


def test_the_null_controls_mark_needs_the_run_to_hold_too():
    # Interval triggering collides more for random, and the learners reverse it: the null control holds, the run
    # does not, and the claim is not "about the mechanism".
    reversed_ = {"random-interval": {"collisions_pct": 0.6}, "nonemotional-triggering": {"collisions_pct": -0.6}}
    claim = _claim(_periods(reversed_), 2)
    assert (claim.verdict, claim.null_verdict, claim.about) == (ledger.FAILS, ledger.HOLDS, "")


def test_the_welch_tests_directions_and_shift():
    from khepera_emo.analysis import significance

    low, high = np.array([0.0, 0.1, 0.2]), np.array([1.0, 1.1, 1.2])
    assert significance.welch(high, low)[2] < 0.01 < 0.99 < significance.welch(low, high)[2]
    # Non-inferiority: a below b by 0.05 is not a loss beyond a margin of 0.5, and is one beyond 0.01.
    a, b = np.array([0.95, 1.0, 1.05]), np.array([1.0, 1.05, 1.1])
    assert significance.welch(a, b, shift=0.5)[2] < 0.01 and significance.welch(a, b, shift=0.01)[2] > 0.5
    same = np.full(4, 0.3)
    assert significance.different(same, same) == 1.0  # no spread, no difference: nothing to reject
