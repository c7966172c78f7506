"""Random streams (SPEC §2): every robot's streams are spawned from one `SeedSequence(seed)`, by robot and stream.

Robot r's stream s is `SeedSequence(seed, spawn_key=(r, s))`: it depends only on (seed, robot, stream), never on
which robots share a batch, a worker or a backend. The world draws from stream `WORLD_STREAM` (start poses,
sensor and motor noise), the agent from `AGENT_STREAM` (initial weights, then Boltzmann draws). This module is
the ground floor: it imports nothing of the package, and the world, the controller and the Q-networks use it.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

WORLD_STREAM = 0
AGENT_STREAM = 1


def robot_seed_sequence(seed: int | None, robot: int, stream: int) -> np.random.SeedSequence:
    """The seed of one random stream of one robot.

    Args:
        seed: the experiment's seed; None draws fresh entropy.
        robot: the robot's global index (robot 0 is `make_env(seed=seed)`).
        stream: `WORLD_STREAM` or `AGENT_STREAM`.

    Raises:
        ValueError: a seed that is not a non-negative integer or None.
    """
    if seed is not None and (not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0):
        raise ValueError(f"seed={seed!r}: expected a non-negative integer or None")
    return np.random.SeedSequence(seed, spawn_key=(int(robot), int(stream)))


def _generators(seed: int | None, robots: Iterable[int], stream: int) -> list[np.random.Generator]:
    return [np.random.Generator(np.random.PCG64(robot_seed_sequence(seed, r, stream))) for r in robots]


def world_generators(seed: int | None, robots: Iterable[int]) -> list[np.random.Generator]:
    """One world generator per robot (start poses, sensor and motor noise)."""
    return _generators(seed, robots, WORLD_STREAM)


def agent_generators(seed: int | None, robots: Iterable[int]) -> list[np.random.Generator]:
    """One agent generator per robot (initial weights, then Boltzmann draws)."""
    return _generators(seed, robots, AGENT_STREAM)
