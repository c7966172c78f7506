"""The action level with a modern learner: Stable-Baselines3 PPO driving the wheels of `Survival-v0` (claim 11).

§3.7 of the paper recalls that an action-based controller did much worse with emotion-dependent reinforcement than
with sensation-dependent. The ledger's claim 11 tests that with the paper's own Q-learner choosing primitive actions
(`action_control`). This module asks it of a learner made for the action level: PPO (SB3's, as it is) choosing the
two wheel speeds every control step, through the batched `SurvivalVectorEnv` and SB3's `VecEnv` adapter
(`gym.sb3.BatchedVecEnv`), so that it runs at the batched world's speed.

A trial is one agent and its `robots` robots, each living `steps` control steps in its own arena, as the paper's
trials live: a death recharges the robot at a random free pose with the lamps as they were (`keep_lamps`), and the
trial goes on; for the agent a death ends an episode. There is no time limit. Each robot is rewarded by one of
`vector.REWARDS`: R_e (the emotion reinforcement, Eq. 12–13), R_s (the sensation reinforcement, Eq. 14), or the
homeostatic drive reduction (the energy gained net of spent in the step, Keramati & Gutkin 2014).

Whatever the reward, the trial's statistics are SPEC §10's, recorded from every step's world observation as the
batched runner records them (`WheelRecorder`): an emotion model of the world's emotion config runs on the robots'
sensations for the emotion statistic (mean R_e) and the dominant emotions, whatever the agent is rewarded by. A
step is one decision (events 100 %, one choice, "wheels"). Each period's row is the mean over the agent's robots:
one trial, one row per period, as a baseline's other trials.

Hyper-parameters (`wheel_hyperparameters`) are SB3's PPO defaults but for the rollout and minibatch sizes (chosen
for N robots stepping together), with observations and rewards normalised by SB3's `VecNormalize`, as the RL
Baselines3 Zoo does for its MuJoCo locomotion tasks: the three rewards differ in scale by two orders of magnitude
(R_e within ±1, ΔE about 10⁻⁴ a step), and the readings by one.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any

import numpy as np
import pandas as pd

from khepera_emo.arena.world import Observation
from khepera_emo.config import EmotionConfig
from khepera_emo.emotion import EmotionModel, emotion_reinforcement
from khepera_emo.run_setup import Setup
from khepera_emo.runs.statistics import PeriodStatistics
from khepera_emo.triggering import TriggerCause

LEVEL = "wheels"  # a baseline's level: the agent drives the wheels every step
ROBOTS = 32  # robots per agent (per trial): the batched world's rows, SB3's n_envs


class WheelPeriodStatistics(PeriodStatistics):
    """SPEC §10's statistics for an agent that drives the wheels: one choice, made every step."""

    CHOICES = (LEVEL,)


class WheelRecorder:
    """Per-period statistics of N robots driven at the wheel level, from each step's world observation.

    Called with the observation of every step (`BatchedVecEnv(on_step=...)`), before a dead robot is respawned.

    Args:
        n_robots: N.
        period: steps per period (a multiple of 100).
        emotion_config: the emotion model whose R_e and dominant emotion are recorded.
    """

    def __init__(self, n_robots: int, period: int, emotion_config: EmotionConfig):
        self.statistics = WheelPeriodStatistics(n_robots, period)
        self.emotions = EmotionModel(emotion_config, n_robots=n_robots)
        self.period = period
        self.steps = 0
        self.periods: list[dict[str, float]] = []  # each closed period's columns, the mean over the robots
        self._every = np.ones(n_robots, dtype=bool)
        self._choice = np.zeros(n_robots, dtype=np.int64)

    def __call__(self, observation: Observation) -> None:
        state = self.emotions.step(observation.sensations, validate=False)
        cause = TriggerCause.START if self.steps == 0 else TriggerCause.INTERVAL  # a choice every step
        dead = observation.dead.copy()
        self.statistics.record(
            observation.xy,
            observation.energy,
            observation.collision,
            emotion_reinforcement(state),
            self._every,
            np.full(len(dead), int(cause)),
            self._choice,
            state.dominant,
            dead,
        )
        if dead.any():  # SPEC §2: the recharged robot's emotions restart, as the environment's do
            self.emotions.reset(dead)
        self.steps += 1
        if self.steps % self.period == 0:
            columns = self.statistics.close()
            self.periods.append({name: float(np.nanmean(values)) for name, values in columns.items()})


