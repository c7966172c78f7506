"""`BatchedVecEnv`: Stable-Baselines3's `VecEnv` over `SurvivalVectorEnv`, so that SB3's learners (PPO, A2C, …)
step N robots in one batched world at its speed instead of N composer environments in a `DummyVecEnv`.

SB3's conventions differ from gymnasium's vector API in three ways, and this adapter does only those: a finished
sub-environment's next episode starts within the same `step` (its last observation goes to
`infos[i]["terminal_observation"]`, and `infos[i]["TimeLimit.truncated"]` says whether it was cut by the time
limit); `dones` is terminated or truncated; seeds come through `VecEnv.seed` before `reset`. Sub-environment i
is `SurvivalEnv` reset with seed k + i, episode after episode (tests/test_gym.py).

    from stable_baselines3 import PPO
    env = BatchedVecEnv(SurvivalVectorEnv(16, time_limit=500.0, reward="emotion"))
    PPO("MultiInputPolicy", env).learn(100_000)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from khepera_emo.arena.world import Observation
from khepera_emo.gym.vector import SurvivalVectorEnv


class BatchedVecEnv(VecEnv):
    """SB3's VecEnv over a `SurvivalVectorEnv` (see the module).

    Args:
        env: the batched vector env; its sub-environments are this VecEnv's.
        on_step: called with the world's observation after every step, before the finished sub-environments
            start their next episodes (a recorder's hook, `gym.wheels.WheelRecorder`); its arrays are reused.
    """

    def __init__(self, env: SurvivalVectorEnv, on_step: Callable[[Observation], None] | None = None):
        if not isinstance(env, SurvivalVectorEnv):
            raise ValueError(f"env={env!r}: expected a SurvivalVectorEnv")
        self.env = env
        self.on_step = on_step
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> dict[str, np.ndarray]:
        """Starts every sub-environment's episode: sub-environment i with the seed `seed()` gave it, if any."""
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        observations, _ = self.env.reset(seed=seeds)
        self._reset_seeds()
        self._reset_options()
        return observations

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float64)

    def step_wait(self) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """One control step of every robot; the finished ones start their next episodes at once (SB3's autoreset)."""
        observations, rewards, terminated, truncated, _ = self.env.step(self._actions)
        dones = terminated | truncated
        if self.on_step is not None:
            self.on_step(self.env.world.last)
        infos: list[dict[str, Any]] = [
            {"TimeLimit.truncated": bool(truncated[i] and not terminated[i])} for i in range(self.num_envs)
        ]
        if dones.any():
            for i in np.flatnonzero(dones):
                infos[i]["terminal_observation"] = {name: value[i].copy() for name, value in observations.items()}
            observations = self.env.start_now(dones)
        return observations, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.env.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        """The batched env's attribute, once per sub-environment asked for (they share one env)."""
        return [getattr(self.env, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self.env, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        method = getattr(self.env, method_name)
        return [method(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices=None) -> Sequence[bool]:
        return [False for _ in self._get_indices(indices)]
