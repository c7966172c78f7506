"""The gymnasium door (khepera_emo.gym): registration, gymnasium's checker, seeds, the semi-MDP against the
batched runner, and the vectorised survival task against single environments."""

from __future__ import annotations

import dataclasses
import importlib
import subprocess
import sys

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="the gym extra is not installed")
from gymnasium.utils.env_checker import check_env  # noqa: E402

from khepera_emo import gym as kgym  # noqa: E402
from khepera_emo.arena.world import BatchedWorld  # noqa: E402
from khepera_emo.behaviours import BEHAVIOURS  # noqa: E402
from khepera_emo.config import WorldConfig  # noqa: E402
from khepera_emo.run_setup import Setup  # noqa: E402
from khepera_emo.runs.trial import TrialBatch  # noqa: E402


def test_importing_without_gymnasium_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "gymnasium", None)  # None in sys.modules makes `import gymnasium` fail
    monkeypatch.delitem(sys.modules, "khepera_emo.gym")
    with pytest.raises(ImportError, match=r'pip install "khepera-emo\[gym\]"'):
        importlib.import_module("khepera_emo.gym")


def test_both_ids_register_from_a_fresh_interpreter():
    code = (
        "import gymnasium\n"
        "survival = gymnasium.make('khepera_emo.gym:khepera-emo/Survival-v0', time_limit=1.0)\n"
        "coordinate = gymnasium.make('khepera_emo.gym:khepera-emo/Coordinate-v0', max_steps=50)\n"
        "print(survival.action_space, coordinate.action_space)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "Box(-1.0, 1.0, (2,), float64) Discrete(3)" in result.stdout


@pytest.mark.parametrize(
    "env_id, kwargs",
    [
        (kgym.SURVIVAL_ID, {"time_limit": 2.0}),
        (kgym.COORDINATE_ID, {"max_steps": 300}),
        (kgym.COORDINATE_ID, {"max_steps": 300, "perception": "sensations", "reinforcement": "sensation"}),
    ],
)
def test_gymnasium_check_env_passes(env_id, kwargs):
    env = gymnasium.make(env_id, **kwargs)
    check_env(env.unwrapped, skip_render_check=True)  # unwrapped: gymnasium.make's own wrappers would warn


def _survival_episode(env, seed, steps=25):
    obs, _ = env.reset(seed=seed)
    rows = [np.concatenate([obs["khepera/position"], obs["sensations"]])]
    for step in range(steps):
        obs, reward, *_ = env.step(np.array([1.0, -0.5 if step % 3 else 0.7]))
        rows.append(np.concatenate([obs["khepera/position"], obs["sensations"], [reward]]))
    return rows


def test_survival_reset_with_a_seed_reproduces_the_episode():
    env = kgym.SurvivalEnv(seed=0)
    first, again = _survival_episode(env, 8), _survival_episode(env, 8)
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(_survival_episode(env, 9)[0], first[0])


def test_survival_first_unseeded_episode_is_robot_0_of_the_batched_world():
    env = kgym.SurvivalEnv(seed=11)
    obs, _ = env.reset()
    np.testing.assert_array_equal(obs["khepera/position"], BatchedWorld(1, seed=11).reset().xy[0])


def test_survival_terminates_when_energy_runs_out():
    env = kgym.SurvivalEnv(seed=2, c_idle=0.05)
    env.reset()
    for _ in range(30):
        obs, reward, terminated, truncated, _ = env.step(np.zeros(2))
        if terminated:
            break
    assert terminated and not truncated and obs["energy"][0] == 0.0


# ----------------------------------------------------------------------------------------------------------
# Coordinate-v0: the semi-MDP


def test_coordinate_follows_the_batched_runner_given_its_choices():
    """Robot 0 of TrialBatch and Coordinate-v0 with the runner's behaviours: the same triggers, states, rewards,
    and the same per-period statistics (`period`), to the last bit.

    Energy runs out fast here, so the comparison crosses deaths (a terminated episode, then reset() without a
    seed respawns the robot as the runner does).
    """
    config = dataclasses.replace(WorldConfig(), c_idle=2e-3)
    triggers = []

    def hook(step, observation, decision, actions):
        if decision.triggered[0]:
            triggers.append((step, int(decision.behaviour[0]), decision.feelings[0].copy(), float(decision.reward[0])))

    batch = TrialBatch(["emotional"], steps=1500, period=500, seed=5, setup=Setup(world=config))
    batch.run(on_step=hook)
    deaths = int(sum(table["deaths"].sum() for table in batch.tables))
    assert deaths >= 2 and len(triggers) > 20

    env = kgym.CoordinateEnv(setup=Setup(world=config), period=500)
    state, info = env.reset(seed=5)
    assert info["cause"] == "start"
    np.testing.assert_array_equal(state, triggers[0][2])
    previous_step, behaviour = triggers[0][0], triggers[0][1]
    compared = 0
    for step, chosen, feelings, reward in triggers[1:]:
        state, r, terminated, truncated, info = env.step(behaviour)
        # The runner's trigger at step n decided on the observation after world step n − 1, where ours stopped.
        assert info["steps"] == step - previous_step and not truncated
        if terminated:  # the runner respawns after the death step; its next trigger is the respawn's START
            assert info["cause"] == "death" and info["deaths"] == 1.0
            state, info = env.reset()
            assert info["cause"] == "start"
        np.testing.assert_array_equal(state, feelings)
        if not terminated:
            assert r == reward
        previous_step, behaviour = step, chosen
        compared += 1
    assert compared == len(triggers) - 1
    while env.trial_steps < batch.steps:  # the last decision runs past the runner's end
        *_, terminated, _, _ = env.step(behaviour)
        if terminated:
            env.reset()
    assert len(env.trial_periods) == len(batch.tables) == 3
    for ours, table in zip(env.trial_periods, batch.tables, strict=True):
        runner = {name: float(table[name].iloc[0]) for name in ours}
        assert ours == pytest.approx(runner, rel=0, abs=0, nan_ok=True)


def _coordinate_episode(env, seed, decisions=12):
    state, _ = env.reset(seed=seed)
    rows = [state]
    for k in range(decisions):
        state, reward, terminated, truncated, info = env.step(k % 3)
        rows.append(np.concatenate([state, [reward, info["steps"]]]))
        if terminated or truncated:
            break
    return np.concatenate(rows)


def test_coordinate_reset_with_a_seed_reproduces_the_episode():
    env = kgym.CoordinateEnv(max_steps=400)
    first = _coordinate_episode(env, 3)
    np.testing.assert_array_equal(_coordinate_episode(env, 3), first)
    assert not np.array_equal(_coordinate_episode(env, 4), first)


def test_coordinate_death_then_reset_respawns_with_the_lamps_as_they_were():
    env = kgym.CoordinateEnv(c_idle=0.01)
    env.reset(seed=1)
    for _ in range(200):
        _, _, terminated, _, info = env.step(1)
        if terminated:
            break
    assert terminated and info["cause"] == "death"
    with pytest.raises(RuntimeError, match="after the robot died"):
        env.step(0)
    core = env.world.core
    lamps = (core.state.windows_left.copy(), core.state.recovery_steps_left.copy())
    state, info = env.reset()
    assert info["cause"] == "start"
    assert env.world.last.energy[0] == 1.0 and state[0] == 0.0  # recharged: feelings start at the sensations
    np.testing.assert_array_equal(core.state.windows_left, lamps[0])
    np.testing.assert_array_equal(core.state.recovery_steps_left, lamps[1])


def test_coordinate_truncation_then_reset_goes_on_from_where_the_robot_is():
    env = kgym.CoordinateEnv(max_steps=40)
    env.reset(seed=2)
    total, truncated = 0, False
    while not truncated:
        state, _, terminated, truncated, info = env.step(2)
        total += info["steps"]
        assert not terminated
    assert total == 40 and info["cause"] in ("time_limit", "dominant", "intensity")
    where = env.world.last.xy.copy()
    again, info = env.reset()
    np.testing.assert_array_equal(again, state)
    np.testing.assert_array_equal(env.world.last.xy, where)
    assert info["cause"] == "forced" and info["steps"] == 0
    _, _, _, _, info = env.step(0)  # the episode goes on with a decision
    assert info["steps"] >= 1


def test_coordinate_selection_resets_restlessness():
    env = kgym.CoordinateEnv(perception="sensations", max_steps=500)
    env.reset(seed=4)
    env.world.core.state.restlessness[0] = 0.5
    state, *_ = env.step(0)
    # The first step after a selection starts restlessness from 0 (SPEC §3): at most one step's rise per step.
    assert env.world.core.state.restlessness[0] < 0.5 and state[2] == env.world.core.state.restlessness[0]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"perception": "feeling"}, "perception='feeling': expected one of 'feelings', 'sensations'"),
        ({"reinforcement": "R_e"}, "reinforcement='R_e': expected one of 'emotion', 'sensation'"),
        ({"max_steps": 0}, "max_steps=0: expected an integer >= 1"),
        ({"c_idel": 1.0}, r"unknown WorldConfig parameter\(s\) \['c_idel'\]"),
    ],
)
def test_coordinate_bad_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        kgym.CoordinateEnv(**kwargs)


