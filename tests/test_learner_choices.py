"""The learner's open choices (SPEC §7, the learning issue): each is configuration, the paper-literal value is one
setting, and every choice keeps what the runner promises — a robot's trajectory does not depend on its batch, a
checkpoint continues bit for bit, and both doors agree."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from khepera_emo import behaviours
from khepera_emo import gym as kgym
from khepera_emo.agent import ControllerAgent
from khepera_emo.arena.world import BatchedWorld
from khepera_emo.config import LITERAL_LEARNER, ControllerConfig, WorldConfig, learner_config
from khepera_emo.controller import Coordinator
from khepera_emo.qnetworks import N_INPUTS, QNetworks
from khepera_emo.run_setup import Setup
from khepera_emo.runs import checkpoint
from khepera_emo.runs.overrides import parse_override
from khepera_emo.runs.trial import TrialBatch, control_step, run_batch
from khepera_emo.task import make_env
from khepera_emo.triggering import EventDetector, TriggerCause

EVERY_CHOICE = ControllerConfig(
    output_unit="linear",
    targets="smdp",
    step_discount=0.99,
    replay=3,
    replay_capacity=40,
    min_record=10,
    keep_memory=True,
)
COLUMNS = ["emotion", "events_pct", "energy", "collisions_pct", "distance", "deaths"]


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("controller.output_unit", "relu", "output_unit='relu': expected one of"),
        ("controller.targets", "sum", "targets='sum': expected one of"),
        ("controller.step_discount", 1.0, "step_discount=1.0: expected a number in"),
        ("controller.replay", -1, "replay=-1: expected an integer >= 0"),
        ("controller.replay_capacity", 0, "replay_capacity=0: expected an integer >= 1"),
        ("controller.min_record", 0, "min_record=0: expected an integer >= 1"),
        ("controller.keep_memory", "yes", "keep_memory='yes': expected true or false"),
        ("world.empty_battery", "die", "empty_battery='die': expected one of"),
    ],
)
def test_a_bad_choice_is_named(key, value, message):
    with pytest.raises(ValueError, match=message):
        Setup.resolve([(key, value)])


def test_the_literal_learner_is_the_papers_and_set_reaches_every_choice():
    literal = learner_config(LITERAL_LEARNER)
    assert (literal.output_unit, literal.targets, literal.replay, literal.min_record, literal.keep_memory) == (
        "tanh",
        "trigger",
        0,
        1,
        False,
    )
    assert WorldConfig().empty_battery == "recharge"
    assert QNetworks(2, seed=0, config=literal).replay is None
    assert QNetworks(2, seed=0).replay is not None  # the default learner replays
    overrides = [parse_override(text) for text in ("replay=2", "controller.keep_memory=false", "output_unit=tanh")]
    configs = Setup.resolve(overrides).controller
    assert (configs.replay, configs.keep_memory, configs.output_unit) == (2, False, "tanh")
    assert configs.min_record == 10  # the default learner's, untouched by the overrides


def test_a_linear_output_unit_is_beta_w_h_and_its_gradient_is_autograd():
    q = QNetworks(2, seed=0, output_unit="linear")
    rng = np.random.default_rng(2)
    weights = {"hidden": rng.uniform(-2, 2, (2, 3, 10, N_INPUTS)), "output": rng.uniform(-8, 8, (2, 3, 10))}
    q.set_weights(weights)
    states = rng.random((2, 8))
    x = np.concatenate([states, np.ones((2, 1))], axis=1)
    h = np.tanh(0.25 * np.einsum("rbji,ri->rbj", weights["hidden"], x))
    expected = 0.25 * np.einsum("rbj,rbj->rb", weights["output"], h)
    np.testing.assert_allclose(q.values(states), expected, rtol=0, atol=1e-12)
    assert np.abs(expected).max() > 1.0  # beyond what tanh could give

    # One update against torch's autograd of E = ½ (T − Q)² on robot 1's network 2.
    target = 4.0
    Wh = torch.tensor(weights["hidden"][1, 2], requires_grad=True)
    wo = torch.tensor(weights["output"][1, 2], requires_grad=True)
    out = 0.25 * (wo * torch.tanh(0.25 * (Wh @ torch.tensor(x[1])))).sum()
    (0.5 * (target - out) ** 2).backward()
    q.update([1], states[1:2], [2], [target])
    new = q.get_weights()
    np.testing.assert_allclose(new["hidden"][1, 2], weights["hidden"][1, 2] - 0.3 * Wh.grad.numpy(), atol=1e-12)
    np.testing.assert_allclose(new["output"][1, 2], weights["output"][1, 2] - 0.3 * wo.grad.numpy(), atol=1e-12)


def _transitions(config: ControllerConfig, steps: int = 3000):
    """Runs one emotional robot and returns its coordinator and, per trigger, (step, reward) of every step."""
    world = BatchedWorld(1, seed=3)
    coordinator = Coordinator(["emotional"], seed=3, setup=Setup(controller=config))
    observation = world.reset()
    rewards, triggers = [], []
    for step in range(steps):
        observation, decision, _ = control_step(coordinator, world, observation)
        rewards.append(float(decision.reward[0]))
        if decision.triggered[0]:
            triggers.append(step)
    return coordinator, np.array(rewards), triggers


def test_smdp_targets_sum_the_run_discounted_per_step_in_per_step_units():
    config = ControllerConfig(targets="smdp", step_discount=0.99, replay=1, replay_capacity=10_000)
    coordinator, rewards, triggers = _transitions(config)
    memory = coordinator.networks.replay
    stored = int(memory.count[0])
    assert stored == len(triggers) - 1 >= 5  # every trigger after the first stores its transition
    for k in range(stored):
        start, end = triggers[k], triggers[k + 1]  # the run: steps start + 1 … end, the trigger step included
        run = rewards[start + 1 : end + 1]
        tau = len(run)
        expected = (1 - 0.99) * sum(0.99**i * r for i, r in enumerate(run))
        assert memory.rewards[0, k] == pytest.approx(expected, rel=1e-12, abs=1e-15)
        assert memory.discounts[0, k] == pytest.approx(0.99**tau, rel=1e-12)


def test_per_trigger_replay_stores_the_trigger_steps_reward_and_gamma():
    coordinator, rewards, triggers = _transitions(ControllerConfig(replay=2, replay_capacity=10_000))
    memory = coordinator.networks.replay
    n = int(memory.count[0])
    np.testing.assert_array_equal(memory.rewards[0, :n], rewards[triggers[1 : n + 1]])
    np.testing.assert_array_equal(memory.discounts[0, :n], 0.9)


def test_the_replay_memory_keeps_the_newest_transitions():
    coordinator, _, triggers = _transitions(ControllerConfig(replay=1, replay_capacity=4))
    memory = coordinator.networks.replay
    assert memory.count[0] == 4 and memory.head[0] == (len(triggers) - 1) % 4


def test_test_b_waits_for_a_record_of_min_record_values():
    def causes(min_record: int) -> list[int]:
        detector = EventDetector(1, config=ControllerConfig(min_record=min_record))
        out = []
        for x in [0.5, 0.5, 0.7, 0.5, 0.5, 0.5, 0.8]:  # a jump on the 3rd value (record of 2), on the 7th (of 6)
            _, cause = detector.update(np.array([0]), np.array([x]))
            out.append(int(cause[0]))
        return out

    start, jump = int(TriggerCause.START), int(TriggerCause.INTENSITY)
    assert causes(1) == [start, 0, jump, jump, 0, 0, jump]
    assert causes(3) == [start, 0, 0, 0, 0, 0, jump]
    assert causes(7) == [start, 0, 0, 0, 0, 0, 0]


def test_keep_memory_keeps_a_reselected_behaviours_memory_only():
    for keep in (False, True):
        coordinator = Coordinator(["emotional"] * 3, seed=1, setup=Setup(controller=ControllerConfig(keep_memory=keep)))
        coordinator.memory.phase[:] = behaviours.Phase.DONE
        running = np.array([behaviours.AVOID_OBSTACLES, behaviours.SEEK_LIGHT, behaviours.AVOID_OBSTACLES])
        decision = dataclasses.replace(
            _blank_decision(3),
            behaviour=np.array([behaviours.AVOID_OBSTACLES, behaviours.AVOID_OBSTACLES, behaviours.AVOID_OBSTACLES]),
            triggered=np.array([True, True, False]),
        )
        resets = coordinator.memory_resets(decision, running)
        assert resets.tolist() == ([False, True, False] if keep else [True, True, False])


def _blank_decision(n):
    from khepera_emo.controller import Decision

    zeros = np.zeros(n)
    return Decision(
        behaviour=np.zeros(n, dtype=int),
        triggered=np.zeros(n, dtype=bool),
        cause=np.zeros(n, dtype=np.int8),
        emotion_reward=zeros,
        reward=zeros,
        dominant=np.full(n, -1),
        intensities=np.zeros((n, 4)),
        feelings=np.zeros((n, 8)),
        hormones=np.zeros((n, 8)),
    )


def test_every_choice_keeps_a_robots_trajectory_independent_of_its_batch():
    kwargs = dict(steps=2000, period=500, seed=4, setup=Setup(controller=EVERY_CHOICE))
    together = run_batch(["emotional", "nonemotional", "random"], robots=[0, 7, 9], **kwargs)
    alone = run_batch(["nonemotional"], robots=[7], **kwargs)
    np.testing.assert_array_equal(
        together.periods[together.periods.robot == 7][COLUMNS].to_numpy(), alone.periods[COLUMNS].to_numpy()
    )
    for key in ("hidden", "output"):
        np.testing.assert_array_equal(together.weights[key][1], alone.weights[key][0])


@pytest.mark.parametrize("empty_battery", ["recharge", "stay"])
def test_every_choice_resumes_bit_for_bit_with_its_replay_memory_and_run_sums(tmp_path, empty_battery):
    world = WorldConfig(c_idle=1e-3, empty_battery=empty_battery)  # deaths within the run
    batch_args = dict(
        controllers=["emotional", "nonemotional-triggering", "random"],
        steps=2400,
        period=100,
        seed=6,
        setup=Setup(controller=EVERY_CHOICE, world=world),
    )
    first = TrialBatch(**batch_args)
    first.run(until=1300)
    assert first.coordinator.networks.replay.count.max() > 3 and np.any(first.coordinator._run_return != 0)
    path = tmp_path / "000.npz"
    checkpoint.save(first, path)
    restored = checkpoint.restore(path, TrialBatch(**batch_args))
    restored.run()
    whole = TrialBatch(**batch_args)
    whole.run()
    assert restored.result().periods.to_csv() == whole.result().periods.to_csv()
    assert whole.result().periods.deaths.sum() >= 2
    for key, value in whole.result().weights.items():
        np.testing.assert_array_equal(restored.result().weights[key], value)


def test_an_empty_battery_that_stays_leaves_the_robot_at_zero_where_it_is():
    world = WorldConfig(c_idle=2e-3, empty_battery="stay")
    seen = []
    batch = TrialBatch(["random"], steps=1500, period=500, seed=2, setup=Setup(world=world))
    batch.run(on_step=lambda step, obs, decision, actions: seen.append((obs.energy[0], obs.dead[0], obs.xy[0].copy())))
    energy = np.array([e for e, _, _ in seen])
    dead = np.array([d for _, d, _ in seen])
    first = int(np.flatnonzero(energy <= 0)[0])
    assert dead[first] and dead.sum() == np.sum((energy[1:] <= 0) & (energy[:-1] > 0)) + (energy[0] <= 0)
    assert energy[first + 1] == 0.0 or energy[first + 1] < 0.05  # not recharged
    step = np.linalg.norm(seen[first + 1][2] - seen[first][2])
    assert step < 0.01  # not teleported
    assert batch.result().periods.deaths.sum() == dead.sum()


def test_keep_memory_and_min_record_keep_both_doors_together():
    """The dm_env door (make_env + ControllerAgent) and Coordinate-v0 follow the batched runner's robot 0 with
    every choice that changes what the robot does (the learning choices only change which behaviours it picks)."""
    seed = 5
    env = make_env(seed=seed)
    agent = ControllerAgent(env, "emotional", seed=seed, setup=Setup(controller=EVERY_CHOICE))
    timestep = env.reset()
    world = BatchedWorld(1, seed=seed)
    coordinator = Coordinator(["emotional"], seed=seed, setup=Setup(controller=EVERY_CHOICE))
    observation = world.reset()
    triggers = []
    for step in range(1500):
        timestep = env.step(agent.step(timestep))
        observation, decision, _ = control_step(coordinator, world, observation)
        assert agent.last.behaviour[0] == decision.behaviour[0]
        np.testing.assert_array_equal(timestep.observation["sensations"], observation.sensations[0])
        if decision.triggered[0]:
            triggers.append((step, int(decision.behaviour[0]), decision.feelings[0].copy()))
    assert len(triggers) > 5 and len({b for _, b, _ in triggers}) > 1

    coordinate = kgym.CoordinateEnv(setup=Setup(controller=EVERY_CHOICE))
    state, _ = coordinate.reset(seed=seed)
    np.testing.assert_array_equal(state, triggers[0][2])
    for (previous, behaviour, _), (step, _, feelings) in zip(triggers, triggers[1:], strict=False):
        state, _, terminated, _, info = coordinate.step(behaviour)
        assert not terminated and info["steps"] == step - previous
        np.testing.assert_array_equal(state, feelings)


def test_coordinate_refuses_an_empty_battery_that_stays():
    with pytest.raises(ValueError, match="empty_battery='stay': expected 'recharge'"):
        kgym.CoordinateEnv(setup=Setup(world=WorldConfig(empty_battery="stay")))
