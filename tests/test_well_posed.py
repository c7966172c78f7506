"""SPEC §2: before any learning, the task is well posed — three scripted policies, run as one batch.

Standing still dies; a forager that stays at one lamp dies within 200,000 steps; a forager that tours the
lamps, following the same rules, survives 100,000 steps.
"""

from __future__ import annotations

import numpy as np
import pytest

from khepera_emo.scripted import Forager
from khepera_emo.world import BatchedWorld


@pytest.mark.slow
def test_one_lamp_cannot_keep_a_robot_alive_but_three_can():
    world = BatchedWorld(3, seed=0)
    layout = world.layout
    world.reset()
    entrance = layout.lamp_xy[0] + 0.14 * layout.lamp_axis[0]
    facing = np.arctan2(-layout.lamp_axis[0, 1], -layout.lamp_axis[0, 0])
    world.place(np.arange(3), np.tile([*entrance, facing], (3, 1)))
    observation = world.observe_still()
    policies = {1: Forager(lamps=(0,)), 2: Forager(lamps=(0, 1, 2))}
    death = {}
    windows = np.zeros(3, dtype=int)
    for step in range(1, 200_001):
        actions = np.zeros((3, 2))
        for robot, policy in policies.items():
            if robot not in death:
                actions[robot] = policy.act(observation, robot, layout)
        before = observation.window_open
        observation = world.step(actions)
        windows += (observation.window_open & ~before).sum(axis=1)
        for robot in np.flatnonzero(observation.dead):
            death.setdefault(int(robot), step)
        if 1 in death and step >= 100_000:
            break
    assert death.get(0, np.inf) <= 10_001  # standing still: a full battery lasts 1 / c_idle steps
    assert death.get(1, np.inf) <= 200_000  # one lamp
    assert 2 not in death  # three lamps
    assert windows[1] >= 3 and windows[2] > 3 * 3  # both foragers really ate, the tourer at every lamp