def test_coordinate_bad_actions():
    env = kgym.CoordinateEnv(max_steps=100)
    with pytest.raises(RuntimeError, match=r"before reset\(\)"):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=f"action=3: expected a behaviour index 0 … 2 \\({', '.join(BEHAVIOURS)}\\)"):
        env.step(3)


# ----------------------------------------------------------------------------------------------------------
# The vectorised survival task


def test_vector_env_equals_single_environments():
    """Sub-environment i of SurvivalVectorEnv is SurvivalEnv reset with seed k + i, autoresets included."""
    n, seed, steps = 3, 20, 70
    overrides = {"c_idle": 0.02, "c_motor": 0.02}  # a death within 25–50 steps, depending on the wheels
    vector = kgym.SurvivalVectorEnv(n, time_limit=2.0, **overrides)
    singles = [kgym.SurvivalEnv(time_limit=2.0, **overrides) for _ in range(n)]
    obs, _ = vector.reset(seed=seed)
    single_obs = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    done = np.zeros(n, dtype=bool)
    rng = np.random.default_rng(0)
    ends = {"terminated": 0, "truncated": 0}
    for _ in range(steps):
        for i in range(n):
            for name in obs:
                np.testing.assert_array_equal(obs[name][i], single_obs[i][name], err_msg=name)
        actions = np.stack([np.ones(2), np.zeros(2), rng.uniform(-1, 1, 2)])
        obs, rewards, terminated, truncated, _ = vector.step(actions)
        for i, env in enumerate(singles):
            if done[i]:  # NEXT_STEP autoreset: this step is the reset
                single_obs[i], _ = env.reset()
                expected = (0.0, False, False)
            else:
                single_obs[i], reward, term, trunc, _ = env.step(actions[i])
                expected = (reward, term, trunc)
            assert (rewards[i], terminated[i], truncated[i]) == expected
        ends["terminated"] += int(terminated.sum())
        ends["truncated"] += int(truncated.sum())
        done = terminated | truncated
    assert ends["terminated"] >= 2 and ends["truncated"] >= 1  # both kinds of end, and their autoresets, happened
    assert obs["khepera/position"].shape == (n, 2) and obs in vector.observation_space


