"""Scripted foragers with privileged knowledge of the arena: they check that the task is well posed.

SPEC §2 asks, before any learning, for three scripted policies that move only the way the three behaviours
move (spin in place, drive forward, steer, stand still): standing still dies; a forager that stays at one lamp
dies within 200,000 steps; a forager that tours the lamps survives 100,000 steps. Both foragers follow the same
rules and differ only in the lamps they may use:

- at a lamp, facing it: if it is lit and the robot is hungry enough that a window's energy is not wasted
  against the full battery (E ≤ `eat_below`), drive forward until the bump, spin round so the rear sensors
  face the lamp, stand still until the window closes, spin back; otherwise stand still and wait;
- a touring forager leaves a dark lamp for the next one while another of its lamps is lit (else it waits,
  standing still being the cheapest); a one-lamp forager waits by its lamp until it is lit again.

The foragers read the robot's pose and the lamp states straight from the world (`world.Observation`); they
are tools for tests and demos, not agents.
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from khepera_emo import world as world_lib

# Distance from a lamp's centre to the robot's centre when they touch: lamp half size + robot radius, m.
_TOUCH = 0.017 + 0.0275
# Where a forager stops outside a nest, m from the lamp's centre along the opening.
_ENTRANCE = 0.14
_ALIGNED = np.radians(4.0)  # heading error that counts as facing a direction, rad


class Phase(enum.IntEnum):
    """What a forager is doing."""

    TRAVEL = 0  # driving to the entrance of its target lamp
    FACE = 1  # spinning to face the lamp
    APPROACH = 2  # driving at the lamp until the bump
    TURN_BACK = 3  # spinning to put the rear sensors to the lamp
    SOAK = 4  # standing still while the window is open
    TURN_FRONT = 5  # spinning to face the lamp again
    WAIT = 6  # standing still, facing the lamp
    LEAVE = 7  # spinning to the opening, then driving out


@dataclasses.dataclass
class Forager:
    """A scripted forager for one robot.

    Args:
        lamps: the lamps it may use, visited in this order (one lamp: it never leaves).
        eat_below: it opens a window only at or below this energy [chosen: 0.7, about 1 − a window's yield].
    """

    lamps: tuple[int, ...]
    eat_below: float = 0.7
    phase: Phase = Phase.TRAVEL
    target: int = 0

    def act(self, obs: world_lib.Observation, robot: int, layout) -> np.ndarray:
        """The wheel commands (2,) for `robot` given the world's last observation."""
        lamp = self.lamps[self.target]
        xy, heading = obs.xy[robot], obs.heading[robot]
        centre, axis = layout.lamp_xy[lamp], layout.lamp_axis[lamp]
        entrance = centre + _ENTRANCE * axis
        lit = obs.lamp_lit[robot, lamp]
        window = obs.window_open[robot, lamp]
        if self.phase == Phase.TRAVEL:
            if np.linalg.norm(entrance - xy) < 0.01:
                self.phase = Phase.FACE
            else:
                return _drive_to(xy, heading, entrance)
        if self.phase == Phase.FACE:
            if _aligned(heading, -axis):
                self.phase = Phase.WAIT
            else:
                return _spin_to(heading, -axis)
        if self.phase == Phase.WAIT:
            others_lit = any(obs.lamp_lit[robot, other] for other in self.lamps if other != lamp)
            if not lit and others_lit:
                self.phase = Phase.LEAVE
            elif lit and not window and obs.energy[robot] <= self.eat_below:
                self.phase = Phase.APPROACH
            else:
                return np.zeros(2)
        if self.phase == Phase.APPROACH:
            if window or obs.bumped[robot, lamp] or np.linalg.norm(centre - xy) <= _TOUCH + 0.001:
                self.phase = Phase.TURN_BACK
            else:
                return 0.5 * _drive_to(xy, heading, centre)
        if self.phase == Phase.TURN_BACK:
            if _aligned(heading, axis):
                self.phase = Phase.SOAK
            else:
                return _spin_to(heading, axis)
        if self.phase == Phase.SOAK:
            if window:
                return np.zeros(2)
            self.phase = Phase.TURN_FRONT
        if self.phase == Phase.TURN_FRONT:
            if _aligned(heading, -axis):
                self.phase = Phase.WAIT
                return np.zeros(2)
            return _spin_to(heading, -axis)
        if self.phase == Phase.LEAVE:
            if np.linalg.norm(entrance - xy) < 0.01:
                self.target = (self.target + 1) % len(self.lamps)
                self.phase = Phase.TRAVEL
                return np.zeros(2)
            if not _aligned(heading, entrance - xy) and np.linalg.norm(entrance - xy) > 0.02:
                return _spin_to(heading, entrance - xy)
            return _drive_to(xy, heading, entrance)
        return np.zeros(2)


def _angle_to(heading: float, direction: np.ndarray) -> float:
    error = np.arctan2(direction[1], direction[0]) - heading
    return float((error + np.pi) % (2 * np.pi) - np.pi)


def _aligned(heading: float, direction: np.ndarray) -> bool:
    return abs(_angle_to(heading, direction)) < _ALIGNED


def _spin_to(heading: float, direction: np.ndarray) -> np.ndarray:
    """Turns in place towards a direction, slowing near it (opposite wheel speeds)."""
    speed = float(np.clip(3.0 * _angle_to(heading, direction), -1.0, 1.0))
    if abs(speed) < 0.15:
        speed = 0.15 * np.sign(speed)
    return np.array([-speed, speed])


def _drive_to(xy: np.ndarray, heading: float, target: np.ndarray) -> np.ndarray:
    """Spins towards a point when far off course, else drives at it steering proportionally."""
    error = _angle_to(heading, target - xy)
    if abs(error) > np.radians(20.0):
        return _spin_to(heading, target - xy)
    distance = np.linalg.norm(target - xy)
    forward = float(np.clip(distance / 0.02, 0.2, 1.0))
    steer = float(np.clip(2.0 * error, -0.5, 0.5))
    return np.array([forward - steer, forward + steer])


def standing_still(obs: world_lib.Observation, robot: int, layout) -> np.ndarray:
    """The policy that never moves."""
    del obs, robot, layout  # Unused.
    return np.zeros(2)
