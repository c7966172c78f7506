"""SPEC §2: before any learning, the task is well posed — its five conditions, with scripted coordinators.

(1) Standing still dies; (2) a forager that stays at one lamp dies within 200,000 steps, and one lamp's K windows
give less than standing by it for R steps costs; (3) a forager that tours the lamps, following the same rules,
survives 100,000 steps; (4) an oracle that only chooses among the three behaviours, at the emotional controller's
triggers, keeps its energy; (5) choosing at random at the same triggers does clearly worse.
"""

from __future__ import annotations

import numpy as np
import pytest

from khepera_emo.arena.world import BatchedWorld
from khepera_emo.config import WorldConfig
from khepera_emo.runs import budget as budget_lib
from khepera_emo.scripted import Forager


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
        observation = world.step(actions)
        windows += observation.opened.sum(axis=1)
        for robot in np.flatnonzero(observation.dead):
            death.setdefault(int(robot), step)
        if 1 in death and step >= 100_000:
            break
    assert death.get(0, np.inf) <= 10_001  # standing still: a full battery lasts 1 / c_idle steps
    assert death.get(1, np.inf) <= 200_000  # one lamp
    assert 2 not in death  # three lamps
    assert windows[1] >= 3 and windows[2] > 3 * 3  # both foragers really ate, the tourer at every lamp


# --- the behaviours' food budget: an oracle and a random coordinator at the emotional triggers (SPEC §2 (2), (4), (5))


@pytest.fixture(scope="module")
def budgets() -> dict[str, budget_lib.Budget]:
    """20 robots driven by the oracle and 10 by the random coordinator, 30,000 steps, seed 8 (one batch): the
    measurement in the README's food budget (SPEC §2 asks for ≥ 30 robots × 100,000 steps for condition (4); that
    run, 4 × 10⁶ robot-steps, is issue 9's open follow-up)."""
    return budget_lib.run_at_triggers(20, 10, 30_000, seed=8)


@pytest.mark.slow
def test_one_lamp_gives_less_than_standing_by_it_costs(budgets):
    # SPEC §2 (2): K · ȳ < c_idle · R for the yield ȳ the behaviours measure, with a margin of 15 %.
    cfg = WorldConfig()
    y = budgets["oracle"].yield_per_window
    assert cfg.windows_per_lamp * y < cfg.c_idle * cfg.recovery_steps / 1.15


@pytest.mark.slow
def test_three_lamps_feed_a_robot_that_moves_with_a_margin(budgets):
    cfg = WorldConfig()
    oracle = budgets["oracle"]
    spend = (cfg.c_idle + cfg.c_motor * oracle.motor_usage) * cfg.recovery_steps
    assert 3 * cfg.windows_per_lamp * oracle.yield_per_window > 1.15 * spend


@pytest.mark.slow
def test_an_oracle_choosing_at_the_emotional_triggers_keeps_its_energy(budgets):
    # SPEC §2 (4): the learner has something to find.
    oracle = budgets["oracle"]
    assert oracle.mean_energy >= 0.6
    assert oracle.deaths_per_100k < 1.0


@pytest.mark.slow
def test_choosing_at_random_at_the_same_triggers_does_clearly_worse(budgets):
    # SPEC §2 (5).
    oracle, random = budgets["oracle"], budgets["random"]
    assert oracle.mean_energy - random.mean_energy >= 0.15 or random.deaths_per_100k >= 5 * max(
        oracle.deaths_per_100k, 1e-9
    )
