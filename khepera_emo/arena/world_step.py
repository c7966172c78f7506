"""The world core's arithmetic of a control step (SPEC §2, §3, §3.1), robot by robot in compiled kernels.

`world.WorldCore.observe` calls `open_windows` after the physics substeps (contacts and lamps), then the sensors
(`sensors.read`), then `advance` (energy, the lamps' windows, restlessness, temperature) and `sensations`.
Each kernel does the same floating-point operations in the same order as the numpy code it replaced
(tests/test_world_step.py keeps that code as its reference and compares them bit for bit), and writes only the rows
and arrays it is given, so that a robot's values do not depend on its batch.
"""

from __future__ import annotations

import math
import typing
from typing import NamedTuple

import numba
import numpy as np

from khepera_emo.config import RobotConfigs, WorldConfig


def _record_of(record: type, configs: RobotConfigs | WorldConfig, n: int | None = None):
    """A kernel's record of the robots' world configs: each field of the same name, one value per robot as an (N,)
    array of the record's type (int64 or float64): numba compiles a kernel for its record's types, so they must not
    follow the config's. A robot's value is its own, so robots of different settings share a batch.

    Args:
        configs: each robot's config (`config.RobotConfigs`), or one config for n robots.
        n: the number of robots, with one config.
    """
    configs = configs if isinstance(configs, RobotConfigs) else RobotConfigs.of(configs, 1 if n is None else n)
    kinds = typing.get_type_hints(record)  # int or float
    return configs.derived(
        record,
        lambda: record(*(configs.column(name, _DTYPES[kinds[name]]) for name in record._fields)),
    )


_DTYPES = {int: np.int64, float: np.float64}


def rows_of(record, rows):
    """The record of some of a batch's robots (`rows`: indices or a slice into its robots)."""
    return type(record)(*(values[rows] for values in record))


class WindowParams(NamedTuple):
    """The world's constants that `open_windows` reads (WorldConfig's fields and properties of the same names), each
    an (N,) array of every robot's value (`_record_of`); so are the other records'."""

    window_steps: int
    reopen_after_leaving: int  # 1: a new window needs a new hit (world.window_reopens "after-leaving")
    spend_eaten_windows_only: int  # 1: a window is spent when it closes, if eaten from ("eaten-windows")
    lamp_holds_energy: int  # 1: a lamp is spent by the energy taken, not by counting windows ("energy-taken")

    of = classmethod(_record_of)


class AdvanceParams(NamedTuple):
    """The world's constants that `advance` reads (WorldConfig's fields of the same names), by name."""

    energy_gain: float
    c_idle: float
    c_motor: float
    still_threshold: float
    restlessness_up: float
    restlessness_down: float
    temperature_rate: float
    temperature_gain: float
    windows_per_lamp: int
    recovery_steps: int
    spend_eaten_windows_only: int  # 1: world.lamp_spent_by "eaten-windows"
    lamp_holds_energy: int  # 1: world.lamp_spent_by "energy-taken"
    lamp_energy: float  # what a lit lamp holds with "energy-taken": K × lamp_energy_per_window

    of = classmethod(_record_of)


class SensationParams(NamedTuple):
    """The world's constants that `sensations` reads (WorldConfig's fields of the same names), by name."""

    energy_gain: float
    odour_radius: float

    of = classmethod(_record_of)


@numba.njit(cache=True, nogil=True)
def energy_spent(c_idle, c_motor, usage):  # pragma: no cover - compiled
    """Energy spent in a step at motor usage u (SPEC §2): c_idle + c_motor · u, per step (numbers or arrays); the one
    place this is written, for the world's step and for the scripted budgets."""
    return c_idle + c_motor * usage


