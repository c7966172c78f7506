"""`SurvivalVectorEnv`: Survival-v0 for N robots stepped together in one `world.BatchedWorld`."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from khepera_emo import task as task_lib
from khepera_emo.arena import world as world_lib
from khepera_emo.config import EmotionConfig
from khepera_emo.emotion import EmotionModel, emotion_reinforcement, sensation_reinforcement
from khepera_emo.gym.common import check_option, survival_observation_space
from khepera_emo.run_setup import Setup
from khepera_emo.worlds import DEFAULT_WORLD

# What a step rewards: R_s (Eq. 14, Survival-v0's), R_e (Eq. 12–13, of the emotion model run on the sensations; the
# named world's emotion config), or the homeostatic drive reduction (the energy gained net of spent in the step,
# Keramati & Gutkin 2014 with the battery as the drive; `ControllerConfig.reinforcement`'s per step).
REWARDS = ("sensation", "emotion", "homeostatic")


class SurvivalVectorEnv(VectorEnv):
    """`Survival-v0` for N robots stepped together in one `world.BatchedWorld`: a gymnasium `VectorEnv`.

    Why gymnasium's VectorEnv and not Stable-Baselines3's VecEnv: it is the interface the `gym` extra's core
    library defines, with an explicit autoreset contract, and CleanRL, RLlib and gymnasium's own vector
    wrappers (e.g. `RecordEpisodeStatistics`) take it as it is; SB3 users get the same task per robot from
    `SurvivalEnv` in SB3's `DummyVecEnv`/`SubprocVecEnv`, which the batched world would not speed up without
    an adapter of SB3's private conventions (its autoreset inside `step`, `terminal_observation`).

    Sub-environment i is `SurvivalEnv` step for step (a test checks it): `reset(seed=k)` gives it the random
    state `RandomState(k + i)` (a list of seeds gives one each), which an episode's world stream is drawn
    from (`task.episode_generator`), as the composer task does after shimmy's `reset(seed=k + i)`. Autoreset is
    gymnasium's NEXT_STEP: the step after a sub-environment's episode ended resets it (its action ignored)
    and returns its first observation with reward 0, not terminated, not truncated. Observations are the
    single space batched (leading axis N); rewards R_s; infos empty.

    Args:
        num_envs: N robots.
        time_limit: seconds of simulated time per episode, None for none (composer's rule: an episode is
            truncated once the robot's physics time reaches it).
        world: a named world (`worlds.WORLDS`): its `world.` values, before the overrides (as `task.make_env`).
        reward: one of `REWARDS`: "sensation" (R_s, Survival-v0's), "emotion" (R_e) or "homeostatic" (ΔE).
        keep_lamps: the episode after a death keeps the lamps as they were (a learning trial's recharge, SPEC §2),
            instead of relighting them all as a new episode does (Survival-v0's); a time limit's still relights.
        emotion_config: the emotion model of the "emotion" reward (default: the named world's).
        **overrides: `WorldConfig` fields by name.

    Raises:
        ValueError: a bad num_envs, time_limit or reward, an unknown world or override.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int,
        time_limit: float | None = None,
        world: str = DEFAULT_WORLD,
        reward: str = "sensation",
        keep_lamps: bool = False,
        emotion_config: EmotionConfig | None = None,
        **overrides: Any,
    ):
        if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r}: expected an integer >= 1")
        if time_limit is not None and (
            not isinstance(time_limit, (int, float)) or not math.isfinite(time_limit) or time_limit <= 0
        ):
            raise ValueError(f"time_limit={time_limit!r}: expected seconds > 0, or None for no limit")
        self.num_envs = int(num_envs)
        self.reward = check_option("reward", reward, REWARDS)
        if not isinstance(keep_lamps, bool):
            raise ValueError(f"keep_lamps={keep_lamps!r}: expected True or False")
        self.keep_lamps = keep_lamps
        self._died = np.zeros(int(num_envs), dtype=bool)  # the episode that just ended ended in a death
        self.world = world_lib.BatchedWorld(self.num_envs, config=task_lib.world_config(world, overrides))
        emotion_config = emotion_config or Setup.resolve((), world=world).emotion
        self._emotions = EmotionModel(emotion_config, n_robots=self.num_envs) if reward == "emotion" else None
        self._energy = np.ones(self.num_envs)  # E at the previous step, for the homeostatic reward
        self._time_limit = math.inf if time_limit is None else float(time_limit)
        self._time = self.world.physics.bind("time")
        self._qpos = self.world.physics.bind("qpos")
        shapes = {
            name: value.shape[1:] for name, value in task_lib.observations(self.world.core.blank_observation()).items()
        }
        self.single_observation_space = survival_observation_space(shapes, self.world.layout)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float64)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._random_states = [np.random.RandomState() for _ in range(self.num_envs)]
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._started = False

    def _start_episodes(self, robots: np.ndarray) -> None:
        """New episodes for these robots: a world stream each from its random state, a fresh start (SPEC §2)."""
        core = self.world.core
        for robot in robots:
            core.generators[robot] = task_lib.episode_generator(self._random_states[robot])
        # The same draws in the same order as SurvivalTask.initialize_episode: the pose, then the readings' noise.
        poses = core.random_free_poses(robots)
        recharged = self._died[robots] if self.keep_lamps else np.zeros(len(robots), dtype=bool)
        for rows, full in ((recharged, False), (~recharged, True)):  # a death's recharge keeps the lamps
            if rows.any():
                self.world.place(robots[rows], poses[rows], full=full)
        fresh = core.look(np.asarray(self._qpos), robots)
        self._energy[robots] = fresh.energy
        if self._emotions is not None:
            mask = np.zeros(self.num_envs, dtype=bool)
            mask[robots] = True
            self._emotions.reset(mask)
        if len(robots) == self.num_envs:
            self.world.last = fresh
        else:
            self.world.last.replace_rows(robots, fresh)

    def _observations(self) -> dict[str, np.ndarray]:
        return {
            name: np.array(value, dtype=np.float64) for name, value in task_lib.observations(self.world.last).items()
        }

    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Starts an episode in every sub-environment.

        Args:
            seed: None (continue each sub-environment's random state), an int k (sub-environment i gets
                `RandomState(k + i)`), or one int-or-None per sub-environment.
            options: unused; must be None or empty.

        Raises:
            ValueError: a seed list of the wrong length, options given.
        """
        if options:
            raise ValueError(f"options={options!r}: SurvivalVectorEnv.reset takes none (expected None or {{}})")
        if isinstance(seed, (int, np.integer)):
            super().reset(seed=int(seed))
            seeds = [int(seed) + i for i in range(self.num_envs)]
        elif seed is None:
            seeds = None
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed has {len(seeds)} entries: expected one per sub-environment ({self.num_envs})")
        if seeds is not None:
            self._random_states = [np.random.RandomState(s) for s in seeds]
        self._died[:] = False  # a reset starts every episode afresh, lamps lit
        self._start_episodes(np.arange(self.num_envs))
        self._autoreset[:] = False
        self._started = True
        return self._observations(), {}

    def step(
        self, actions: np.ndarray
    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One control step of every robot (50 ms); see the class for autoreset.

        Args:
            actions: (N, 2) wheel speeds in [−1, 1] (clipped).

        Raises:
            RuntimeError: step before reset.
            ValueError: actions of the wrong shape or not finite.
        """
        if not self._started:
            raise RuntimeError("step() before reset(): call reset() first")
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != (self.num_envs, 2):
            raise ValueError(f"actions of shape {actions.shape}: expected ({self.num_envs}, 2) wheel speeds in [-1, 1]")
        resetting = self._autoreset.copy()
        # A sub-environment due for its reset steps with its wheels still; the reset then replaces its state.
        observation = self.world.step(np.where(resetting[:, None], 0.0, actions))
        rewards = np.asarray(self._rewards(observation), dtype=np.float64)
        terminated = observation.dead.copy()
        truncated = (np.asarray(self._time) >= self._time_limit) & ~terminated
        if resetting.any():
            self._start_episodes(np.flatnonzero(resetting))
            rewards[resetting] = 0.0
            terminated[resetting] = False
            truncated[resetting] = False
        self._autoreset = terminated | truncated
        self._died = terminated.copy()
        return self._observations(), rewards, terminated, truncated, {}

    def _rewards(self, observation: world_lib.Observation) -> np.ndarray:
        """(N,) this step's rewards (`REWARDS`); the emotion model steps on every step's sensations."""
        if self.reward == "emotion":
            return emotion_reinforcement(self._emotions.step(observation.sensations, validate=False))
        if self.reward == "homeostatic":
            gained, self._energy = observation.energy - self._energy, observation.energy.copy()
            return gained
        return sensation_reinforcement(observation.sensations, validate=False)

    def start_now(self, mask: np.ndarray) -> dict[str, np.ndarray]:
        """Starts the masked sub-environments' next episodes at once (not at their next step): Stable-Baselines3's
        autoreset (`gym.sb3.BatchedVecEnv`). Returns every sub-environment's observation.

        Raises:
            RuntimeError: before reset.
        """
        if not self._started:
            raise RuntimeError("start_now() before reset(): call reset() first")
        robots = np.flatnonzero(np.asarray(mask, dtype=bool))
        if len(robots):
            self._start_episodes(robots)
            self._autoreset[robots] = False
        return self._observations()
