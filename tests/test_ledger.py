"""The ledger (`claims.ledger`): every claim of the paper holds on periods built to hold it, fails on periods built
to fail it, and is undecided without its controllers or data, naming the command that decides it."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from khepera_emo.analysis import claims
from khepera_emo.behaviors import BEHAVIOURS
from khepera_emo.controllers import CONTROLLERS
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
) -> pd.DataFrame:
    """Synthetic periods: each controller's statistics at BASE changed by `levels[controller]`, with small noise.

    Args:
        adverse, calm: the emotional controller's triggers per 100 steps while a negative emotion dominates, and
            while happiness or none does (claim 8).
        runs: each behaviour's mean run length, steps (claim 9).
        trend: every statistic's change per period in the last half (claim 12).
        kinds: the triggers counted by the dominant emotion (runs since issue 37) are in the table.
        noise: each trial's offset of every statistic (SD), and a tenth of it period by period.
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
                shares = {"happiness": 30.0, "sadness": 30.0, "fear": 5.0, "anger": 5.0, "neutral": 30.0}
                triggers = {e: (adverse if e in claims.NEGATIVE else calm) * share / 100 for e, share in shares.items()}
                for e, share in shares.items():
                    row[f"dominant_{e}_pct"] = share
                    for c, cause in enumerate(CAUSE_NAMES):
                        count = triggers[e] / 100 * PERIOD_STEPS if c == 0 else 0.0  # all by a change of the dominant
                        if kinds:
                            row[trigger_kind_column(e, cause)] = count
                for c, cause in enumerate(CAUSE_NAMES):
                    row[f"triggers_{cause}"] = sum(triggers.values()) / 100 * PERIOD_STEPS if c == 0 else 0.0
                row["events_pct"] = sum(triggers.values())
                for b in BEHAVIOURS:
                    row[f"selections_{b}"] = 10.0
                    row[f"run_length_{b}"] = runs[b] * (1 + rng.normal(0, 0.05))
                rows.append(row)
    return pd.DataFrame(rows)


def _claim(periods: pd.DataFrame, number: int) -> claims.Claim:
    found = claims.ledger(periods, Margins())
    assert [c.number for c in found] == list(range(1, 13))
    return found[number - 1]


def test_every_claim_has_its_statement_and_test():
    for claim in claims.ledger(_periods(), Margins()):
        assert claim.paper and claim.test and claim.name
        assert claim.verdict in ("holds", "does not hold", "undecided")


@pytest.mark.parametrize(
    ("number", "holding", "failing"),
    [
        # 2: non-emotional triggering collides more than the emotional controller.
        (
            2,
            {"nonemotional-triggering": {"collisions_pct": 0.5}},
            {"nonemotional-triggering": {"collisions_pct": -0.5}},
        ),
        # 4: swapping the trigger raises collisions more than swapping perception or reinforcement.
        (
            4,
            {
                "nonemotional-triggering": {"collisions_pct": 1.0},
                "nonemotional-perception": {"collisions_pct": 0.3},
                "nonemotional-reinforcement": {"collisions_pct": 0.3},
            },
            {"nonemotional-triggering": {"collisions_pct": 0.3}, "nonemotional-reinforcement": {"collisions_pct": 1.0}},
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
    controllers = (*PAPER, "random", "random-interval", "all-emotions", "action-emotion", "action-sensation")
    assert _claim(_periods(holding, controllers), number).verdict == "holds"
    assert _claim(_periods(failing, controllers), number).verdict == "does not hold"


def test_triggered_more_often_in_adverse_situations():
    assert _claim(_periods(adverse=2.0, calm=1.0), 8).verdict == "holds"
    assert _claim(_periods(adverse=1.0, calm=2.0), 8).verdict == "does not hold"
    undecided = _claim(_periods(kinds=False), 8)
    assert undecided.verdict == "undecided" and "khepera-emo experiment" in undecided.decide


def test_goal_behaviours_run_shorter_than_wall_following():
    assert _claim(_periods(), 9).verdict == "holds"
    long_seek = {"avoid_obstacles": 20.0, "seek_light": 900.0, "wall_following": 500.0}
    assert _claim(_periods(runs=long_seek), 9).verdict == "does not hold"


def test_convergence_is_an_equivalence_of_the_last_half_to_no_change():
    assert _claim(_periods(trend=0.0), 12).verdict == "holds"
    assert _claim(_periods(trend=0.02), 12).verdict == "does not hold"  # 0.2 across the half: beyond every margin


@pytest.mark.parametrize(
    ("number", "needs", "command"),
    [
        (2, "nonemotional-triggering", "--preset paper"),
        (4, "nonemotional-perception", "--preset paper"),
        (6, "nonemotional-perception", "--preset paper"),
        (7, "nonemotional-reinforcement", "--preset paper"),
        (10, "all-emotions", "--preset claims"),
        (11, "action-emotion", "--preset claims" if "action-emotion" in CONTROLLERS else "not built yet"),
    ],
)
def test_a_claim_without_its_controllers_is_undecided_and_names_the_run_that_decides_it(number, needs, command):
    claim = _claim(_periods(controllers=("emotional", "random")), number)
    assert claim.verdict == "undecided" and needs in claim.decide and command in claim.decide
    assert "undecided" in claim.line and command in claim.line


def test_no_difference_found_is_not_equivalence_shown():
    # Three noisy trials each: no difference test would find one (Welch p far from small), and the TOST cannot show
    # the two within the margins either, so "no significant difference" does not hold.
    periods = _periods(trials=3, controllers=PAPER, noise=0.2)
    late = claims.last_half(periods)
    emotional, other = (late[late.controller == c].emotion for c in ("emotional", "nonemotional-perception"))
    assert 0.025 < claims.welch(emotional, other)[2] < 0.975
    claim = _claim(periods, 6)
    assert claim.verdict == "does not hold" and claim.p > 0.025
