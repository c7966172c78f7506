"""Gymnasium environments over the Khepera world: the survival task and the paper's decision problem.

Importing this module registers two ids with gymnasium (1.x), so that from a fresh interpreter

    env = gymnasium.make("khepera_emo.gym:khepera-emo/Survival-v0")
    env = gymnasium.make("khepera_emo.gym:khepera-emo/Coordinate-v0", perception="sensations")

work (gymnasium imports the module named before the colon). It needs the optional extra `gym`
(`pip install "khepera-emo[gym]"`: gymnasium, shimmy, stable-baselines3); the rest of the package does not.

- `khepera-emo/Survival-v0` (`SurvivalEnv`): the composer door (`task.make_env`) through shimmy. Action: the two
  wheel speeds, `Box(-1, 1, (2,))`; observation: a `Dict` of make_env's observations with their bounds; reward:
  R_s (Eq. 14); terminated when energy reaches 0. `reset(seed=k)` reseeds the composer environment's
  random_state, from which the task draws the episode's world stream (SPEC §2), so it reproduces the episode.
  `SurvivalVectorEnv` is the same task for N robots in one `BatchedWorld` (also `gymnasium.make_vec(...,
  vectorization_mode="vector_entry_point")`).
- `khepera-emo/Coordinate-v0` (`CoordinateEnv`): the paper's decision problem as a semi-MDP. The action is a
  behaviour (`Discrete(3)`, `behaviors.BEHAVIOURS` order); the chosen behaviour drives the robot every control
  step until the next trigger of the paper's event detector (SPEC §8, on the emotion model run as the
  controllers run it), and the step returns the state there (feelings or sensations) and the reinforcement at
  that step (R_e or R_s). With the same choices at the same triggers it follows robot 0 of the batched runner
  (`trial.TrialBatch`) with the same seed step for step, so an off-the-shelf agent faces exactly the problem the
  paper's Q-learning coordinator faces.

Coordinate-v0 has no batched form: its steps last a different number of control steps for each robot, and the
batched world steps every robot on every call, so a synchronous vector of it would have to hold the robots that
have triggered while the others run, which `BatchedWorld` cannot. Vectorise it with gymnasium's `SyncVectorEnv`
or Stable-Baselines3's `DummyVecEnv`/`SubprocVecEnv` of `CoordinateEnv`s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.vector import AutoresetMode, VectorEnv
    from gymnasium.vector.utils import batch_space
    from shimmy.dm_control_compatibility import DmControlCompatibilityV0
except ImportError as error:  # the package works without the extra; this module does not
    raise ImportError(
        f'khepera_emo.gym needs the optional extra "gym" ({error.name} is missing): pip install "khepera-emo[gym]"'
    ) from error

import numpy as np
from gymnasium.utils import EzPickle

from khepera_emo import behaviors, seeding
from khepera_emo import model as model_lib
from khepera_emo import task as task_lib
from khepera_emo import world as world_lib
from khepera_emo.config import (
    DISTANCE_INTERVAL,
    DOMINANT_NAMES,
    FEELING_NAMES,
    PERCEPTIONS,
    REINFORCEMENTS,
    ControllerConfig,
    EmotionConfig,
    WorldConfig,
    replace_checked,
)
from khepera_emo.emotion import EmotionModel, emotion_reinforcement, sensation_reinforcement
from khepera_emo.statistics import PeriodStatistics
from khepera_emo.triggering import EventDetector, TriggerCause

__all__ = ["PERCEPTIONS", "REINFORCEMENTS", "CoordinateEnv", "SurvivalEnv", "SurvivalVectorEnv"]

SURVIVAL_ID = "khepera-emo/Survival-v0"
COORDINATE_ID = "khepera-emo/Coordinate-v0"


def arena_extent(layout: model_lib.Layout) -> float:
    """The largest |x| or |y| of any obstacle box's corner, m: the walls' outer faces bound the robot's centre."""
    axes = layout.obstacle_rot  # (n, 2, 2): column 0 is a box's long axis, column 1 its short one
    signs = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]], dtype=float)
    half = layout.obstacle_half[:, None, :] * signs[None]  # (n, 4, 2)
    corners = layout.obstacle_center[:, None, :] + np.einsum("nij,nkj->nki", axes, half)
    return float(np.abs(corners).max())


