"""What the gymnasium environments and their baselines share: the survival task's observation space, option checks,
and a trial's seed."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from khepera_emo import task as task_lib
from khepera_emo.arena import model as model_lib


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


def check_option(name: str, value: Any, valid: Sequence[str]) -> str:
    """`value` if it is one of `valid`; else a ValueError naming it and the valid ones."""
    if not isinstance(value, str) or value not in valid:
        raise ValueError(f"{name}={value!r}: expected one of {', '.join(repr(v) for v in valid)}")
    return value


def trial_seed(seed: int, trial: int) -> int:
    """Trial `trial`'s seed: of the agent (torch, exploration) and of the world (robot 0's stream of it).

    Spawned from (seed, trial) so that trials of one run, and runs of different seeds, never share a stream.
    """
    return int(np.random.SeedSequence([seed, trial]).generate_state(1)[0] >> 1)  # SB3 wants < 2**32
