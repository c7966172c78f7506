"""The action level with a modern learner (`gym.wheels`): PPO driving the wheels through the batched world."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("stable_baselines3", reason="the gym extra is not installed")

from khepera_emo.gym import baseline, wheels  # noqa: E402
from khepera_emo.gym.sb3 import BatchedVecEnv  # noqa: E402
from khepera_emo.gym.vector import SurvivalVectorEnv  # noqa: E402
from khepera_emo.run_setup import Setup  # noqa: E402

TINY = {**wheels.wheel_hyperparameters(), "n_steps": 100, "batch_size": 100, "n_epochs": 1}


def test_the_recorder_sees_every_step_the_agent_is_rewarded_for():
    """R_e recorded per period is the emotion reward the environment paid; energy is the world's, step by step."""
    n, period = 3, 100
    env = SurvivalVectorEnv(n, None, reward="emotion", keep_lamps=True)
    recorder = wheels.WheelRecorder(n, period, Setup.resolve().emotion)
    energies: list[np.ndarray] = []

    def record(observation):
        recorder(observation)
        energies.append(observation.energy.copy())

    vec = BatchedVecEnv(env, on_step=record)
    vec.seed(5)
    vec.reset()
    rng = np.random.default_rng(0)
    rewards = []
    for _ in range(2 * period):
        _, reward, _, _ = vec.step(rng.uniform(-1, 1, (n, 2)))
        rewards.append(reward)
    rewards = np.array(rewards, dtype=float)
    assert len(recorder.periods) == 2 and recorder.steps == 2 * period
    for k, columns in enumerate(recorder.periods):
        steps = slice(k * period, (k + 1) * period)
        assert columns["emotion"] == pytest.approx(rewards[steps].mean(), rel=1e-5)
        assert columns["energy"] == pytest.approx(np.mean(energies[steps]))
        assert columns["events_pct"] == 100.0 and columns[f"selections_{wheels.LEVEL}"] == period


def test_a_tiny_wheel_trial_gives_the_baseline_columns_and_repeats_with_its_seed():
    first = wheels.train_wheels_trial("homeostatic", 200, 100, 1, 0, robots=2, hyperparameters=TINY)
    again = wheels.train_wheels_trial("homeostatic", 200, 100, 1, 0, robots=2, hyperparameters=TINY)
    pd.testing.assert_frame_equal(first, again)
    assert list(first.period) == [1, 2] and set(first.controller) == {"sb3-ppo-wheels"}
    assert {"emotion", "energy", "collisions_pct", "distance", "deaths", "events_pct"} <= set(first.columns)
    other = wheels.train_wheels_trial("homeostatic", 200, 100, 1, 1, robots=2, hyperparameters=TINY)
    assert not np.allclose(first.energy, other.energy)  # another trial, other robots


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"algo": "dqn"}, "algo='dqn' at level='wheels': expected 'ppo'"),
        ({"reinforcement": "pain"}, "reinforcement='pain': expected one of sensation, emotion, homeostatic"),
        ({"steps": 1000, "period": 500}, "steps=1000: expected a multiple of PPO's rollout (256 steps)"),
        ({"robots": 0}, "robots=0: expected an integer >= 1"),
        ({"level": "joints"}, "level='joints': expected one of decisions, wheels"),
    ],
)
def test_bad_wheel_settings_are_named(kwargs, message, tmp_path):
    settings = {"algo": "ppo", "steps": 6400, "period": 3200, "reinforcement": "emotion", "level": "wheels"} | kwargs
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        baseline.run_baseline(baseline.BaselineSettings(seed=1, **settings), tmp_path / "run")


@pytest.mark.slow  # ≈ 1 min: 6,400 steps of 2 robots in a spawned worker, then a resume
def test_a_wheel_baseline_run_writes_its_periods_and_resumes(tmp_path):
    out = tmp_path / "wheels"
    settings = baseline.BaselineSettings(
        "ppo", 6400, 3, trials=1, period=3200, reinforcement="sensation", level="wheels", robots=2
    )
    run = baseline.run_baseline(settings, out, workers=1)
    periods = pd.read_csv(run / "periods.csv")
    assert list(periods.period) == [1, 2] and set(periods.controller) == {"sb3-ppo-wheels"}
    assert (run / "models" / "trial-0.zip").stat().st_size > 0
    (run / "parts" / "trial-0.csv").unlink()
    manifest = (run / "manifest.json").read_text().replace('"state": "finished"', '"state": "running"')
    (run / "manifest.json").write_text(manifest)
    baseline.run_baseline(None, out, resume=True, workers=1)
    pd.testing.assert_frame_equal(pd.read_csv(run / "periods.csv"), periods)