def survival_observation_space(shapes: dict[str, tuple[int, ...]], layout: model_lib.Layout) -> spaces.Dict:
    """The Dict observation space of the survival task, one bounded float64 Box per observation.

    Readings, sensations, energy and lamp flags are in [0, 1] by construction (SPEC §1, §3); the heading is an
    atan2, in [−π, π]; the position, m, lies within the walls' outer faces (`arena_extent`).

    Args:
        shapes: observation name → shape of one robot's value (make_env's observation_spec).
        layout: the world's layout (for the position's bounds).

    Raises:
        ValueError: a name without known bounds (the observations and this function disagree).
    """
    extent = arena_extent(layout)
    bounds = {
        f"{task_lib.ROBOT_NAME}/proximity": (0.0, 1.0),
        f"{task_lib.ROBOT_NAME}/light": (0.0, 1.0),
        f"{task_lib.ROBOT_NAME}/position": (-extent, extent),
        f"{task_lib.ROBOT_NAME}/heading": (-np.pi, np.pi),
        "sensations": (0.0, 1.0),
        "energy": (0.0, 1.0),
        "lamps": (0.0, 1.0),
    }
    unknown = sorted(set(shapes) - set(bounds))
    if unknown:
        raise ValueError(f"observations {unknown} have no bounds: expected names among {sorted(bounds)}")
    return spaces.Dict(
        {name: spaces.Box(*bounds[name], shape=shape, dtype=np.float64) for name, shape in shapes.items()}
    )


def _check_option(name: str, value: Any, valid: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in valid:
        raise ValueError(f"{name}={value!r}: expected one of {', '.join(repr(v) for v in valid)}")
    return value


class SurvivalEnv(DmControlCompatibilityV0):
    """`khepera-emo/Survival-v0`: the composer door (`task.make_env`) through shimmy, with bounded spaces.

    Action: `Box(-1, 1, (2,))`, left and right wheel speeds (normalised). Observation: a `Dict` of
    `khepera/proximity` (8), `khepera/light` (8), `khepera/position` (2, m), `khepera/heading` (1, rad),
    `sensations` (8, SPEC §3), `energy` (1), `lamps` (3 × 2: lit, window open). Reward: R_s (Eq. 14).
    Terminated when energy reaches 0; truncated at `time_limit`.

    `reset(seed=k)` replaces the composer environment's random_state with `RandomState(k)` (shimmy), from
    which the task draws the episode's world stream (SPEC §2), so the same seed gives the same episode;
    `reset()` draws the next episode's stream from the same random_state.

    Args:
        seed: `make_env`'s seed: the first episode, unless reset with a seed, is robot 0 of
            `BatchedWorld(n, seed=seed)`.
        time_limit: seconds of simulated time per episode (50 ms a step), None for none.
        render_mode: shimmy's render modes (None, "rgb_array", ...; rendering needs a MUJOCO_GL backend).
        **overrides: `WorldConfig` fields, as for `make_env`.

    Raises:
        ValueError: as `make_env`.
    """

    def __init__(
        self, seed: int | None = None, time_limit: float | None = None, render_mode: str | None = None, **overrides
    ):
        super().__init__(task_lib.make_env(seed=seed, time_limit=time_limit, **overrides), render_mode=render_mode)
        EzPickle.__init__(self, seed, time_limit, render_mode, **overrides)
        shapes = {name: spec.shape for name, spec in self._env.observation_spec().items()}
        self.observation_space = survival_observation_space(shapes, self._env.task.core.layout)
        self._closed = False

    def close(self) -> None:
        """Frees the physics; closing again does nothing (gymnasium asks that of close; shimmy's would fail)."""
        if not self._closed:
            self._closed = True
            super().close()

    def behaviour_selected(self) -> None:
        """Tells the world a behaviour was selected (restlessness reset, SPEC §3); see `task.SurvivalTask`."""
        self._env.task.behaviour_selected()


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
        **overrides: `WorldConfig` fields by name.

    Raises:
        ValueError: a bad num_envs or time_limit, an unknown override.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int, time_limit: float | None = None, **overrides: Any):
        if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r}: expected an integer >= 1")
        if time_limit is not None and (
            not isinstance(time_limit, (int, float)) or not math.isfinite(time_limit) or time_limit <= 0
        ):
            raise ValueError(f"time_limit={time_limit!r}: expected seconds > 0, or None for no limit")
        self.num_envs = int(num_envs)
        self.world = world_lib.BatchedWorld(self.num_envs, config=replace_checked(WorldConfig(), overrides))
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
        self.world.place(robots, core.random_free_poses(robots), full=True)
        fresh = core.look(np.asarray(self._qpos), robots)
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
        rewards = np.asarray(sensation_reinforcement(observation.sensations, validate=False), dtype=np.float64)
        terminated = observation.dead.copy()
        truncated = (np.asarray(self._time) >= self._time_limit) & ~terminated
        if resetting.any():
            self._start_episodes(np.flatnonzero(resetting))
            rewards[resetting] = 0.0
            terminated[resetting] = False
            truncated[resetting] = False
        self._autoreset = terminated | truncated
        return self._observations(), rewards, terminated, truncated, {}


