"""Layer 2: the composer door — specs, dm_env conformance, and agreement with the batched runner."""

from __future__ import annotations

import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

from khepera_emo.arena import model as model_lib
from khepera_emo.arena.world import BatchedWorld
from khepera_emo.config import WorldConfig
from khepera_emo.emotion import sensation_reinforcement
from khepera_emo.task import episode_generator, make_env


class SurvivalEnvConformanceTest(test_utils.EnvironmentTestMixin, absltest.TestCase):
    """dm_env's own conformance checks on make_env()."""

    def make_object_under_test(self):
        return make_env(seed=0, time_limit=2.0)


def test_specs_and_first_observation():
    env = make_env(seed=1)
    spec = env.action_spec()
    assert spec.shape == (2,) and np.all(spec.minimum == -1) and np.all(spec.maximum == 1)
    shapes = {name: s.shape for name, s in env.observation_spec().items()}
    assert shapes == {
        "khepera/proximity": (8,),
        "khepera/light": (8,),
        "khepera/position": (2,),
        "khepera/heading": (1,),
        "sensations": (8,),
        "energy": (1,),
        "lamps": (3, 2),
    }
    timestep = env.reset()
    assert timestep.first()
    assert timestep.observation["energy"][0] == 1.0
    np.testing.assert_array_equal(timestep.observation["lamps"][:, 0], 1.0)
    for _ in range(20):
        timestep = env.step(np.array([1.0, 0.5]))
        for value in timestep.observation.values():
            assert np.all(np.isfinite(value))
    expected = sensation_reinforcement(timestep.observation["sensations"])
    assert timestep.reward == pytest.approx(float(expected))


def test_both_doors_agree_step_for_step():
    """The same seed and actions give the same positions and sensations through both doors."""
    env = make_env(seed=11)
    world = BatchedWorld(1, seed=11)
    timestep, first = env.reset(), world.reset()
    np.testing.assert_array_equal(timestep.observation["khepera/position"], first.xy[0])
    np.testing.assert_array_equal(timestep.observation["sensations"], first.sensations[0])
    rng = np.random.default_rng(3)
    for step in range(200):
        action = rng.uniform(-1.2, 1.2, 2)
        if step % 9 == 0:
            env.task.behaviour_selected()
            world.behaviour_selected(np.array([True]))
        timestep, observation = env.step(action), world.step(action[None])
        np.testing.assert_array_equal(timestep.observation["khepera/position"], observation.xy[0])
        np.testing.assert_array_equal(timestep.observation["khepera/heading"], observation.heading)
        np.testing.assert_array_equal(timestep.observation["sensations"], observation.sensations[0])
        np.testing.assert_array_equal(timestep.observation["khepera/proximity"], observation.proximity[0])


def test_runner_and_composer_compile_the_same_model():
    env = make_env(seed=0)  # keep the env alive: its physics is a weak proxy
    composer_model = env.physics.model.ptr
    runner_model = model_lib.compile_mjcf(model_lib.build_world_mjcf(WorldConfig().control_dt))
    for size in ("nq", "nv", "nu", "nbody", "ngeom", "nsite", "nsensor", "nsensordata", "nhistory", "nkey"):
        assert getattr(composer_model, size) == getattr(runner_model, size), size
    for field in ("geom_size", "geom_pos", "geom_quat", "body_mass", "body_pos", "geom_friction", "geom_condim"):
        np.testing.assert_array_equal(getattr(composer_model, field), getattr(runner_model, field), err_msg=field)
    for field in ("actuator_gainprm", "actuator_biasprm", "sensor_type", "sensor_historyadr", "site_pos"):
        np.testing.assert_array_equal(getattr(composer_model, field), getattr(runner_model, field), err_msg=field)
    assert composer_model.opt.timestep == runner_model.opt.timestep
    assert composer_model.opt.integrator == runner_model.opt.integrator
    assert composer_model.opt.cone == runner_model.opt.cone


def test_episode_ends_with_discount_zero_when_energy_runs_out():
    env = make_env(seed=2, c_idle=0.05)
    env.reset()
    steps = 0
    timestep = env.step(np.zeros(2))
    while not timestep.last():
        timestep = env.step(np.zeros(2))
        steps += 1
        assert steps < 100
    assert timestep.discount == 0.0
    assert timestep.observation["energy"][0] == 0.0


