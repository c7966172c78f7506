"""The learner-gap study's switches on the learner (results/learner-gap): each changes what it says and nothing else.

The lamps' readings are the world's (tests/test_world.py, tests/test_world_step.py); here the reinforcement and
the lamp inputs.
"""

from __future__ import annotations

import types

import numpy as np
import pytest

from khepera_emo.config import ControllerConfig
from khepera_emo.controller import Coordinator, Sensed
from khepera_emo.run_setup import Setup


def _sensations(steps: int, robots: int, seed: int = 3) -> np.ndarray:
    """(steps, robots, 8) sensations in range, the battery drifting down and jumping up (eating) now and then."""
    rng = np.random.default_rng(seed)
    sensations = rng.random((steps, robots, 8)) * 0.3
    energy = np.clip(1.0 - np.cumsum(rng.choice([0.01, -0.05], (steps, robots), p=[0.9, 0.1]), axis=0), 0, 1)
    sensations[:, :, 0] = 1.0 - energy
    sensations[:, :, 1] = rng.random((steps, robots)) < 0.1  # pain comes and goes: emotions change, triggers fire
    return sensations


def _decisions(config: ControllerConfig, steps: int = 400, robots: int = 3):
    coordinator = Coordinator(["emotional"] * robots, seed=5, setup=Setup(controller=config))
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


def _observed(sensations: np.ndarray, step: int):
    """A world-like observation: the sensations, readings, and lamps that take turns being lit and open."""
    robots = sensations.shape[0]
    light = np.full((robots, 8), 0.01)
    light[:, 2] = 0.5 if step % 3 == 0 else 0.01  # a lamp in sight on every third step
    return types.SimpleNamespace(
        sensations=sensations,
        proximity=np.zeros((robots, 8)),
        light=light,
        lamp_lit=np.tile([True, step % 2 == 0, False], (robots, 1)),
        window_open=np.tile([step % 5 == 0, False, False], (robots, 1)),
    )


def test_the_lamp_inputs_join_the_state_the_networks_take_and_change_nothing_else():
    sensations = _sensations(300, 2)
    runs = {}
    for lamp_inputs in (False, True):
        coordinator = Coordinator(
            ["emotional"] * 2, seed=5, setup=Setup(controller=ControllerConfig(lamp_inputs=lamp_inputs))
        )
        runs[lamp_inputs] = coordinator, [coordinator.step(_observed(s, t))[1] for t, s in enumerate(sensations)]
    with_lamps, plain = runs[True], runs[False]
    assert with_lamps[0].networks.n_state == 8 + 7 and plain[0].networks.n_state == 8
    for a, b in zip(with_lamps[1], plain[1], strict=True):  # the emotions, rewards and triggers are the same
        np.testing.assert_array_equal(a.triggered, b.triggered)
        np.testing.assert_array_equal(a.reward, b.reward)
    # The last trigger's perceived state is the feelings, then the lamps of that step.
    last = max(t for t, d in enumerate(with_lamps[1]) if d.triggered[0])
    expected = _observed(sensations[last], last)
    lamps = [*expected.lamp_lit[0], *expected.window_open[0], last % 3 == 0]
    np.testing.assert_array_equal(with_lamps[0].last_states[0, 8:], np.array(lamps, dtype=float))
    np.testing.assert_array_equal(with_lamps[0].last_states[0, :8], plain[0].last_states[0])


def test_the_lamp_inputs_need_the_worlds_lamp_states():
    coordinator = Coordinator(["emotional"], seed=5, setup=Setup(controller=ControllerConfig(lamp_inputs=True)))
    sensed = Sensed(sensations=np.zeros((1, 8)), proximity=np.zeros((1, 8)), light=np.zeros((1, 8)))
    with pytest.raises(ValueError, match="lamp_inputs"):
        coordinator.step(sensed)


def test_seek_light_stops_at_a_lit_lamp_only_when_asked():
    from khepera_emo import behaviours
    from khepera_emo.config import BehaviourConfig

    rng = np.random.default_rng(2)
    readings = rng.uniform(0.0, 0.3, (200, 16))
    readings[:, 8 + 3] = 0.6  # a light ahead, so that seek light drives
    at_lamp = np.arange(200) < 50
    readings[at_lamp, 3], readings[at_lamp, 8 + 3] = 0.95, 0.9  # touching a lit lamp with a front sensor
    readings[50:100, 3] = 0.95  # … an unlit obstacle that close: no stop
    pushing = behaviours.seek_light(readings)
    stopping = behaviours.seek_light(readings, BehaviourConfig(seek_lamp_stop=0.9))
    assert np.abs(pushing[at_lamp]).sum() > 0
    np.testing.assert_array_equal(stopping[at_lamp], 0.0)
    np.testing.assert_array_equal(stopping[~at_lamp], pushing[~at_lamp])
    with pytest.raises(ValueError, match="seek_lamp_stop"):
        BehaviourConfig(seek_lamp_stop=2.0)