class CoordinateEnv(gymnasium.Env):
    """`khepera-emo/Coordinate-v0`: choose a behaviour at each emotion event — the paper's semi-MDP (§3.4).

    A step runs the chosen behaviour (`Discrete(3)`, `behaviors.BEHAVIOURS` order) every control step until the
    paper's event detector triggers (SPEC §8: the dominant emotion changed, its intensity jumped, or 10,000
    steps passed), the robot dies, or `max_steps` steps of the episode have passed. Every control step, as the
    controllers do (`controller.Coordinator.decide`), the emotion model steps on the world's sensations and
    the detector sees its dominant emotion. The step returns:

    - observation: the state at that step, `Box(0, 1, (8,))`: the feelings (SPEC §4, emotional perception) or
      the sensations (SPEC §3), `perception`;
    - reward: the reinforcement at that step (SPEC §7: not a sum over the run), R_e (Eq. 12–13) or R_s
      (Eq. 14), `reinforcement`;
    - terminated: the robot died (energy 0); truncated: `max_steps` reached;
    - info: `steps` (control steps elapsed), `cause` (the trigger's `TriggerCause` name in lower case, "death",
      or "time_limit"), `behaviour` (its name), `emotion_reward` (R_e), `sensation_reward` (R_s), `dominant`
      (the dominant emotion's name or "neutral"), and SPEC §10's statistics over the elapsed steps
      (`statistics.PeriodStatistics`): `emotion` (mean R_e), `energy` (mean E), `collisions_pct`,
      `collision_onsets`, `events_pct`, `deaths`, `dominant_<name>_pct`, `selections_<behaviour>`,
      `triggers_<cause>`, and, only where defined, `distance` (mean over the 100-step intervals of the trial
      that ended during the step, none across a respawn) and `run_length_<behaviour>`. Each elapsed step is
      recorded as the batched runner records it: the world's observation after the step with the emotion
      step, R_e and trigger that drove it, so the trigger that began the step is counted in it.

    Episodes and trials (SPEC §2): `reset(seed=k)` starts a fresh trial whose world stream is robot 0's of
    `SeedSequence(k)`, as in the batched runner with seed k (its first reset without any seed takes fresh
    entropy). A reset without a seed continues the trial: after a death the robot is recharged and respawned
    at a random free pose with the lamps as they were, its emotions and triggering restarting (the runner's
    respawn); otherwise (a truncation, or a reset mid-episode) the robot stays where it is and the last step
    counts as a trigger, so the episode starts with a decision. Every reset returns the state at a trigger
    (the first step of a trial or respawn is one, SPEC §8).

    Each selection tells the world (`BatchedWorld.behaviour_selected`: restlessness resets, SPEC §3).

    Args:
        perception: "feelings" or "sensations".
        reinforcement: "emotion" (R_e) or "sensation" (R_s).
        max_steps: control steps per episode before truncation, None for none.
        period: if given, steps per statistics period of the trial (a multiple of 100): the env then also keeps
            the trial's SPEC §10 statistics as the batched runner does, one dict per period closed every
            `period` control steps across episodes (deaths and respawns included), in `trial_periods`; a
            reset with a seed starts a new trial and empties it. `trial_steps` counts the trial's control steps.
        world_config, controller_config, emotion_config: parameters (defaults: the paper's and ours); the
            detector's thresholds come from controller_config.
        **overrides: `WorldConfig` fields by name, e.g. `c_idle=1e-3`.

    Raises:
        ValueError: an option value that does not exist (the message lists the valid ones), a bad max_steps or
            period, an unknown override.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        perception: str = "feelings",
        reinforcement: str = "emotion",
        max_steps: int | None = None,
        world_config: WorldConfig | None = None,
        controller_config: ControllerConfig | None = None,
        emotion_config: EmotionConfig | None = None,
        period: int | None = None,
        **overrides: Any,
    ):
        self.perception = _check_option("perception", perception, PERCEPTIONS)
        self.reinforcement = _check_option("reinforcement", reinforcement, REINFORCEMENTS)
        if max_steps is not None and (
            not isinstance(max_steps, (int, np.integer)) or isinstance(max_steps, bool) or max_steps < 1
        ):
            raise ValueError(f"max_steps={max_steps!r}: expected an integer >= 1, or None for no limit")
        self.max_steps = None if max_steps is None else int(max_steps)
        if period is not None:
            PeriodStatistics(1, period)  # validates it (a positive multiple of the distance interval)
        self.period = period
        self.trial_periods: list[dict[str, float]] = []  # the trial's closed periods (with `period`)
        self.trial_steps = 0  # control steps since the trial started
        self._trial_statistics: PeriodStatistics | None = None
        config = replace_checked(world_config or WorldConfig(), overrides)
        if config.empty_battery != "recharge":
            raise ValueError(
                f"empty_battery={config.empty_battery!r}: expected 'recharge' (in Coordinate-v0 a death ends the "
                "episode, and the reset after it recharges the robot)"
            )
        self.world = world_lib.BatchedWorld(1, config=config)
        self.emotions = EmotionModel(emotion_config, n_robots=1)
        self.detector = EventDetector(1, mode="event", config=controller_config)
        self.memory = behaviors.BehaviourMemory.fresh(1)  # avoid obstacles' committed spin (SPEC §6)
        self._keep_memory = (controller_config or ControllerConfig()).keep_memory
        self._running = -1  # the behaviour that drove the robot last (-1: none since a trial start or respawn)
        self.action_space = spaces.Discrete(len(behaviors.BEHAVIOURS))
        self.observation_space = spaces.Box(0.0, 1.0, shape=(len(FEELING_NAMES),), dtype=np.float64)
        self._observation: world_lib.Observation | None = None  # the world's last observation
        self._statistics: PeriodStatistics | None = None
        # What the last emotion step gave: the perceived state, the dominant emotion, its intensity, R_e, R_s.
        self._state = np.zeros(len(FEELING_NAMES))
        self._dominant = np.array([-1])
        self._intensity = np.zeros(1)
        self._rewards = (np.zeros(1), np.zeros(1))
        self._cause = np.array([TriggerCause.NONE])  # the trigger the current decision answers
        self._dead = False
        self._episode_steps = 0

    def _perceive(self, force: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """One step of the emotion model and the event detector on the world's last observation (SPEC §4, §8).

        The same steps as `controller.Coordinator.decide` before its learning: emotions, both reinforcements,
        the detector.

        Returns:
            triggered (1,) and cause (1,), as `EventDetector.update` gives them.
        """
        sensations = self._observation.sensations
        state = self.emotions.step(sensations, validate=False)
        self._rewards = (emotion_reinforcement(state), sensation_reinforcement(sensations, validate=False))
        self._dominant, self._intensity = np.asarray(state.dominant), np.asarray(state.dominant_intensity)
        self._state = np.array((state.feelings if self.perception == "feelings" else sensations)[0], dtype=np.float64)
        return self.detector.update(self._dominant, self._intensity, force=force, validate=False)

    def _reward(self) -> float:
        r_e, r_s = self._rewards
        return float((r_e if self.reinforcement == "emotion" else r_s)[0])

    def _info(self, steps: int, cause: str, statistics: dict[str, np.ndarray] | None) -> dict[str, Any]:
        r_e, r_s = self._rewards
        info: dict[str, Any] = {
            "steps": steps,
            "cause": cause,
            "emotion_reward": float(r_e[0]),
            "sensation_reward": float(r_s[0]),
            "dominant": DOMINANT_NAMES[int(self._dominant[0])],  # -1 (none) is the last name, "neutral"
        }
        if statistics is not None:
            # Only what is defined over these steps: no distance before a 100-step interval completes, etc.
            info.update((name, float(value[0])) for name, value in statistics.items() if np.isfinite(value[0]))
        return info

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts a trial (with a seed, or on the first reset) or the trial's next episode; see the class.

        Args:
            seed: an int >= 0 starts a fresh trial with robot 0's world stream of `SeedSequence(seed)`.
            options: unused; must be None or empty.

        Returns:
            The state at the episode's first trigger, and an info of `steps` 0, `cause`, the reinforcements
            and the dominant emotion there.

        Raises:
            ValueError: a bad seed, options given.
        """
        if options:
            raise ValueError(f"options={options!r}: CoordinateEnv.reset takes none (expected None or {{}})")
        super().reset(seed=seed)
        robot = np.array([True])
        if seed is not None or self._observation is None:
            self.world.core.generators[0] = seeding.world_generators(seed, [0])[0]
            self._observation = self.world.reset()
            self._statistics = PeriodStatistics(1, DISTANCE_INTERVAL)
            self._trial_statistics = None if self.period is None else PeriodStatistics(1, self.period)
            self.trial_periods, self.trial_steps = [], 0
            self.emotions.reset()
            self.detector.reset()
            self._running = -1
            _, cause = self._perceive()
        elif self._dead:  # SPEC §2: recharged at a random free pose, lamps kept, emotions and triggering restart
            self._observation = self.world.respawn(robot)
            self.emotions.reset(robot)
            self.detector.reset(robot)
            self._running = -1
            _, cause = self._perceive()
        else:
            # The robot goes on from where it is: the detector takes the last step's value again as a forced
            # trigger, which restarts its record there, without a second emotion step on the same observation.
            _, cause = self.detector.update(self._dominant, self._intensity, force=robot, validate=False)
        self._cause = cause
        self._dead = False
        self._episode_steps = 0
        return self._state.copy(), self._info(0, TriggerCause(int(cause[0])).name.lower(), None)

    def step(self, action: int | np.integer | np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Runs the chosen behaviour until the next trigger, a death or the episode's step limit.

        This loop is the semi-MDP's only decide–act loop: one selection, then the behaviour every control step.

        Args:
            action: a behaviour index 0 … 2 (`behaviors.BEHAVIOURS`).

        Returns:
            observation, reward, terminated, truncated, info (see the class).

        Raises:
            ValueError: an action that is not a behaviour index.
            RuntimeError: step before reset, or after the robot died (reset first).
        """
        if not self.action_space.contains(action):
            raise ValueError(
                f"action={action!r}: expected a behaviour index 0 … {len(behaviors.BEHAVIOURS) - 1} "
                f"({', '.join(behaviors.BEHAVIOURS)})"
            )
        if self._observation is None:
            raise RuntimeError("step() before reset(): call reset() first")
        if self._dead:
            raise RuntimeError("step() after the robot died: call reset() (without a seed the trial goes on)")
        behaviour = np.array([int(action)])
        self.world.behaviour_selected(np.array([True]))  # SPEC §3: a selection resets restlessness
        steps = 0
        # A step is recorded as the batched runner records it: the world's observation after the step, with the
        # emotion step, reward and trigger that drove it (the first step of a decision carries its trigger).
        drove = (np.array([True]), self._cause)
        while True:
            observation = self._observation
            readings = np.concatenate([observation.proximity, observation.light], axis=1)
            # The selection resets the behaviours' memory on the first step (SPEC §6), as the coordinator's does
            # (`Coordinator.memory_resets`: with keep_memory, only a selection that changes the behaviour).
            fresh = steps == 0 and not (self._keep_memory and behaviour[0] == self._running)
            wheels = behaviors.act(behaviour, readings, self.memory, selected=np.array([fresh]))
            emotion_reward, dominant = self._rewards[0].copy(), self._dominant.copy()
            self._observation = observation = self.world.step(wheels)
            steps += 1
            self._episode_steps += 1
            step_record = (
                observation.xy,
                observation.energy,
                observation.collision,
                emotion_reward,
                *drove,
                behaviour,
                dominant,
                observation.dead,
            )
            triggered, cause = self._perceive()
            drove = (np.array([False]), np.array([TriggerCause.NONE]))
            self._statistics.record(*step_record)
            self.trial_steps += 1
            if self._trial_statistics is not None:
                self._trial_statistics.record(*step_record)
                if self.trial_steps % self.period == 0:
                    closed = self._trial_statistics.close()
                    self.trial_periods.append({name: float(value[0]) for name, value in closed.items()})
            limit = self.max_steps is not None and self._episode_steps >= self.max_steps
            if observation.dead[0] or triggered[0] or limit:
                break
        self._dead = bool(observation.dead[0])
        self._running = int(behaviour[0])
        self._cause = cause  # the trigger that the next decision answers
        if self._dead:
            name = "death"
        elif triggered[0]:
            name = TriggerCause(int(cause[0])).name.lower()
        else:
            name = "time_limit"
        info = self._info(steps, name, self._statistics.close())
        info["behaviour"] = behaviors.BEHAVIOURS[int(action)]
        return self._state.copy(), self._reward(), self._dead, bool(limit and not self._dead), info


def _register() -> None:
    """Registers both ids (once: a second import, e.g. a reload, leaves the registry as it is)."""
    if SURVIVAL_ID not in gymnasium.registry:
        gymnasium.register(
            id=SURVIVAL_ID,
            entry_point=f"{__name__}:SurvivalEnv",
            vector_entry_point=f"{__name__}:SurvivalVectorEnv",
        )
    if COORDINATE_ID not in gymnasium.registry:
        gymnasium.register(id=COORDINATE_ID, entry_point=f"{__name__}:CoordinateEnv")


_register()
