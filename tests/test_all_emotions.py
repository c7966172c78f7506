"""The `all-emotions` controller (§3.7, the ledger's claim 10): the emotional controller reinforced by every emotion's
signed intensity, summed; and choosing it changes no other robot's run."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from khepera_emo.compared_controllers import CONTROLLERS, random_baseline
from khepera_emo.controller import Coordinator
from khepera_emo.emotion import EmotionModel, EmotionState, all_emotions_reinforcement, emotion_reinforcement
from khepera_emo.runs.experiment_config import PRESETS
from khepera_emo.runs.trial import TrialBatch


def _state(intensities: list[float]) -> EmotionState:
    valence = np.array([1.0, -1.0, -1.0, -1.0])
    dominant = int(np.argmax(intensities)) if max(intensities) >= 0.2 else -1
    zeros = np.zeros(8)
    return EmotionState(zeros, zeros, np.array(intensities), dominant, zeros, zeros, 1, valence)


@pytest.mark.parametrize(
    ("intensities", "every", "dominant"),
    [
        ([0.5, 0.2, 0.1, 0.0], 0.2, 0.5),  # happy, a little sad and afraid: the sum counts all three
        ([0.1, 0.6, 0.0, 0.3], -0.8, -0.6),  # sad and angry: the dominant one only says −0.6
        ([0.1, 0.1, 0.0, 0.0], 0.0, 0.0),  # below Ith_s: no dominant emotion, and the sum is still 0
        ([0.15, 0.0, 0.05, 0.0], 0.1, 0.0),  # … but the sum sees what the threshold hides
    ],
)
def test_the_reinforcement_sums_every_emotion_with_its_sign(intensities, every, dominant):
    state = _state(intensities)
    assert all_emotions_reinforcement(state) == pytest.approx(every)
    assert emotion_reinforcement(state) == pytest.approx(dominant)


def test_the_coordinator_reinforces_all_emotions_robots_by_the_sum_and_the_others_as_before():
    rng = np.random.default_rng(3)
    coordinator = Coordinator(["emotional", "all-emotions", "nonemotional-reinforcement"], seed=1)
    model = EmotionModel(n_robots=3)
    for _ in range(50):
        sensations = rng.random((3, 8))
        decision = coordinator.decide(sensations)
        state = model.step(sensations)  # the same model, stepped alike: the same emotions
        np.testing.assert_allclose(decision.intensities, state.intensities)
        assert decision.reward[0] == pytest.approx(float(emotion_reinforcement(state)[0]))
        assert decision.reward[1] == pytest.approx(float(all_emotions_reinforcement(state)[1]))
        assert decision.emotion_reward[1] == pytest.approx(float(emotion_reinforcement(state)[1]))  # the statistic


def test_it_is_a_controller_with_its_own_stream_judged_against_random():
    spec = CONTROLLERS["all-emotions"]
    assert (spec.perception, spec.reinforcement, spec.triggering, spec.learning, spec.paper) == (
        "feelings",
        "all-emotions",
        "event",
        True,
        False,
    )
    assert len({s.stream for s in CONTROLLERS.values()}) == len(CONTROLLERS)
    assert random_baseline("all-emotions") == "random"
    assert "all-emotions" in PRESETS["claims"].controllers and "random" in PRESETS["claims"].controllers
    assert "all-emotions" not in PRESETS["paper"].controllers


def test_an_all_emotions_robot_in_the_batch_changes_no_other_robots_run():
    alone = TrialBatch(["emotional"], 1_000, 100, seed=4, robots=[0], trials=[0])
    beside = TrialBatch(["emotional", "all-emotions"], 1_000, 100, seed=4, robots=[0, 700_000], trials=[0, 0])
    alone.run()
    beside.run()
    mine = beside.result().periods
    pd.testing.assert_frame_equal(alone.result().periods, mine[mine.controller == "emotional"].reset_index(drop=True))
