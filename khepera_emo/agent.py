"""A dm_env agent that drives `make_env()` with one of the paper's controllers (the composer door).

The same coordinator and behaviours as the batched runner, with a batch of one: for the same seed it gives the
same trajectory as robot 0 of `trial.run_batch` (a test checks it).

Example:
    env = make_env(seed=3)
    agent = ControllerAgent(env, "emotional", seed=3)
    timestep = env.reset()
    while not timestep.last():
        timestep = env.step(agent.step(timestep))
"""

from __future__ import annotations

import dm_env
import numpy as np
from dm_control import composer

from khepera_emo.controller import Coordinator, Decision, Sensed
from khepera_emo.run_setup import Setup


class ControllerAgent:
    """Selects behaviours with a paper controller and returns each step's wheel speeds.

    Args:
        env: an environment from `task.make_env` (the agent tells its task when it selects a behaviour).
        controller: a name of `compared_controllers.CONTROLLERS`.
        seed: the seed of the robot's agent stream (use the env's seed for the runner's robot 0).
        setup: the learner's, the emotion model's and the behaviours' configs (`run_setup.Setup`; its world config
            is the env's business, `make_env`'s); default: each config's defaults.
    """

    def __init__(
        self,
        env: composer.Environment,
        controller: str = "emotional",
        seed: int | None = None,
        setup: Setup | None = None,
    ):
        self.env = env
        self.coordinator = Coordinator([controller], seed=seed, setup=setup)
        self.last: Decision | None = None

    def step(self, timestep: dm_env.TimeStep) -> np.ndarray:
        """The action (2,) for this timestep; a first timestep restarts emotions and triggering."""
        if timestep.first():
            self.coordinator.restart(np.array([True]))
        observation = timestep.observation
        sensed = Sensed(
            sensations=observation["sensations"][None],
            proximity=observation["khepera/proximity"][None],
            light=observation["khepera/light"][None],
        )
        wheels, self.last = self.coordinator.step(sensed)
        if self.last.triggered[0]:
            self.env.task.behaviour_selected()
        return wheels[0]
