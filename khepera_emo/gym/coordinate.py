"""`khepera-emo/Coordinate-v0`: the paper's decision problem as a semi-MDP, one behaviour per emotion event."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from khepera_emo import behaviours, seeding
from khepera_emo.arena import world as world_lib
from khepera_emo.config import (
    DEFAULT_LEARNER,
    DOMINANT_NAMES,
    FEELING_NAMES,
    PERCEPTIONS,
    REINFORCEMENTS,
    replace_checked,
)
from khepera_emo.controller import perceive
from khepera_emo.emotion import EmotionModel
from khepera_emo.gym.common import check_option
from khepera_emo.run_setup import Setup
from khepera_emo.runs.periods import DISTANCE_INTERVAL
from khepera_emo.runs.statistics import PeriodStatistics
from khepera_emo.triggering import EventDetector, TriggerCause
from khepera_emo.worlds import DEFAULT_WORLD, check_world


class CoordinateEnv(gymnasium.Env):
    """`khepera-emo/Coordinate-v0`: choose a behaviour at each emotion event — the paper's semi-MDP (§3.4).

    A step runs the chosen behaviour (`Discrete(3)`, `behaviours.BEHAVIOURS` order) every control step until the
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
        world: a named world (`worlds.WORLDS`), with `learner` the setup when none is given outright.
        learner: a named learner (`config.LEARNERS`): its triggering (test (b)'s record) and behaviour memory.
        setup: the configs outright (`run_setup.Setup`), instead of `world` and `learner`; the detector's thresholds
            come from its controller config.
        **overrides: `WorldConfig` fields by name, e.g. `c_idle=1e-3`, over the setup's.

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
        period: int | None = None,
        world: str = DEFAULT_WORLD,
        learner: str = DEFAULT_LEARNER,
        setup: Setup | None = None,
        **overrides: Any,
    ):
        self.perception = check_option("perception", perception, PERCEPTIONS)
        setup = setup or Setup.resolve((), learner, check_world(world))
        self.reinforcement = check_option("reinforcement", reinforcement, REINFORCEMENTS)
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
        config = replace_checked(setup.world, overrides)
        if config.empty_battery != "recharge":
            raise ValueError(
                f"empty_battery={config.empty_battery!r}: expected 'recharge' (in Coordinate-v0 a death ends the "
                "episode, and the reset after it recharges the robot)"
            )
        self.world = world_lib.BatchedWorld(1, config=config)
        self.emotions = EmotionModel(setup.emotion, n_robots=1)
        self.detector = EventDetector(1, mode="event", config=setup.controller)
        self.memory = behaviours.BehaviourMemory.fresh(1)  # avoid obstacles' committed spin (SPEC §6)
        self.behaviour_config = setup.behaviour
        behaviours.compile_tuning(self.behaviour_config)  # a tuning the kernels cannot take fails here
        self._keep_memory = setup.controller.keep_memory
        self._running = -1  # the behaviour that drove the robot last (-1: none since a trial start or respawn)
        self.action_space = spaces.Discrete(len(behaviours.BEHAVIOURS))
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

        The same steps as `controller.Coordinator.decide` before its learning, through the same function
        (`controller.perceive`): emotions, both reinforcements, the detector.

        Returns:
            triggered (1,) and cause (1,), as `EventDetector.update` gives them.
        """
        sensations = self._observation.sensations
        perception = perceive(self.emotions, self.detector, sensations, force)
        state = perception.state
        self._rewards = (perception.emotion_reward, perception.sensation_reward)
        self._dominant, self._intensity = np.asarray(state.dominant), np.asarray(state.dominant_intensity)
        self._state = np.array((state.feelings if self.perception == "feelings" else sensations)[0], dtype=np.float64)
        return perception.triggered, perception.cause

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
            action: a behaviour index 0 … 2 (`behaviours.BEHAVIOURS`).

        Returns:
            observation, reward, terminated, truncated, info (see the class).

        Raises:
            ValueError: an action that is not a behaviour index.
            RuntimeError: step before reset, or after the robot died (reset first).
        """
        if not self.action_space.contains(action):
            raise ValueError(
                f"action={action!r}: expected a behaviour index 0 … {len(behaviours.BEHAVIOURS) - 1} "
                f"({', '.join(behaviours.BEHAVIOURS)})"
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
            wheels = behaviours.act(
                behaviour, readings, self.memory, selected=np.array([fresh]), tuning=self.behaviour_config
            )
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
        info["behaviour"] = behaviours.BEHAVIOURS[int(action)]
        return self._state.copy(), self._reward(), self._dead, bool(limit and not self._dead), info