def wheel_hyperparameters() -> dict[str, Any]:
    """SB3 PPO keyword arguments for `ROBOTS` robots stepping together.

    SB3's defaults (learning rate 3·10⁻⁴, γ = 0.99, GAE λ = 0.95, 10 epochs, clip 0.2, no entropy bonus, two
    layers of 64) but for the rollout: 256 steps per robot (8,192 samples for 32 robots; SB3's default is 2,048
    steps of one environment) in minibatches of 2,048. With SB3's 64 a rollout's 1,280 updates took 1.3 times
    its steps' time (profiled at 32 robots); with 2,048 they take a small share of it, and each update sees a
    quarter of the rollout, as it does with SB3's defaults for one environment (2,048 in 32 minibatches of 64
    is a 32nd).
    """
    return {
        "learning_rate": 3e-4,
        "n_steps": 256,
        "batch_size": 2048,
        "n_epochs": 10,
        "gamma": 0.99,
        "gae_lambda": 0.95,
        "clip_range": 0.2,
        "ent_coef": 0.0,
    }


def train_wheels_trial(
    reward: str,
    steps: int,
    period: int,
    seed: int,
    trial: int,
    *,
    robots: int = ROBOTS,
    hyperparameters: dict[str, Any] | None = None,
    model_path: str | os.PathLike | None = None,
    setup: Setup | None = None,
    controller: str = "sb3-ppo-wheels",
) -> pd.DataFrame:
    """Trains one PPO agent on `robots` robots for `steps` control steps each; returns the trial's periods.

    Args:
        reward: `vector.REWARDS`: "emotion", "sensation" or "homeostatic".
        steps: control steps each robot lives (a multiple of `period` and of the rollout, `n_steps`).
        period: steps per statistics period (a multiple of 100).
        seed, trial: the run's seed and this trial's number: the agent's seed is `common.trial_seed`, and robot
            i's world stream is `RandomState(trial_seed + i)`'s (`SurvivalVectorEnv.reset`).
        robots: robots per agent.
        hyperparameters: SB3 PPO keyword arguments (default `wheel_hyperparameters()`).
        model_path: where to save the trained agent (SB3's zip), or None.
        setup: the world and emotion configs the robots live by (`run_setup.Setup`; default: the default world's).
        controller: the periods' controller column.

    Raises:
        ValueError: steps not a multiple of the period or of the rollout.
    """
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    from khepera_emo.gym.common import trial_seed
    from khepera_emo.gym.sb3 import BatchedVecEnv
    from khepera_emo.gym.vector import SurvivalVectorEnv

    kwargs = wheel_hyperparameters() if hyperparameters is None else hyperparameters
    if steps % period or steps % kwargs["n_steps"]:
        raise ValueError(
            f"steps={steps!r}: expected a multiple of the period ({period}) and of the rollout ({kwargs['n_steps']})"
        )
    torch.set_num_threads(1)  # one trial per core: worker processes run side by side
    setup = setup or Setup.resolve()
    env = SurvivalVectorEnv(
        robots, None, reward=reward, keep_lamps=True, emotion_config=setup.emotion, **dataclasses.asdict(setup.world)
    )
    recorder = WheelRecorder(robots, period, setup.emotion)
    agent_seed = trial_seed(seed, trial)
    vec = BatchedVecEnv(env, on_step=recorder)
    vec.seed(agent_seed)
    normalised = VecNormalize(vec, norm_obs=True, norm_reward=True, gamma=kwargs["gamma"])

    class StopAtBudget(BaseCallback):
        """Ends training once every robot has lived its steps."""

        def _on_step(self) -> bool:
            return recorder.steps < steps

    agent = PPO("MultiInputPolicy", normalised, seed=agent_seed, device="cpu", verbose=0, **kwargs)
    agent.learn(total_timesteps=steps * robots, callback=StopAtBudget())
    if recorder.steps < steps:  # not reachable: PPO runs whole rollouts and steps is a multiple of one
        raise RuntimeError(f"trial {trial} stopped after {recorder.steps} of {steps} steps")
    if model_path is not None:
        agent.save(model_path)
    rows = [
        {"controller": controller, "trial": trial, "robot": trial, "period": number, **values}
        for number, values in enumerate(recorder.periods[: steps // period], start=1)
    ]
    return pd.DataFrame(rows)
