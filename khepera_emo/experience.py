"""Experience replay for the Q-networks (Lin 1992, the paper's stated model for its controller; SPEC §7's open
choices): every robot keeps its newest transitions and replays some of them at each trigger.

A transition is what one learning update needs: the state s at which behaviour b was chosen, the reinforcement r
it earned, the state s' at the next trigger and the discount d of the bootstrap, so that its target is
``T = r + d · max_k Q(s', k)`` with the networks as they are when it is replayed (Eq. 10; d = γ for targets per
trigger, γ_step^τ for the SMDP targets of a run of τ steps).

Each robot's memory is a ring of `capacity` rows in arrays with a leading robot axis, so it is data in every
checkpoint, and a robot's draws of which rows to replay come from its own generator (SPEC §2): what it replays
does not depend on the robots beside it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ReplayMemory"]


class ReplayMemory:
    """The newest `capacity` transitions of each of N robots.

    Args:
        n_robots: N.
        capacity: transitions kept per robot; the oldest is overwritten first.
        n_state: the length of a state (8 feelings or sensations).

    Attributes:
        states, next_states: (N, capacity, n_state) s and s'.
        behaviours: (N, capacity) b, int64.
        rewards, discounts: (N, capacity) r and d.
        count: (N,) rows filled (at most capacity).
        head: (N,) the row the next transition is written to.
    """

    def __init__(self, n_robots: int, capacity: int, n_state: int):
        if capacity < 1:
            raise ValueError(f"capacity={capacity!r}: expected an integer >= 1")
        self.states = np.zeros((n_robots, capacity, n_state))
        self.next_states = np.zeros((n_robots, capacity, n_state))
        self.behaviours = np.zeros((n_robots, capacity), dtype=np.int64)
        self.rewards = np.zeros((n_robots, capacity))
        self.discounts = np.zeros((n_robots, capacity))
        self.count = np.zeros(n_robots, dtype=np.int64)
        self.head = np.zeros(n_robots, dtype=np.int64)

    @property
    def capacity(self) -> int:
        """Transitions kept per robot."""
        return self.rewards.shape[1]

    def add(
        self,
        robots: np.ndarray,
        states: np.ndarray,
        behaviours: np.ndarray,
        rewards: np.ndarray,
        next_states: np.ndarray,
        discounts: np.ndarray,
    ) -> None:
        """Stores one transition for each listed robot (distinct indices), overwriting its oldest when full."""
        rows = self.head[robots]
        self.states[robots, rows] = states
        self.behaviours[robots, rows] = behaviours
        self.rewards[robots, rows] = rewards
        self.next_states[robots, rows] = next_states
        self.discounts[robots, rows] = discounts
        self.head[robots] = (rows + 1) % self.capacity
        self.count[robots] = np.minimum(self.count[robots] + 1, self.capacity)

    def draw(self, robots: np.ndarray, k: int, generators: list[np.random.Generator]) -> np.ndarray:
        """(M, k) rows to replay, uniform over each listed robot's filled rows, drawn from its own generator.

        Every listed robot must hold at least one transition.
        """
        return np.stack([generators[r].integers(0, self.count[r], size=k) for r in robots.tolist()])

    def reset(self, robots: np.ndarray) -> None:
        """Forgets the listed robots' transitions (a new trial in their batch slots)."""
        self.count[robots] = 0
        self.head[robots] = 0