def test_vector_env_through_make_vec_and_bad_input():
    vector = gymnasium.make_vec(kgym.SURVIVAL_ID, num_envs=2, vectorization_mode="vector_entry_point")
    obs, _ = vector.reset(seed=1)
    assert obs["sensations"].shape == (2, 8)
    with pytest.raises(RuntimeError, match=r"before reset\(\)"):
        kgym.SurvivalVectorEnv(2).step(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="num_envs=0: expected an integer >= 1"):
        kgym.SurvivalVectorEnv(0)
    with pytest.raises(ValueError, match="seed has 3 entries: expected one per sub-environment"):
        kgym.SurvivalVectorEnv(2).reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match=r"actions of shape \(3, 2\)"):
        vector.step(np.zeros((3, 2)))


def test_the_sb3_adapter_of_the_batched_env_equals_single_environments():
    """BatchedVecEnv (SB3's VecEnv over SurvivalVectorEnv): sub-environment i is SurvivalEnv reset with seed k + i,
    SB3's same-step autoreset included (the last observation in infos, the next episode's first returned)."""
    from khepera_emo.gym.sb3 import BatchedVecEnv

    n, seed, steps = 3, 20, 70
    overrides = {"c_idle": 0.02, "c_motor": 0.02}  # a death within 25–50 steps, depending on the wheels
    vec = BatchedVecEnv(kgym.SurvivalVectorEnv(n, time_limit=2.0, **overrides))
    singles = [kgym.SurvivalEnv(time_limit=2.0, **overrides) for _ in range(n)]
    vec.seed(seed)
    obs = vec.reset()
    single_obs = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(steps):
        for i in range(n):
            for name in obs:
                np.testing.assert_array_equal(obs[name][i], single_obs[i][name], err_msg=name)
        actions = np.stack([np.ones(2), np.zeros(2), rng.uniform(-1, 1, 2)])
        obs, rewards, dones, infos = vec.step(actions)
        for i, env in enumerate(singles):
            single_obs[i], reward, term, trunc, _ = env.step(actions[i])
            assert rewards[i] == np.float32(reward) and dones[i] == (term or trunc)
            if dones[i]:
                assert infos[i]["TimeLimit.truncated"] == (trunc and not term)
                for name, value in infos[i]["terminal_observation"].items():
                    np.testing.assert_array_equal(value, single_obs[i][name], err_msg=name)
                single_obs[i], _ = env.reset()
        ends += int(dones.sum())
    assert ends >= 3


