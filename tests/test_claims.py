"""The paper's three claims as verdicts (`khepera_emo.analysis.claims`), on synthetic periods whose answer is known."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from khepera_emo.analysis import ledger, significance
from khepera_emo.analysis.claims import LEARN_PARTS, claim_lines, claim_verdicts, p_text
from khepera_emo.compared_controllers import CONTROLLERS
from khepera_emo.runs.sweep import Margins


def _periods_where(collisions_learnt: bool, energy_learnt: bool, event_fewer: bool = False) -> pd.DataFrame:
    """Synthetic periods of the paper's controllers and random: 6 trials × 20 periods. A learnt statistic is
    better in the last half than at the start and than random's; an unlearnt one stays at random's level. With
    `event_fewer` the event-triggered controllers trigger on 0.5 % of steps and the interval ones on 2.9 %."""
    rng = np.random.default_rng(0)
    rows = []
    events_pct = {"event": 0.5, "interval": 2.9}
    for controller in [*(name for name, spec in CONTROLLERS.items() if spec.paper), "random"]:
        learner = controller != "random"
        for trial in range(6):
            for period in range(1, 21):
                late = period > 10
                energy = 0.5 + (0.2 if learner and energy_learnt and late else 0.0)
                collisions = 2.0 - (1.5 if learner and collisions_learnt and late else 0.0)
                rows.append(
                    {
                        "controller": controller,
                        "trial": trial,
                        "period": period,
                        "emotion": 0.0,
                        "events_pct": events_pct[CONTROLLERS[controller].triggering] if event_fewer else 1.0,
                        "energy": energy + rng.normal(0, 0.01),
                        "collisions_pct": collisions + rng.normal(0, 0.05),
                        "distance": 1.0,
                    }
                )
    return pd.DataFrame(rows)


@pytest.mark.parametrize(
    ("collisions_learnt", "energy_learnt", "verdict", "energy_p_small", "collisions_p_small"),
    [
        (True, True, "holds", True, True),
        (True, False, "does not hold", False, True),
        (False, True, "does not hold", True, False),
    ],
)
def test_the_learn_verdict_reports_which_part_fails(
    collisions_learnt, energy_learnt, verdict, energy_p_small, collisions_p_small
):
    row = claim_verdicts(_periods_where(collisions_learnt, energy_learnt), Margins())
    assert row["learn"] == verdict
    for part, small in [("energy", energy_p_small), ("collisions", collisions_p_small)]:
        for against in ("start", "random"):
            assert (row[f"learn_{part}_{against}_p"] < 0.025) is small, (part, against, row)
    assert row["learn_p"] == max(row[f"learn_{part}_p"] for part in LEARN_PARTS)


def test_the_sweep_row_takes_the_ledgers_verdicts_and_numbers():
    """claim_verdicts' event, collisions and learn are the ledger's claims 1, 5 and 3: nothing is judged twice."""
    periods = _periods_where(collisions_learnt=True, energy_learnt=True, event_fewer=True)
    row = claim_verdicts(periods, Margins())
    judged = {claim.number: claim for claim in ledger.ledger(periods)}
    assert (row["event"], row["event_p"]) == (judged[1].verdict, judged[1].p)
    assert (row["collisions"], row["collisions_p"]) == (judged[5].verdict, judged[5].p)
    assert (row["learn"], row["learn_p"]) == (judged[3].verdict, judged[3].p)
    assert row["event_ratio"] == pytest.approx(5.8)
    # Every trial triggers at exactly its controller's rate: the ratio's CI is the ratio itself.
    assert (row["event_ratio_low"], row["event_ratio_high"]) == pytest.approx((5.8, 5.8))
    assert "5.8× fewer decisions" in judged[1].line
    for part in LEARN_PARTS:
        assert row[f"learn_{part}_p"] < 0.001
    # The emotion of these periods is 0 everywhere: no controller learns its objective.
    (objective,) = claim_lines(periods, Margins())
    assert objective.startswith("Learns its objective") and ": 0 of 5 — " in objective


def test_without_random_the_learn_verdict_says_what_it_needs():
    periods = _periods_where(collisions_learnt=True, energy_learnt=True)
    assert claim_verdicts(periods[periods.controller != "random"], Margins())["learn"] == "needs random"
    learn = ledger.ledger(periods[periods.controller != "random"])[2]
    assert learn.verdict == "undecided" and "needs random" in learn.decide and "--preset quick" in learn.decide
    event, collisions = (c.verdict for c in ledger.ledger(periods[periods.controller == "emotional"])[0:5:4])
    assert event == collisions == "undecided"


@pytest.mark.parametrize(
    ("value", "text"), [(0.0, "p < 0.001"), (0.0009, "p < 0.001"), (0.042, "p = 0.042"), (math.nan, "p: none")]
)
def test_a_p_value_reads_the_same_in_the_report_and_the_sweep_table(value, text):
    assert p_text(value) == text


EVENT = [name for name, spec in CONTROLLERS.items() if spec.paper and spec.triggering == "event"]
PAPER = [name for name, spec in CONTROLLERS.items() if spec.paper]


@pytest.mark.parametrize(("loss", "verdict"), [(0.02, "holds"), (0.10, "does not hold")])
def test_event_triggering_holds_only_within_the_energy_margin(loss, verdict):
    periods = _periods_where(collisions_learnt=True, energy_learnt=True, event_fewer=True)
    periods.loc[periods.controller.isin(EVENT), "energy"] -= loss
    row = claim_verdicts(periods, Margins(energy=0.05))
    assert row["event_energy_diff"] == pytest.approx(-loss, abs=0.01)
    assert row["event"] == verdict


def test_the_ratio_ci_covers_the_ratio_and_narrows_with_less_noise():
    periods = _periods_where(collisions_learnt=True, energy_learnt=True, event_fewer=True)
    noise = np.random.default_rng(1).normal(0, 0.05, len(periods))
    noisy = periods.assign(events_pct=periods.events_pct * np.exp(noise))
    quieter = periods.assign(events_pct=periods.events_pct * np.exp(noise / 10))
    wide, narrow = claim_verdicts(noisy, Margins()), claim_verdicts(quieter, Margins())
    assert wide["event_ratio_low"] < 5.8 < wide["event_ratio_high"]
    assert wide["event_ratio_low"] < narrow["event_ratio_low"] <= narrow["event_ratio_high"] < wide["event_ratio_high"]


def test_fewest_collisions_holds_when_the_emotional_controller_collides_least():
    periods = _periods_where(collisions_learnt=True, energy_learnt=True)
    periods.loc[periods.controller == "emotional", "collisions_pct"] -= 0.4
    periods.loc[periods.controller == "nonemotional", "collisions_pct"] -= 0.3  # the closest other
    row = claim_verdicts(periods, Margins())
    assert row["collisions"] == "holds" and row["collisions_closest"] == "nonemotional"
    assert row["collisions_diff"] == pytest.approx(-0.1, abs=0.03)
    periods.loc[periods.controller == "nonemotional", "collisions_pct"] -= 0.2  # now it collides least
    assert claim_verdicts(periods, Margins())["collisions"] == "does not hold"


def test_one_controller_that_does_not_learn_fails_all_learn():
    periods = _periods_where(collisions_learnt=True, energy_learnt=True)
    late = (periods.controller == "nonemotional-reinforcement") & (periods.period > 10)
    periods.loc[late, "energy"] -= 0.2  # back to its start's, and random's, level
    row = claim_verdicts(periods, Margins())
    assert row["learn"] == "does not hold" and row["learn_energy_random_p"] > 0.025
    assert row["learn_collisions_start_p"] < 0.001  # the other parts still pass


def test_a_run_with_some_of_the_paper_controllers_is_undecided_where_a_claim_needs_the_rest():
    periods = _periods_where(collisions_learnt=True, energy_learnt=True, event_fewer=True)
    some = periods[periods.controller.isin(["emotional", "nonemotional", "random"])]
    row = claim_verdicts(some, Margins())
    assert row["paper_controllers"] == 2
    assert row["collisions"] == "undecided"  # claim 5 needs all four others
    assert claim_verdicts(periods, Margins())["collisions"] != "undecided"


def test_the_tests_match_scipy_and_skip_non_finite_values():
    rng = np.random.default_rng(2)
    a, b = rng.normal(1.0, 0.3, 7), rng.normal(0.8, 0.5, 9)
    difference, half, p = significance.welch(a, b, shift=0.1)
    assert p == pytest.approx(stats.ttest_ind(a + 0.1, b, equal_var=False, alternative="greater").pvalue, rel=1e-9)
    low, high = stats.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    assert (difference - half, difference + half) == pytest.approx((low, high), rel=1e-9)
    assert significance.welch(np.append(a, np.nan), b, shift=0.1) == pytest.approx((difference, half, p))
    after, before = rng.normal(1.0, 0.2, 8), rng.normal(0.9, 0.2, 8)
    assert significance.paired(after, before)[2] == pytest.approx(
        stats.ttest_rel(after, before, alternative="greater").pvalue, rel=1e-9
    )


def test_equal_values_have_no_variance():
    # numpy's variance of six copies of 0.1 is 2e-34, not 0: a t-test on it would give an arbitrary p.
    same = np.full(6, 0.1)
    assert significance.welch(same, same + 0.0) == (0.0, 0.0, 1.0)
    assert significance.welch(same + 1e-3, same)[1:] == (0.0, 0.0)
    assert significance.paired(same, same)[1:] == (0.0, 1.0)


def test_a_start_up_transient_is_not_learning():
    # Every coordinator, random included, collides more in its first periods (a transient, not learning): the
    # comparison with the start passes, the comparison of each change with random's own change does not.
    periods = _periods_where(collisions_learnt=False, energy_learnt=True)
    periods.loc[periods.period <= 2, "collisions_pct"] += 1.0
    row = claim_verdicts(periods, Margins())
    assert row["learn_collisions_start_p"] < 0.001
    assert row["learn_beyond_random_collisions_p"] > 0.025
    assert row["learn_beyond_random_energy_p"] < 0.001  # the energy was learnt: +0.2 against random's 0
    learn = ledger.ledger(periods)[2].line
    assert "against random's own change: energy p < 0.001, collisions p = " in learn