@numba.njit(cache=True, nogil=True)
def open_windows(  # pragma: no cover - compiled
    history,
    contact_history,
    recovery_steps_left,
    window_steps_left,
    windows_left,
    left_lamp,
    eaten,
    params,
    collision,
    bumped,
    lit,
    window_open,
    opened,
):
    """Contacts of the step and the lamps' release windows (SPEC §3.1), before the readings.

    Args:
        history: (N, nhistory) MjData.history after the substeps.
        contact_history: (1 + L, n_substeps) indices into a history row of the chassis contact sensor's values
            (row 0) and each lamp's, one per substep.
        recovery_steps_left, window_steps_left, windows_left: (N, L) the lamps' state (`world.CoreState`);
            the last two are changed in place.
        left_lamp, eaten: (N, L) the lamps' state of the world's readings (`world.CoreState`), changed in place.
        params: the world's constants (`WindowParams`): W, the steps of a release window, and the reading of the
            lamps' rules.
        collision: (N,) out: the chassis touched an obstacle on some substep.
        bumped: (N, L) out: the chassis touched that lamp on some substep.
        lit: (N, L) out: the lamp is lit (not recovering).
        window_open: (N, L) out: the lamp's window is open during this step.
        opened: (N, L) out: the lamp's window opened on this step.
    """
    n_substeps = contact_history.shape[1]
    for r in range(history.shape[0]):
        touched = False
        for k in range(n_substeps):
            touched = touched or history[r, contact_history[0, k]] > 0
        collision[r] = touched
        for lamp in range(window_open.shape[1]):
            touched = False
            for k in range(n_substeps):
                touched = touched or history[r, contact_history[1 + lamp, k]] > 0
            bumped[r, lamp] = touched
            # A bump on a lit lamp with no open window opens one; counting windows, it needs one of the K left.
            lit[r, lamp] = recovery_steps_left[r, lamp] == 0
            opens = touched and lit[r, lamp] and window_steps_left[r, lamp] == 0
            if not params.lamp_holds_energy[r]:
                opens = opens and windows_left[r, lamp] > 0
            if params.reopen_after_leaving[r]:  # "hitting the light again" (§3.1): contact broke since the last window
                opens = opens and left_lamp[r, lamp]
            opened[r, lamp] = opens
            if opens:
                window_steps_left[r, lamp] = params.window_steps[r]
                if not (params.lamp_holds_energy[r] or params.spend_eaten_windows_only[r]):
                    windows_left[r, lamp] -= 1  # the paper's "a few times", read as windows opened (the default)
                eaten[r, lamp] = False
                left_lamp[r, lamp] = False
            elif not touched:
                left_lamp[r, lamp] = True
            window_open[r, lamp] = window_steps_left[r, lamp] > 0


