"""The paper's three claims as verdicts (`khepera_emo.claims`), on synthetic periods whose answer is known."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from khepera_emo.claims import LEARN_PARTS, claim_lines, claim_verdicts, p_text
from khepera_emo.config import CONTROLLERS
from khepera_emo.sweep import Margins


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


def test_the_report_states_each_verdict_with_its_numbers():
    """claim_lines writes claim_verdicts' verdicts and numbers; nothing is judged twice."""
    periods = _periods_where(collisions_learnt=True, energy_learnt=True, event_fewer=True)
    row = claim_verdicts(periods, Margins())
    event, collisions, learn = claim_lines(periods, Margins())
    assert row["event"] == "holds" and row["event_ratio"] == pytest.approx(5.8)
    assert event.startswith("Event triggering: the interval-triggered controllers run the controller 5.8× as often")
    assert "(2.90 % vs 0.50 %" in event and f"{row['event_energy_diff']:+.3f}" in event
    assert row["event_p"] < 0.001 and event.endswith("holds (p < 0.001).")
    assert collisions.endswith(f"{row['collisions']} (p = {row['collisions_p']:.3f}).")
    assert learn.startswith("All learn") and ": holds (p < 0.001;" in learn
    for part, label in LEARN_PARTS.items():
        assert row[f"learn_{part}_p"] < 0.001 and f"{label} p < 0.001" in learn


def test_without_random_the_learn_verdict_says_what_it_needs():
    periods = _periods_where(collisions_learnt=True, energy_learnt=True)
    lines = claim_lines(periods[periods.controller != "random"], Margins())
    assert lines[-1] == "All learn: undecided (needs the `random` controller: add `--controllers random`)."
    alone = claim_lines(periods[periods.controller == "emotional"], Margins())
    assert alone[0].startswith("Event triggering: undecided") and alone[1].startswith("Fewest collisions: undecided")


@pytest.mark.parametrize(
    ("value", "text"), [(0.0, "p < 0.001"), (0.0009, "p < 0.001"), (0.042, "p = 0.042"), (math.nan, "p: none")]
)
def test_a_p_value_reads_the_same_in_the_report_and_the_sweep_table(value, text):
    assert p_text(value) == text