def test_the_batched_env_rewards_emotions_or_the_battery_on_request():
    from khepera_emo.emotion import EmotionModel, emotion_reinforcement

    envs = {reward: kgym.SurvivalVectorEnv(2, reward=reward) for reward in ("sensation", "emotion", "homeostatic")}
    emotions = EmotionModel(n_robots=2)
    observed = {reward: env.reset(seed=4)[0] for reward, env in envs.items()}
    energy = observed["sensation"]["energy"][:, 0]
    for _ in range(30):
        actions = np.array([[1.0, 1.0], [1.0, -1.0]])
        steps = {reward: env.step(actions) for reward, env in envs.items()}
        sensations = steps["sensation"][0]["sensations"]
        for reward in envs:  # the same world whatever it rewards
            np.testing.assert_array_equal(steps[reward][0]["sensations"], sensations)
        np.testing.assert_allclose(steps["emotion"][1], emotion_reinforcement(emotions.step(sensations)))
        now = steps["sensation"][0]["energy"][:, 0]
        np.testing.assert_allclose(steps["homeostatic"][1], now - energy)
        energy = now
    with pytest.raises(ValueError, match="reward='pain'"):
        kgym.SurvivalVectorEnv(1, reward="pain")


@pytest.mark.parametrize("keep_lamps", [False, True])
def test_the_batched_env_keeps_the_lamps_through_a_death_on_request(keep_lamps):
    env = kgym.SurvivalVectorEnv(1, keep_lamps=keep_lamps, c_idle=0.02, c_motor=0.02)  # dies within 50 steps
    env.reset(seed=3)
    env.world.core.state.recovery_steps_left[0, 1] = 500  # lamp 1 dark
    for _ in range(100):
        _, _, terminated, _, _ = env.step(np.zeros((1, 2)))
        if terminated[0]:
            break
    assert terminated[0]
    env.step(np.zeros((1, 2)))  # the next episode starts
    dark = env.world.core.state.recovery_steps_left[0, 1]
    assert (dark > 0) == keep_lamps
    env.reset(seed=3)  # a reset relights whatever came before
    assert env.world.core.state.recovery_steps_left[0, 1] == 0