def test_time_limit_is_seconds_of_simulated_time():
    env = make_env(seed=2, time_limit=1.0)
    timestep = env.reset()
    steps = 0
    while not timestep.last():
        timestep = env.step(np.zeros(2))
        steps += 1
    assert steps == 20  # 1 s of 50 ms control steps
    assert timestep.discount == 1.0


def test_behaviour_selected_resets_restlessness():
    env = make_env(seed=4)
    env.reset()
    for _ in range(30):
        timestep = env.step(np.zeros(2))
    assert timestep.observation["sensations"][2] == pytest.approx(30 * WorldConfig().restlessness_up)
    env.task.behaviour_selected()
    timestep = env.step(np.zeros(2))
    assert timestep.observation["sensations"][2] == pytest.approx(WorldConfig().restlessness_up)


def test_overrides_reach_the_world():
    env = make_env(seed=0, window_steps=7, c_idle=0.001)
    assert env.task.config.window_steps == 7
    env.reset()
    timestep = env.step(np.zeros(2))
    assert timestep.observation["energy"][0] == pytest.approx(1 - 0.001)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"windw_steps": 3}, r"unknown WorldConfig parameter\(s\) \['windw_steps'\]: expected one of"),
        ({"window_steps": -1}, "window_steps=-1: expected an integer >= 1"),
        ({"seed": "x"}, "seed='x'"),
        ({"time_limit": -2.0}, "time_limit=-2.0"),
    ],
)
def test_make_env_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_env(**kwargs)


def test_bad_action_shape_through_the_env():
    env = make_env(seed=0)
    env.reset()
    with pytest.raises(ValueError, match=r"action of shape \(3,\)"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="expected finite numbers"):
        env.step(np.array([np.nan, 0.0]))


def _episode(env, steps=30):
    """Positions and sensations of one episode under fixed actions (a reset, then `steps` steps)."""
    timestep = env.reset()
    rows = [np.concatenate([timestep.observation["khepera/position"], timestep.observation["sensations"]])]
    for step in range(steps):
        timestep = env.step(np.array([1.0, 0.3 if step % 2 else -0.2]))
        rows.append(np.concatenate([timestep.observation["khepera/position"], timestep.observation["sensations"]]))
    return np.array(rows)


def test_later_episodes_draw_from_the_random_state():
    """SPEC §2: episode 1 is robot 0 of SeedSequence(s); later ones come from RandomState(s), reproducibly."""
    first, second = make_env(seed=6), make_env(seed=6)
    episodes = [_episode(first), _episode(first)]
    np.testing.assert_array_equal(_episode(second), episodes[0])
    np.testing.assert_array_equal(_episode(second), episodes[1])
    assert not np.array_equal(episodes[0][0], episodes[1][0])  # a new start pose
    # The second episode's stream is the one episode_generator draws from the environment's RandomState(6).
    expected = episode_generator(np.random.RandomState(6))
    world = BatchedWorld(1, seed=0)
    world.core.generators[0] = expected
    np.testing.assert_array_equal(world.reset().xy[0], episodes[1][0, :2])


def test_a_replaced_random_state_reproduces_the_first_episode():
    """Replacing the random_state before a reset (what shimmy's reset(seed=k) does) makes it reproducible."""
    env = make_env(seed=6)
    seeded = _episode(env)
    episodes = []
    for _ in range(2):
        env._random_state = np.random.RandomState(42)  # shimmy's np_random setter does exactly this
        episodes.append(_episode(env))
    np.testing.assert_array_equal(episodes[0], episodes[1])
    assert not np.array_equal(episodes[0], seeded)


def test_episode_generator_is_a_function_of_the_random_state():
    a = episode_generator(np.random.RandomState(3)).random(4)
    np.testing.assert_array_equal(a, episode_generator(np.random.RandomState(3)).random(4))
    assert not np.array_equal(a, episode_generator(np.random.RandomState(4)).random(4))
    assert episode_generator(np.random.default_rng(3)).random() == episode_generator(np.random.default_rng(3)).random()
    with pytest.raises(TypeError, match="random_state=7: expected a numpy RandomState or Generator"):
        episode_generator(7)
