"""Scripted foragers with privileged knowledge of the arena: they check that the task is well posed.

SPEC §2 asks, before any learning, for three scripted policies that move only the way the three behaviours
move (spin in place, drive forward, steer, stand still): standing still dies; a forager that stays at one lamp
dies within 200,000 steps; a forager that tours the lamps survives 100,000 steps. Both foragers follow the same
rules and differ only in the lamps they may use:

- at a lamp, facing it: if it is lit and the robot is hungry enough that a window's energy is not wasted
  against the full battery (E ≤ `eat_below`), drive forward until the bump, spin round so the rear sensors
  face the lamp, stand still until the window closes, drive forward out of touch and spin back; otherwise stand
  still and wait;
- a touring forager leaves a dark lamp for the next one while another of its lamps is lit (else it waits,
  standing still being the cheapest); a one-lamp forager waits by its lamp until it is lit again.

The foragers read the robot's pose and the lamp states straight from the world (`world.Observation`); they
are tools for tests and demos, not agents. The oracle (`Oracle`, `situations`) chooses among the three behaviours
from the same privileged state; the food budget it measures through the runner's loop (`khepera-emo budget`, a
sweep's budgets) is `runs/budget.py`, so that nothing here imports `runs/`.
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from khepera_emo.arena import world as world_lib

# Where a forager stops outside a nest, m from the lamp's centre along the opening.
_ENTRANCE = 0.14
_ALIGNED = np.radians(4.0)  # heading error that counts as facing a direction, rad
_CLEAR = 0.01  # how far from touching the lamp a forager waits, m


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
    STEP_OUT = 8  # its back to the lamp, driving forward until out of touch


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
        touch = layout.lamp_half + layout.robot_radius  # lamp centre to robot centre when they touch, m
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
            if window or obs.bumped[robot, lamp] or np.linalg.norm(centre - xy) <= touch + 0.001:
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
            self.phase = Phase.STEP_OUT
        if self.phase == Phase.STEP_OUT:
            # Out of touch before facing the lamp again: a robot that waits touching a lit lamp opens window after
            # window against it, facing it, and eats almost nothing.
            if np.linalg.norm(centre - xy) < touch + _CLEAR:
                return np.array([0.5, 0.5])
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


def spent_windows(windows_left_before: np.ndarray, windows_left_after: np.ndarray) -> np.ndarray:
    """(N, n_lamps) windows each lamp still gave before and after a step → (N,) windows of the K spent in the step.

    In the default reading of the lamps' rules a window is spent as it opens (so this counts the windows opened, as
    `Observation.opened` does); with `lamp_spent_by` "eaten-windows" it is spent as it closes, if eaten from; with
    "energy-taken" none is. A relit lamp gets K back, which is not a spending.
    """
    return np.maximum(windows_left_before - windows_left_after, 0).sum(axis=1)


@dataclasses.dataclass
class Rollout:
    """What a scripted forager did through the composer door (`demo_rollout`).

    Attributes:
        energy: (T,) E after each step; T is the steps run (fewer than asked when the episode ended).
        windows: release windows opened.
        collisions: steps in contact.
        lamps_lit: (n_lamps,) which lamps were lit at the end.
        alive: the robot's battery was not empty at the end.
        xy: (2,) its final position, m.
        control_dt: seconds per step.
    """

    energy: np.ndarray
    windows: int
    collisions: int
    lamps_lit: np.ndarray
    alive: bool
    xy: np.ndarray
    control_dt: float


def demo_rollout(steps: int, seed: int) -> Rollout:
    """`khepera-emo demo`: a forager touring the three lamps drives `task.make_env(seed)` for `steps` steps.

    Raises:
        ValueError: steps < 1 or seed < 0 (named).
    """
    from khepera_emo.task import make_env  # the composer door: only this demo of the module needs it

    if steps <= 0:
        raise ValueError(f"--steps={steps}: expected a positive number of steps")
    if seed < 0:
        raise ValueError(f"--seed={seed}: expected a non-negative integer")
    env = make_env(seed=seed)
    timestep = env.reset()
    readings = env.task.robot.readings
    forager = Forager(lamps=(0, 1, 2), eat_below=0.9)
    layout = env.task.core.layout
    collisions = windows = 0
    energy = []
    for _ in range(steps):
        timestep = env.step(forager.act(readings, 0, layout))
        before, readings = readings, env.task.robot.readings
        collisions += int(readings.collision[0])
        windows += int((readings.window_open[0] & ~before.window_open[0]).sum())
        energy.append(readings.energy[0])
        if timestep.last():
            break
    return Rollout(
        energy=np.asarray(energy),
        windows=windows,
        collisions=collisions,
        lamps_lit=readings.lamp_lit[0].copy(),
        alive=not bool(readings.dead[0]),
        xy=readings.xy[0].copy(),
        control_dt=float(env.task.config.control_dt),
    )


def standing_still(obs: world_lib.Observation, robot: int, layout) -> np.ndarray:
    """The policy that never moves."""
    del obs, robot, layout  # Unused.
    return np.zeros(2)


# --- coordinators that choose among the three behaviours at the emotional controller's triggers (SPEC §2 (4), (5)) ---


@dataclasses.dataclass(frozen=True)
class Oracle:
    """A privileged coordinator that chooses among the three behaviours only (SPEC §2, condition (4)).

    It selects only where the emotional controller's event detector triggers (as a learner would), and a selection
    resets restlessness and the behaviours' memory as a learner's does. Its rules, at a trigger, from the world's
    observation (privileged: it reads the energy and which lamps' windows are open):

    1. a release window is open at a lamp within the odour radius (it can eat): avoid obstacles, which turns the
       robot's back to the lamp it has just bumped and stands there;
    2. else, hungry (E ≤ `eat_below`) and a lamp's light seen (only lit lamps shine): seek light, which ends in a
       bump (a new window);
    3. else, hungry: wall following, to find a lamp;
    4. else (not hungry): avoid obstacles, which stands still once out of range (standing is the cheapest).

    Args:
        eat_below: energy at or below which it looks for food [chosen: 0.9]. It tops up early, wasting some of a
            window against the full battery, because the danger is elsewhere: between triggers a wall-following
            robot can lap the arena without a trigger, passing every nest's opening (measured, issue 9: with 0.7
            most of its deaths came after 3,000 steps of one wall-following run begun at E ≈ 0.5). Over 150,000
            steps the waste is what kills (issue 23: 43 % of its windows' gain lost against the full battery, the
            three lamps exhausted together, deaths once all are dark).
        search_below: energy at or below which it goes looking in the dark (wall following); None: `eat_below`.
            A lower `eat_below` with a higher `search_below` eats only what fits and searches early.
    """

    eat_below: float = 0.9
    search_below: float | None = None

    def choose(self, observation: world_lib.Observation, robots: np.ndarray) -> np.ndarray:
        """(M,) behaviours (indices into behaviours.BEHAVIOURS) for the listed robots."""
        return ORACLE_PICKS[situations(observation, robots, self.eat_below, self.search_below)]


# The situations the oracle's rules tell apart, from privileged world state (for the oracle and for analysis, never
# for a learner), and the behaviour it picks in each (indices into behaviours.BEHAVIOURS: avoid, seek, wall, avoid).
SITUATIONS = ("smell", "hungry_light", "hungry_dark", "fed")
ORACLE_PICKS = np.array([0, 1, 2, 0])


def situations(
    observation: world_lib.Observation, robots: np.ndarray, eat_below: float = 0.9, search_below: float | None = None
) -> np.ndarray:
    """(M,) the situation (index into SITUATIONS) of each listed robot, in the Oracle's order of rules: a window it
    can smell is open; else hungry (E ≤ eat_below) with a lamp's light seen; else hungry (E ≤ search_below, default
    eat_below) in the dark; else fed."""
    from khepera_emo import behaviours  # the world's tools do not otherwise need the agent side

    energy = observation.energy[robots]
    smell = observation.sensations[robots, 5] > 0
    sees_light = observation.light[robots].max(axis=1) > behaviours.LIGHT_THRESHOLD
    search = energy <= (eat_below if search_below is None else search_below)
    return np.select([smell, (energy <= eat_below) & sees_light, search & ~sees_light], [0, 1, 2], 3)
