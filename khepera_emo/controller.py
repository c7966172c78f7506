"""The adaptive controller (§3.3–3.4, SPEC §7–9): the five controllers of Table 3 as configurations of one
batched coordinator.

Every control step the coordinator steps the emotion model on the world's sensations, computes both
reinforcements (R_e is also the "emotion" statistic of every controller), asks the trigger detector whether
each robot decides again, and — for the triggered robots only, in one batched call — learns and selects a
behaviour with the Q-networks (SPEC §7's order: target, update, then selection with the updated networks).
Between triggers a robot's behaviour drives it every step.

The choice of perception, reinforcement and triggering is per robot, so one batch may hold robots of several
controllers.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from khepera_emo import behaviours
from khepera_emo.compared_controllers import controller_spec
from khepera_emo.config import N_LAMPS, ControllerConfig
from khepera_emo.emotion import (
    EmotionModel,
    EmotionState,
    RobotEmotionModels,
    all_emotions_reinforcement,
    emotion_model,
    emotion_reinforcement,
    sensation_reinforcement,
)
from khepera_emo.qnetworks import N_STATE, QNetworks
from khepera_emo.run_setup import RobotSetups, Setup
from khepera_emo.seeding import agent_generators
from khepera_emo.triggering import EventDetector

LAMP_INPUTS = 2 * N_LAMPS + 1  # with ControllerConfig.lamp_inputs: each lamp lit, each window open, a lamp in sight

__all__ = ["Coordinator", "Decision", "Perception", "Sensed", "perceive"]


@dataclasses.dataclass
class Sensed:
    """What the coordinator reads of an observation, per robot (leading axis N); `world.Observation` has these.

    Attributes:
        sensations: (N, 8) the sensations (SPEC §3).
        proximity: (N, 8) normalised IR proximity readings.
        light: (N, 8) normalised light readings.
    """

    sensations: np.ndarray
    proximity: np.ndarray
    light: np.ndarray


@dataclasses.dataclass
class Decision:
    """What the coordinator decided on one step, per robot (leading axis N).

    Attributes:
        behaviour: (N,) index into `behaviours.BEHAVIOURS` of the behaviour that drives the robot this step.
        triggered: (N,) the controller ran (a state transition) on this step.
        cause: (N,) `triggering.TriggerCause` of each trigger (0 where none).
        emotion_reward: (N,) R_e (Eq. 12–13).
        reward: (N,) the reinforcement the robot's controller learns from (R_e or R_s).
        dominant: (N,) dominant emotion, −1 for none.
        intensities: (N, 4) emotion intensities.
        feelings: (N, 8) feelings.
        hormones: (N, 8) hormones.
    """

    behaviour: np.ndarray
    triggered: np.ndarray
    cause: np.ndarray
    emotion_reward: np.ndarray
    reward: np.ndarray
    dominant: np.ndarray
    intensities: np.ndarray
    feelings: np.ndarray
    hormones: np.ndarray


@dataclasses.dataclass
class Perception:
    """One control step of the emotion model and the trigger detector (SPEC §4, §5, §8), per robot.

    Attributes:
        state: the emotion model's state (`emotion.EmotionState`: feelings, hormones, intensities, dominant).
        emotion_reward: (N,) R_e (Eq. 12–13).
        sensation_reward: (N,) R_s (Eq. 14).
        triggered: (N,) bool, the controller runs now.
        cause: (N,) `triggering.TriggerCause` values (0 where none).
    """

    state: EmotionState
    emotion_reward: np.ndarray
    sensation_reward: np.ndarray
    triggered: np.ndarray
    cause: np.ndarray


def perceive(
    emotions: EmotionModel | RobotEmotionModels,
    detector: EventDetector,
    sensations: np.ndarray,
    force: np.ndarray | None = None,
) -> Perception:
    """The perception steps every decision starts with — the coordinator's and Coordinate-v0's alike: the emotion
    model on the sensations, both reinforcements, then the detector on the dominant emotion.

    Args:
        emotions, detector: the robots' emotion model and trigger detector, each stepped once.
        sensations: (N, 8) the world's sensations at this step.
        force: None, or (N,) bool: robots that trigger now whatever the detector says (FORCED).
    """
    state = emotions.step(sensations, validate=False)
    emotion_reward = emotion_reinforcement(state)
    sensation_reward = sensation_reinforcement(sensations, validate=False)
    triggered, cause = detector.update(state.dominant, state.dominant_intensity, force=force, validate=False)
    return Perception(state, emotion_reward, sensation_reward, triggered, cause)


class Coordinator:
    """The batched adaptive controller: emotion model, triggering, Q-networks, Boltzmann selection.

    Args:
        controllers: one controller name per robot (see `compared_controllers.CONTROLLERS`).
        seed: the experiment's seed.
        robots: the robots' global indices (their random streams); default 0 … N − 1.
        setup: the configs it reads (`run_setup.Setup`): the controller's (learning and triggering), the emotion
            model's (Table 2's 4 emotions × 8 feelings) and the behaviours' (SPEC §6); default: each config's
            defaults. One setup per robot (a sequence, or `run_setup.RobotSetups`) mixes settings in one batch: the
            robots share the controller config, and each decides as it would alone with its own emotion and
            behaviour configs.

    Raises:
        ValueError: an unknown controller name or a robots list of the wrong length.
    """

    CHOICES: tuple[str, ...] = behaviours.BEHAVIOURS  # what the networks choose among (one network each)
    STATE_SIZE = N_STATE  # the networks' inputs besides the bias: the feelings or the sensations
    LEVEL = "behaviour"  # the controllers' `ControllerSpec.level` this coordinator runs

    def __init__(
        self,
        controllers: Sequence[str],
        seed: int | None = None,
        robots: Sequence[int] | None = None,
        setup: Setup | Sequence[Setup] | RobotSetups | None = None,
    ):
        specs = [controller_spec(name) for name in controllers]
        if any(s.level != self.LEVEL for s in specs):
            raise ValueError(
                f"controllers={list(controllers)!r}: expected {self.LEVEL}-level controllers only (a batch runs one "
                "level: `runs.trial.coordinator_class`)"
            )
        n = len(specs)
        if n == 0:
            raise ValueError("controllers=[]: expected one controller name per robot")
        robots = list(range(n)) if robots is None else [int(r) for r in robots]
        if len(robots) != n:
            raise ValueError(f"robots has {len(robots)} indices: expected one per controller ({n})")
        self.names = list(controllers)
        self.n_robots = n
        setups = RobotSetups.of(setup, n)
        self.config = setups.controller
        # The first robot's tuning: nothing reads it, but a checkpoint made before per-robot tunings holds it, and a
        # restore needs every attribute a checkpoint holds. Each robot's is behaviour_configs'.
        self.behaviour_config = setups.first.behaviour
        self.behaviour_configs = setups.behaviour
        # This step's lamp inputs with config.lamp_inputs (`read_lamps`); None, not state, when it is off.
        self._lamps = np.zeros((n, LAMP_INPUTS)) if self.config.lamp_inputs else None
        behaviours.robot_tunings(self.behaviour_configs, n)  # a tuning the kernels cannot take fails here, not mid-run
        self._feelings_in = np.array([s.perception == "feelings" for s in specs])
        self._emotion_reward = np.array([s.reinforcement == "emotion" for s in specs])
        self._all_emotions = np.array([s.reinforcement == "all-emotions" for s in specs])
        self._learning = np.array([s.learning for s in specs])
        self.generators = agent_generators(seed, robots)
        self.emotions = emotion_model(setups.emotion)
        modes = ["event" if s.triggering == "event" else "interval" for s in specs]
        self.detector = EventDetector(n, mode=modes, config=self._detector_config())
        self.networks = QNetworks(
            n, generators=self.generators, config=self.config, n_state=self.state_size, n_choices=len(self.CHOICES)
        )
        self.behaviour = np.zeros(n, dtype=int)
        self.memory = behaviours.BehaviourMemory.fresh(n)
        self._prev_state = np.zeros((n, self.state_size))
        self._has_prev = np.zeros(n, dtype=bool)
        # SMDP targets (config.targets == "smdp"): the reinforcement of the running behaviour's steps so far,
        # Σ_k γ_step^k R_{t+k}, and γ_step^τ for its τ steps so far.
        self._run_return = np.zeros(n)
        self._run_discount = np.ones(n)
        # The homeostatic reinforcement (config.reinforcement): the hunger sensation at each robot's last trigger;
        # None, not state, when it is off (so a checkpoint of code before the switch restores).
        self._hunger_at_trigger = np.zeros(n) if self.config.reinforcement == "homeostatic" else None

    @property
    def state_size(self) -> int:
        """The networks' inputs besides the bias: the class's state, and with config.lamp_inputs the lamps'."""
        return self.STATE_SIZE + (LAMP_INPUTS if self.config.lamp_inputs else 0)

    def _detector_config(self) -> ControllerConfig:
        """The triggering's parameters: the controller config (an action-level coordinator decides more often)."""
        return self.config

    def _perceived(self, robots: np.ndarray, state: EmotionState, sensations: np.ndarray) -> np.ndarray:
        """(M, state_size) what the listed robots' networks take as their state: feelings or sensations (§3.4.1),
        and with config.lamp_inputs this step's lamp inputs (`read_lamps`)."""
        own = np.where(self._feelings_in[robots, None], state.feelings[robots], sensations[robots])
        if self.config.lamp_inputs:
            return np.concatenate([own, self._lamps[robots]], axis=1)
        return own

    def read_lamps(self, observation: Sensed) -> None:
        """With config.lamp_inputs, keeps this step's lamp inputs for `_perceived`: each lamp lit, each lamp's window
        open, a lamp in sight (a light reading above the behaviours' light_threshold). Call before `decide`.

        Raises:
            ValueError: the observation carries no lamp states (a door without the world's privileged state).
        """
        if not self.config.lamp_inputs:
            return
        lit, window = getattr(observation, "lamp_lit", None), getattr(observation, "window_open", None)
        if lit is None or window is None or lit.shape[1] != N_LAMPS:
            raise ValueError(
                "controller.lamp_inputs=True: expected observations with the world's lamp_lit and window_open "
                f"({N_LAMPS} lamps; `world.Observation`), got {type(observation).__name__}"
            )
        in_sight = observation.light.max(axis=1) > self.behaviour_configs.column("light_threshold")
        self._lamps = np.concatenate([lit, window, in_sight[:, None]], axis=1).astype(float)

    @property
    def last_states(self) -> np.ndarray:
        """(N, 8) the state each robot perceived at its last trigger (feelings or sensations; zeros before one)."""
        return self._prev_state.copy()

    def restart(self, mask: np.ndarray, death: bool = False) -> None:
        """A robot recharged after a death (SPEC §2): emotions and triggering start again, networks are kept.

        Its next step triggers (a new behaviour is selected at once) without a learning update: the
        transition into the death and out of the new start pose is not a transition of one world. With
        `config.death_penalty` p > 0 (beyond the paper) and `death`, the transition into the death is learnt
        first, as a terminal one: the last (state, behaviour) of each learning robot towards −p.

        Args:
            mask: (N,) bool, the robots that restart.
            death: they restart because they died (not at the start of an episode).
        """
        mask = np.asarray(mask, dtype=bool)
        if death and self.config.death_penalty > 0:
            robots = np.flatnonzero(mask & self._has_prev & self._learning)
            if len(robots):
                self.networks.terminal(
                    robots,
                    self._prev_state[robots],
                    self.behaviour[robots],
                    np.full(len(robots), -float(self.config.death_penalty)),
                )
        if mask.any():
            self.emotions.reset(mask)
            self.detector.reset(mask)
            self._has_prev[mask] = False
            self.memory.reset(mask)  # a new place: a kept memory (config.keep_memory) would be of the old one

    def step(
        self,
        observation: Sensed,
        choose: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
        force: np.ndarray | None = None,
    ) -> tuple[np.ndarray, Decision]:
        """One control step of the agent: decide, then drive with the chosen behaviours (the loop of SPEC §7).

        Args:
            observation: what the robots sense at this step: (N, 8) sensations (SPEC §3) and the (N, 8)
                normalised proximity and light readings — a `world.Observation`, or `Sensed` built from a
                dm_env observation (`agent.ControllerAgent`).
            choose: for scripted coordinators (`scripted.Oracle`): given the indices of the robots triggered on
                this step and the networks' choice for them, the behaviours they select (the networks' choice is
                drawn either way, so every robot's random stream stays as it is).
            force: None, or (N,) bool: robots that decide now whatever the detector says (a FORCED trigger; the
                scripted oracle that chooses at every step).

        Returns:
            The (N, 2) wheel commands and the decision. The caller tells the world which robots selected
            (`decision.triggered`) so their restlessness resets (`trial.control_step` does both).
        """
        running = self.behaviour.copy()
        self.read_lamps(observation)
        decision = self.decide(observation.sensations, choose, force)
        readings = np.concatenate([observation.proximity, observation.light], axis=1)
        resets = self.memory_resets(decision, running)
        wheels = behaviours.act(decision.behaviour, readings, self.memory, resets, self.behaviour_configs)
        return wheels, decision

    def memory_resets(self, decision: Decision, running: np.ndarray) -> np.ndarray:
        """(N,) bool: the robots whose behaviour memory a selection resets this step (SPEC §6).

        Every selection does (SPEC §6 as written); with `config.keep_memory` only one that changes the behaviour
        (`running`: what drove each robot before this step's decision), so that re-selecting avoid obstacles in a
        trigger storm at a lamp does not start its turn again.
        """
        if self.config.keep_memory:
            return decision.triggered & (decision.behaviour != running)
        return decision.triggered

    def decide(
        self,
        sensations: np.ndarray,
        choose: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
        force: np.ndarray | None = None,
    ) -> Decision:
        """One control step of the agent side, for every robot.

        Args:
            sensations: (N, 8) the world's sensations at this step (SPEC §3).
            choose, force: see `step`.

        Returns:
            The decision; `behaviour` is what drives each robot now. The caller tells the world which robots
            selected (`triggered`) so their restlessness resets.
        """
        perception = perceive(self.emotions, self.detector, sensations, force)
        state, emotion_reward = perception.state, perception.emotion_reward
        triggered, cause = perception.triggered, perception.cause
        reward = np.where(self._emotion_reward, emotion_reward, perception.sensation_reward)
        if self._all_emotions.any():  # §3.7's alternative: every emotion's signed intensity, summed
            reward = np.where(self._all_emotions, all_emotions_reinforcement(state), reward)
        if (
            self._hunger_at_trigger is not None
        ):  # drive reduction since the last trigger (Keramati & Gutkin 2014), hunger the drive
            reward = self._hunger_at_trigger - sensations[:, 0]
        smdp = self.config.targets == "smdp"
        if smdp:  # the running behaviour earns this step's reinforcement
            self._run_return += self._run_discount * reward
            self._run_discount *= self.config.step_discount
        robots = np.flatnonzero(triggered)
        if len(robots):
            perceived = self._perceived(robots, state, sensations)
            learn = self._has_prev[robots] & self._learning[robots]
            uniforms = np.array([self.generators[r].random() for r in robots])
            if smdp:  # the run's reinforcement in per-step units, and γ_step^τ on the bootstrap
                rewards = (1.0 - self.config.step_discount) * self._run_return[robots]
                discounts = self._run_discount[robots]
                self._run_return[robots] = 0.0
                self._run_discount[robots] = 1.0
            else:  # SPEC §7 as written: R at the trigger step, γ per trigger
                rewards, discounts = reward[robots], None
            chosen, _ = self.networks.trigger(
                robots,
                perceived,
                rewards,
                uniforms,
                prev_states=self._prev_state[robots],
                prev_behaviours=self.behaviour[robots],
                learn=learn,
                discounts=discounts,
            )
            self.behaviour[robots] = chosen if choose is None else choose(robots, chosen)
            if self._hunger_at_trigger is not None:
                self._hunger_at_trigger[robots] = sensations[robots, 0]
            self._prev_state[robots] = perceived
            self._has_prev[robots] = True
        return Decision(
            behaviour=self.behaviour.copy(),
            triggered=triggered,
            cause=np.asarray(cause),
            emotion_reward=np.asarray(emotion_reward, dtype=float),
            reward=np.asarray(reward, dtype=float),
            dominant=np.asarray(state.dominant),
            intensities=np.asarray(state.intensities),
            feelings=np.asarray(state.feelings),
            hormones=np.asarray(state.hormones),
        )