@numba.njit(cache=True, nogil=True)
def advance(  # pragma: no cover - compiled
    window_light,
    rear_sensors,
    usage,
    xy,
    prev_xy,
    selected,
    window_open,
    window_steps_left,
    windows_left,
    recovery_steps_left,
    eaten,
    lamp_store,
    energy,
    restlessness,
    temperature,
    params,
    gained,
):
    """Energy, the lamps' windows, restlessness and temperature after the readings (SPEC §2, §3, §3.1).

    Args:
        window_light: (N, 8) the noise-free normalised light of the lamps whose window is open.
        rear_sensors: the two rear sensors' indices, through which energy is taken.
        usage: (N,) motor usage u of this step.
        xy, prev_xy: (N, 2) the centres now and at the end of the previous step, m.
        selected: (N,) a behaviour was selected since the last step; cleared in place.
        window_open: (N, L) the windows open during this step.
        window_steps_left, windows_left, recovery_steps_left: (N, L) the lamps' state, changed in place.
        eaten, lamp_store: (N, L) the lamps' state of the world's readings: energy was taken in the open window;
            the energy a lamp still holds ("energy-taken"). Changed in place.
        energy, restlessness, temperature: (N,) the robots' state, changed in place.
        params: the world's constants (`AdvanceParams`), K and R among them.
        gained: (N,) out: energy gained this step.
    """
    for r in range(energy.shape[0]):
        gain, still_threshold, temperature_rate = (
            params.energy_gain[r],
            params.still_threshold[r],
            params.temperature_rate[r],
        )
        up, down = params.restlessness_up[r], params.restlessness_down[r]
        # Energy (SPEC §2): gained through the two rear light sensors from lamps with an open window.
        gained[r] = gain * ((window_light[r, rear_sensors[0]] + window_light[r, rear_sensors[1]]) / 2.0)
        if params.lamp_holds_energy[r]:  # a lamp gives no more than it holds
            held = 0.0
            for lamp in range(window_open.shape[1]):
                if window_open[r, lamp]:
                    held += lamp_store[r, lamp]
            gained[r] = min(gained[r], held)
        spent = energy_spent(params.c_idle[r], params.c_motor[r], usage[r])
        energy[r] = min(max(energy[r] - spent + gained[r], 0.0), 1.0)

        # Window countdown; a lamp whose last window closes (or whose energy runs out) is exhausted, dark for R steps.
        to_take = gained[r]
        for lamp in range(window_open.shape[1]):
            if window_open[r, lamp]:
                window_steps_left[r, lamp] -= 1
                if gained[r] > 0.0:  # lamps are farther apart than the light's range: only the open one feeds
                    eaten[r, lamp] = True
            if params.lamp_holds_energy[r]:
                if window_open[r, lamp]:
                    taken = min(lamp_store[r, lamp], to_take)
                    lamp_store[r, lamp] -= taken
                    to_take -= taken
                exhausted = window_open[r, lamp] and lamp_store[r, lamp] <= 0.0
                if exhausted:
                    window_steps_left[r, lamp] = 0
            else:
                closes = window_open[r, lamp] and window_steps_left[r, lamp] == 0
                if closes and params.spend_eaten_windows_only[r] and eaten[r, lamp]:
                    windows_left[r, lamp] -= 1  # "eaten-windows": a window is spent when it closes, if eaten from
                exhausted = closes and windows_left[r, lamp] == 0
            if recovery_steps_left[r, lamp] > 0:
                recovery_steps_left[r, lamp] -= 1
                if recovery_steps_left[r, lamp] == 0:  # relit
                    windows_left[r, lamp] = params.windows_per_lamp[r]
                    lamp_store[r, lamp] = params.lamp_energy[r]
            if exhausted:
                recovery_steps_left[r, lamp] = params.recovery_steps[r]

        # Restlessness (SPEC §3): reset by a selection, then up while standing still, down while moving.
        if selected[r]:
            restlessness[r] = 0.0
            selected[r] = False
        still = math.hypot(xy[r, 0] - prev_xy[r, 0], xy[r, 1] - prev_xy[r, 1]) < still_threshold
        restlessness[r] = min(max(restlessness[r] + (up if still else -down), 0.0), 1.0)
        # Temperature (SPEC §3) towards min(1, gain · u): with the default gain 1 that is u itself, bit for bit.
        heat = min(1.0, params.temperature_gain[r] * usage[r])
        temperature[r] = temperature[r] + temperature_rate * (heat - temperature[r])


@numba.njit(cache=True, nogil=True)
def sensations(  # pragma: no cover - compiled
    energy,
    collision,
    restlessness,
    temperature,
    gained,
    window_open,
    xy,
    lamp_xy,
    light,
    proximity,
    params,
    out,
):
    """The eight sensations of SPEC §3, in FEELING_NAMES order, into out (n, 8).

    hunger 1 − E; pain: a collision; restlessness; temperature; eating: the energy gained over g; smell: an open
    window's lamp nearer than the odour radius; warmth: the highest light reading; proximity: the highest IR reading.
    """
    for r in range(energy.shape[0]):
        smell = False
        for lamp in range(lamp_xy.shape[0]):
            dx, dy = xy[r, 0] - lamp_xy[lamp, 0], xy[r, 1] - lamp_xy[lamp, 1]
            smell = smell or (window_open[r, lamp] and math.sqrt(dx * dx + dy * dy) < params.odour_radius[r])
        warmth, near = light[r, 0], proximity[r, 0]
        for i in range(1, light.shape[1]):
            warmth, near = max(warmth, light[r, i]), max(near, proximity[r, i])
        out[r, 0] = 1.0 - energy[r]
        out[r, 1] = 1.0 if collision[r] else 0.0
        out[r, 2] = restlessness[r]
        out[r, 3] = temperature[r]
        out[r, 4] = gained[r] / params.energy_gain[r] if params.energy_gain[r] > 0 else 0.0
        out[r, 5] = 1.0 if smell else 0.0
        out[r, 6] = warmth
        out[r, 7] = near
