"""Action-level control (§3.7; the ledger's claim 11): the paper's Q-learner choosing a primitive motor action every
step instead of a behaviour at its triggers.

§3.7 recalls that in Gadanho & Hallam (1998) an action-based controller "that chooses between primitive actions
instead of behaviours" did much worse with emotion-dependent than with sensation-dependent reinforcement, and that
the behaviour-based one of this paper did alike with both. To test that here, `ActionCoordinator` is the same
learner (`Coordinator`: the same networks, Eq. 9–11, the same learner's choices, the same reinforcements R_e and
R_s) with three changes, each stated in docs/departures.md, item 24:

- **What it chooses**: one of four primitive actions, held for one step (`ACTIONS`): forward at full speed, a spin
  left or right at full speed (the wheels opposite, as avoid obstacles turns), or stop. The 1998 paper's own action
  set is not available to us; these are the behaviours' own motor patterns.
- **When**: every step (`ACTION_INTERVAL`), 35 times as often as the interval-triggered controllers.
- **Its state**: the eight feelings (or sensations) and, as a controller without behaviours needs in order to see
  obstacles and lamps, the eight IR and the eight light readings: 24 inputs and the bias.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from khepera_emo.behaviours import N_READINGS
from khepera_emo.config import ControllerConfig
from khepera_emo.controller import Coordinator, Decision, Sensed
from khepera_emo.emotion import EmotionState
from khepera_emo.qnetworks import N_STATE

__all__ = ["ACTIONS", "ACTION_INTERVAL", "ACTION_WHEELS", "ActionCoordinator"]

ACTIONS = ("forward", "spin_left", "spin_right", "stop")
# Each action's (left, right) wheel commands, normalised (1: full speed, 5 mm a step).
ACTION_WHEELS = np.array([[1.0, 1.0], [-1.0, 1.0], [1.0, -1.0], [0.0, 0.0]])
ACTION_INTERVAL = 1  # steps between an action-level controller's decisions: every step


class ActionCoordinator(Coordinator):
    """The batched Q-learner at the level of primitive actions (see the module's docstring); the same interface as
    `Coordinator`, for `ControllerSpec.level == "action"` controllers only. `Decision.behaviour` holds the index of
    the action (into `ACTIONS`) that drives each robot this step."""

    CHOICES = ACTIONS
    STATE_SIZE = N_STATE + N_READINGS  # the feelings or sensations, then the 8 proximity and 8 light readings
    LEVEL = "action"

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._readings = np.zeros((self.n_robots, N_READINGS))  # this step's readings, for `_perceived`

    def _detector_config(self) -> ControllerConfig:
        # Interval triggering every ACTION_INTERVAL steps (the detector's interval mode; its other fields unused).
        return dataclasses.replace(self.config, fixed_interval=ACTION_INTERVAL)

    def _perceived(self, robots: np.ndarray, state: EmotionState, sensations: np.ndarray) -> np.ndarray:
        own = super()._perceived(robots, state, sensations)
        return np.concatenate([own, self._readings[robots]], axis=1)

    def step(
        self,
        observation: Sensed,
        choose: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
        force: np.ndarray | None = None,
    ) -> tuple[np.ndarray, Decision]:
        """One control step: decide (every robot, every step) and drive with the chosen actions' wheel commands.

        Args:
            observation: the robots' sensations and readings (`world.Observation`, or `Sensed`).
            choose, force: as `Coordinator.step`.

        Returns:
            The (N, 2) wheel commands and the decision.
        """
        # The readings join the state the networks perceive (`_perceived`), for this step's decision only.
        self._readings = np.concatenate([observation.proximity, observation.light], axis=1)
        self.read_lamps(observation)
        decision = self.decide(observation.sensations, choose, force)
        return ACTION_WHEELS[decision.behaviour].copy(), decision
