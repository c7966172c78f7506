"""The action-level controllers (§3.7, the ledger's claim 11): the same Q-learner choosing a primitive action every
step from the feelings and the readings; batches of one level; choosing none of them changes no other run."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest

from khepera_emo.action_control import ACTION_WHEELS, ACTIONS, ActionCoordinator
from khepera_emo.compared_controllers import CONTROLLERS, PAPER_CONTROLLERS, RANDOM_CONTROLLERS, random_baseline
from khepera_emo.controller import Coordinator, Sensed
from khepera_emo.emotion import EmotionModel, emotion_reinforcement, sensation_reinforcement
from khepera_emo.runs.experiment import plan_batches, run_experiment
from khepera_emo.runs.experiment_config import PRESETS, WITH_RANDOMS
from khepera_emo.runs.trial import TrialBatch, level_classes

ACTION_LEVEL = ("action-emotion", "action-sensation", "action-random")


def _sensed(rng: np.random.Generator, n: int) -> Sensed:
    return Sensed(rng.random((n, 8)), rng.random((n, 8)), rng.random((n, 8)))


def test_it_decides_every_step_and_drives_with_the_chosen_actions_wheels():
    rng = np.random.default_rng(2)
    coordinator = ActionCoordinator(list(ACTION_LEVEL), seed=1)
    assert coordinator.networks.n_state == 24 and coordinator.networks.n_choices == len(ACTIONS)
    for _ in range(40):
        wheels, decision = coordinator.step(_sensed(rng, 3))
        assert decision.triggered.all()
        np.testing.assert_array_equal(wheels, ACTION_WHEELS[decision.behaviour])


def test_its_state_is_the_feelings_and_the_readings_and_its_reinforcements_the_papers():
    rng = np.random.default_rng(4)
    coordinator = ActionCoordinator(["action-emotion", "action-sensation"], seed=1)
    model = EmotionModel(n_robots=2)
    for _ in range(20):
        sensed = _sensed(rng, 2)
        _, decision = coordinator.step(sensed)
        state = model.step(sensed.sensations)
        expected = np.concatenate([state.feelings, sensed.proximity, sensed.light], axis=1)
        np.testing.assert_allclose(coordinator.last_states, expected)
        assert decision.reward[0] == pytest.approx(float(emotion_reinforcement(state)[0]))
        assert decision.reward[1] == pytest.approx(float(sensation_reinforcement(sensed.sensations)[1]))


def test_a_learner_of_actions_moves_its_values_and_random_does_not():
    rng = np.random.default_rng(5)
    coordinator = ActionCoordinator(["action-emotion", "action-random"], seed=1)
    before = coordinator.networks.get_weights()
    for _ in range(50):
        coordinator.step(_sensed(rng, 2))
    after = coordinator.networks.get_weights()
    assert not np.array_equal(before["hidden"][0], after["hidden"][0])
    np.testing.assert_array_equal(before["hidden"][1], after["hidden"][1])


def test_the_controllers_their_random_counterpart_and_the_levels_apart():
    for name in ACTION_LEVEL:
        assert CONTROLLERS[name].level == "action" and not CONTROLLERS[name].paper
    assert random_baseline("action-emotion") == random_baseline("action-sensation") == "action-random"
    assert random_baseline("emotional") == "random" and random_baseline("nonemotional") == "random-interval"
    assert RANDOM_CONTROLLERS == ("random", "random-interval")
    assert PRESETS["paper"].controllers == WITH_RANDOMS == (*PAPER_CONTROLLERS, "random", "random-interval")
    assert level_classes(["emotional", "random"])[0] is Coordinator
    assert level_classes(list(ACTION_LEVEL))[0] is ActionCoordinator
    with pytest.raises(ValueError, match="expected one level per batch"):
        level_classes(["emotional", "action-emotion"])
    with pytest.raises(ValueError, match="expected action-level controllers only"):
        ActionCoordinator(["emotional"])
    claims = dataclasses.replace(PRESETS["claims"], workers=2)
    for batch in plan_batches(claims):
        assert len({CONTROLLERS[name].level for name, _ in batch}) == 1
    assert sorted(sum(plan_batches(claims), [])) == sorted((c, t) for c in claims.controllers for t in range(10))


def test_a_run_with_both_levels_writes_each_levels_networks_and_choices(tmp_path):
    config = dataclasses.replace(
        PRESETS["tiny"], controllers=("emotional", "action-emotion", "action-random"), steps=600, workers=1
    )
    run = run_experiment(config, tmp_path / "run")
    periods = pd.read_csv(run / "periods.csv")
    action = periods[periods.controller == "action-emotion"]
    assert (action.events_pct == 100.0).all() and action.selections_forward.notna().all()
    with np.load(run / "networks.npz") as behaviour, np.load(run / "networks-4x25.npz") as actions:
        assert behaviour["hidden"].shape[1:] == (3, 10, 9) and set(behaviour["controller"]) == {"emotional"}
        assert actions["hidden"].shape[1:] == (4, 10, 25) and set(actions["controller"]) == set(ACTION_LEVEL[::2])
    assert json.loads((run / "manifest.json").read_text())["state"] == "finished"


def test_an_action_level_batch_resumes_bit_for_bit(tmp_path):
    from khepera_emo.runs import checkpoint

    whole = TrialBatch(list(ACTION_LEVEL), 400, 100, seed=3)
    whole.run()
    first = TrialBatch(list(ACTION_LEVEL), 400, 100, seed=3)
    first.run(until=200)
    checkpoint.save(first, tmp_path / "c.npz")
    second = TrialBatch(list(ACTION_LEVEL), 400, 100, seed=3)
    checkpoint.restore(tmp_path / "c.npz", second)
    second.run()
    pd.testing.assert_frame_equal(whole.result().periods, second.result().periods)
