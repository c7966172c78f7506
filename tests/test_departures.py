"""Mechanisms beyond the paper that a user can switch on (docs/departures.md, "beyond the paper"): each changes what
it claims, and each is off by default (the paper's model; the smoke references recompute byte for byte with them
off, tests/test_reference_run.py).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from khepera_emo.config import EmotionConfig, learner_config
from khepera_emo.controller import Coordinator
from khepera_emo.emotion import FEELINGS, EmotionModel
from khepera_emo.run_setup import Setup
from khepera_emo.runs import checkpoint
from khepera_emo.triggering import EventDetector, TriggerCause

HUNGER, SMELL = FEELINGS.index("hunger"), FEELINGS.index("smell")


def _first_feelings(hunger: float, smell: float, **fields) -> np.ndarray:
    """The feelings of step 1 (hormones are 0 there, so a feeling is its sensation, shaped) for one robot."""
    sensations = np.zeros((1, len(FEELINGS)))
    sensations[0, HUNGER], sensations[0, SMELL] = hunger, smell
    return EmotionModel(EmotionConfig(**fields)).step(sensations).feelings[0]


def test_the_paper_feels_smell_whatever_the_battery_holds():
    assert _first_feelings(0.0, 1.0)[SMELL] == 1.0
    assert _first_feelings(0.4, 0.0)[HUNGER] == 0.4


@pytest.mark.parametrize(
    ("satiety", "hunger", "smell"),
    [("hunger", 0.0, 0.0), ("hunger", 0.5, 0.5), ("below", 0.1, 0.0), ("below", 0.5, 1.0)],
)
def test_a_fed_robot_is_indifferent_to_an_open_window(satiety, hunger, smell):
    feelings = _first_feelings(hunger, 1.0, smell_satiety=satiety, satiety_hunger=0.2)
    assert feelings[SMELL] == pytest.approx(smell)
    assert feelings[HUNGER] == pytest.approx(hunger)  # the battery's feeling is the paper's


@pytest.mark.parametrize(
    ("shape", "energy", "felt"), [("squared", 0.6, 0.16), ("below", 0.8, 0.0), ("below", 0.35, 0.5)]
)
def test_the_hunger_feeling_takes_its_shape(shape, energy, felt):
    assert _first_feelings(1.0 - energy, 0.0, hunger_shape=shape, hunger_battery=0.7)[HUNGER] == pytest.approx(felt)


def test_bad_switch_values_are_named():
    with pytest.raises(ValueError, match="smell_satiety='always'"):
        Setup.resolve([("emotion.smell_satiety", "always")])
    with pytest.raises(ValueError, match="event_test='slope'"):
        Setup.resolve([("controller.event_test", "slope")])
    with pytest.raises(ValueError, match="death_penalty=-1"):
        Setup.resolve([("controller.death_penalty", -1)])
    with pytest.raises(ValueError, match="hunger_battery=1.5"):
        Setup.resolve([("emotion.hunger_battery", 1.5)])


def _causes(test: str, values: list[float]) -> list[int]:
    detector = EventDetector(1, config=learner_config(event_test=test))
    return [int(detector.update(np.array([1]), np.array([x]))[1][0]) for x in values]


def test_a_steadily_rising_record_with_a_drop_fires_the_trend_test():
    rising = [0.3 + 0.01 * t for t in range(30)]
    # The 31st value on the line: silent for both (a steady rise is 1.7 σ from the mean, below α = 2).
    assert _causes("mean", [*rising, 0.6])[1:] == [0] * 30
    assert _causes("trend", [*rising, 0.6])[1:] == [0] * 30
    # A dip to 0.5, 0.1 under the line: the mean test sees 0.055 from the mean, under α σ = 0.17; the trend test
    # sees 0.1 from a line it fits exactly.
    assert _causes("mean", [*rising, 0.5])[-1] == 0
    assert _causes("trend", [*rising, 0.5])[-1] == TriggerCause.INTENSITY


def test_the_trend_record_restarts_at_a_trigger_and_reads_as_the_mean_test_on_a_flat_record():
    rng = np.random.default_rng(3)
    flat = list(0.5 + 0.001 * rng.standard_normal(40)) + [0.7] + list(0.7 + 0.001 * rng.standard_normal(20))
    assert _causes("trend", flat) == _causes("mean", flat)


def test_a_switched_off_trend_record_is_not_state_and_an_old_checkpoint_restores(tmp_path):
    detector = EventDetector(3)
    assert detector._sum_tx is None
    detector.update(np.array([0, 1, 2]), np.array([0.3, 0.4, 0.5]))
    del detector._sum_tx  # as the code before the switch saved it
    checkpoint.save(detector, tmp_path / "old.npz")
    fresh = EventDetector(3)
    checkpoint.restore(tmp_path / "old.npz", fresh)
    assert fresh._sum_tx is None and fresh.record_mean.tolist() == [0.3, 0.4, 0.5]


def _trained(death_penalty: float) -> tuple[Coordinator, np.ndarray]:
    """A coordinator of two learning robots after a few triggers, and the Q-value of each robot's last choice."""
    config = dataclasses.replace(learner_config(), death_penalty=death_penalty)
    coordinator = Coordinator(["emotional"] * 2, seed=3, setup=Setup(controller=config))
    rng = np.random.default_rng(0)
    for _ in range(50):
        coordinator.decide(rng.uniform(0, 1, (2, len(FEELINGS))), force=np.ones(2, dtype=bool))
    return coordinator, _last_q(coordinator)


def _last_q(coordinator: Coordinator) -> np.ndarray:
    values = coordinator.networks._values(coordinator.last_states, np.arange(2))
    return values[np.arange(2), coordinator.behaviour]


def test_a_death_that_costs_pulls_the_last_choice_towards_the_penalty():
    coordinator, before = _trained(5.0)
    coordinator.restart(np.array([True, False]), death=True)
    after = _last_q(coordinator)
    assert after[0] < before[0] - 1e-3  # towards −5
    assert after[1] == before[1]  # robot 1 did not die
    # The paper's model (penalty 0) and a restart that is not a death learn nothing there.
    for penalty, death in ((0.0, True), (5.0, False)):
        coordinator, before = _trained(penalty)
        weights = coordinator.networks.get_weights()
        coordinator.restart(np.array([True, True]), death=death)
        np.testing.assert_array_equal(coordinator.networks.get_weights()["output"], weights["output"])
