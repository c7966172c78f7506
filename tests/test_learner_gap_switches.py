"""The learner-gap study's switches on the learner (results/learner-gap): each changes what it says and nothing else.

The lamps' readings are the world's (tests/test_world.py, tests/test_world_step.py); here the reinforcement.
"""

from __future__ import annotations

import numpy as np
import pytest

from khepera_emo.config import ControllerConfig
from khepera_emo.controller import Coordinator


def _sensations(steps: int, robots: int, seed: int = 3) -> np.ndarray:
    """(steps, robots, 8) sensations in range, the battery drifting down and jumping up (eating) now and then."""
    rng = np.random.default_rng(seed)
    sensations = rng.random((steps, robots, 8)) * 0.3
    energy = np.clip(1.0 - np.cumsum(rng.choice([0.01, -0.05], (steps, robots), p=[0.9, 0.1]), axis=0), 0, 1)
    sensations[:, :, 0] = 1.0 - energy
    sensations[:, :, 1] = rng.random((steps, robots)) < 0.1  # pain comes and goes: emotions change, triggers fire
    return sensations


def _decisions(config: ControllerConfig, steps: int = 400, robots: int = 3):
    coordinator = Coordinator(["emotional"] * robots, seed=5, controller_config=config)
    return [coordinator.decide(s) for s in _sensations(steps, robots)]


def test_the_homeostatic_reinforcement_is_the_fall_of_hunger_since_the_last_trigger():
    decisions = _decisions(ControllerConfig(reinforcement="homeostatic"))
    plain = _decisions(ControllerConfig())
    hunger = _sensations(400, 3)[:, :, 0]
    last = np.zeros(3)
    triggers = 0
    for step, decision in enumerate(decisions):
        np.testing.assert_allclose(decision.reward, last - hunger[step])
        last = np.where(decision.triggered, hunger[step], last)
        triggers += int(decision.triggered.sum())
    assert triggers >= 10
    # The emotions, their reinforcement (the emotion statistic) and the triggers are the emotional controller's.
    for a, b in zip(decisions, plain, strict=True):
        np.testing.assert_array_equal(a.emotion_reward, b.emotion_reward)
        np.testing.assert_array_equal(a.triggered, b.triggered)
    np.testing.assert_array_equal(plain[-1].reward, plain[-1].emotion_reward)


def test_the_homeostatic_reinforcement_needs_trigger_targets():
    with pytest.raises(ValueError, match="reinforcement"):
        ControllerConfig(reinforcement="homeostatic", targets="smdp")
    with pytest.raises(ValueError, match="reinforcement"):
        ControllerConfig(reinforcement="energy")
