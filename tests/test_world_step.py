"""The compiled step of the world core (`world_step.py`) does what the numpy code it replaced did, bit for bit.

`reference_step` below is that numpy code (world.py's `observe` and `_observation` before the kernels), kept as the
oracle, with the readings of the lamps' rules (`WorldConfig.lamp_spent_by`, `window_reopens`) written beside it in
the same numpy; random states put every lamp, energy and restlessness rule at its edges.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from khepera_emo.arena import world_step
from khepera_emo.arena.sensors import REAR_SENSORS
from khepera_emo.config import WorldConfig

N, LAMPS, SUBSTEPS, HISTORY = 4000, 3, 5, 64
CONFIG = WorldConfig()


def random_case(rng: np.random.Generator) -> dict:
    """States and inputs with many robots at the rules' edges: windows about to close, lamps about to relight."""
    contact_history = rng.permutation(HISTORY)[: (1 + LAMPS) * SUBSTEPS].reshape(1 + LAMPS, SUBSTEPS)
    history = np.where(rng.random((N, HISTORY)) < 0.05, rng.random((N, HISTORY)), 0.0)
    xy = rng.uniform(-0.5, 0.5, (N, 2))
    step = rng.choice([0.0, 1e-4, CONFIG.still_threshold, 2e-3], N)[:, None] * rng.choice([-1, 1], (N, 2)) / np.sqrt(2)
    return {
        "history": history,
        "contact_history": contact_history,
        "recovery_steps_left": rng.choice([0, 0, 0, 1, 2, CONFIG.recovery_steps], (N, LAMPS)),
        "window_steps_left": rng.choice([0, 0, 1, 2, CONFIG.window_steps], (N, LAMPS)),
        "windows_left": rng.choice([0, 1, CONFIG.windows_per_lamp], (N, LAMPS)),
        "left_lamp": rng.random((N, LAMPS)) < 0.5,
        "eaten": rng.random((N, LAMPS)) < 0.5,
        "lamp_store": rng.choice([0.0, 1e-3, 0.01, CONFIG.lamp_energy], (N, LAMPS)),
        "energy": rng.choice([0.0, 1e-4, 0.5, 1.0], N) * rng.uniform(0.999, 1.0, N),
        "restlessness": rng.choice([0.0, 0.003, 0.5, 0.998, 1.0], N),
        "temperature": rng.random(N),
        "selected": rng.random(N) < 0.2,
        "usage": rng.choice([0.0, 0.5, 1.0], N) * rng.random(N),
        "prev_xy": xy - step,
        "xy": xy,
        "window_light": np.where(rng.random((N, 8)) < 0.5, rng.random((N, 8)), 0.0),
        "light": rng.random((N, 8)),
        "proximity": rng.random((N, 8)),
        "lamp_xy": rng.uniform(-0.5, 0.5, (LAMPS, 2)),
    }


def reference_step(case: dict, cfg: WorldConfig) -> dict:
    """world.py's numpy bookkeeping before the kernels, on copies of the case's state."""
    c = {k: np.array(v, copy=True) for k, v in case.items()}
    contacts = c["history"][:, c["contact_history"]].max(axis=2) > 0
    collision, bumped = contacts[:, 0], contacts[:, 1:]
    lit = c["recovery_steps_left"] == 0
    opens = bumped & lit & (c["window_steps_left"] == 0)
    if cfg.lamp_spent_by != "energy-taken":
        opens &= c["windows_left"] > 0
    if cfg.window_reopens == "after-leaving":
        opens &= c["left_lamp"]
    c["window_steps_left"][opens] = cfg.window_steps
    if cfg.lamp_spent_by == "opened-windows":
        c["windows_left"][opens] -= 1
    c["eaten"][opens] = False
    c["left_lamp"] = np.where(opens, False, c["left_lamp"] | ~bumped)
    window_open = c["window_steps_left"] > 0

    gained = cfg.energy_gain * c["window_light"][:, list(REAR_SENSORS)].mean(axis=1)
    if cfg.lamp_spent_by == "energy-taken":
        gained = np.minimum(gained, np.where(window_open, c["lamp_store"], 0.0).sum(axis=1))
    spent = cfg.c_idle + cfg.c_motor * c["usage"]
    energy = np.clip(c["energy"] - spent + gained, 0.0, 1.0)
    c["window_steps_left"][window_open] -= 1
    c["eaten"] |= window_open & (gained > 0)[:, None]
    if cfg.lamp_spent_by == "energy-taken":
        to_take = gained.copy()
        for lamp in range(LAMPS):
            taken = np.where(window_open[:, lamp], np.minimum(c["lamp_store"][:, lamp], to_take), 0.0)
            c["lamp_store"][:, lamp] -= taken
            to_take -= taken
        exhausted = window_open & (c["lamp_store"] <= 0.0)
        c["window_steps_left"][exhausted] = 0
    else:
        closes = window_open & (c["window_steps_left"] == 0)
        if cfg.lamp_spent_by == "eaten-windows":
            c["windows_left"][closes & c["eaten"]] -= 1
        exhausted = closes & (c["windows_left"] == 0)
    recovering = c["recovery_steps_left"] > 0
    c["recovery_steps_left"][recovering] -= 1
    relit = recovering & (c["recovery_steps_left"] == 0)
    c["windows_left"][relit] = cfg.windows_per_lamp
    c["lamp_store"][relit] = cfg.lamp_energy
    c["recovery_steps_left"][exhausted] = cfg.recovery_steps
    c["restlessness"][c["selected"]] = 0.0
    still = np.hypot(*(c["xy"] - c["prev_xy"]).T) < cfg.still_threshold
    restlessness = np.clip(c["restlessness"] + np.where(still, cfg.restlessness_up, -cfg.restlessness_down), 0.0, 1.0)
    temperature = c["temperature"] + cfg.temperature_rate * (c["usage"] - c["temperature"])

    lamp_dist = np.linalg.norm(c["xy"][:, None, :] - c["lamp_xy"][None], axis=2)
    smell = (window_open & (lamp_dist < cfg.odour_radius)).any(axis=1)
    sensations = np.stack(
        [
            1.0 - energy,
            collision.astype(float),
            restlessness,
            temperature,
            gained / cfg.energy_gain,
            smell.astype(float),
            c["light"].max(axis=1),
            c["proximity"].max(axis=1),
        ],
        axis=1,
    )
    return {
        "collision": collision,
        "bumped": bumped,
        "lit": lit,
        "window_open": window_open,
        "opened": opens,
        "window_steps_left": c["window_steps_left"],
        "windows_left": c["windows_left"],
        "recovery_steps_left": c["recovery_steps_left"],
        "left_lamp": c["left_lamp"],
        "eaten": c["eaten"],
        "lamp_store": c["lamp_store"],
        "energy": energy,
        "gained": gained,
        "restlessness": restlessness,
        "temperature": temperature,
        "selected": np.zeros(N, dtype=bool),
        "sensations": sensations,
    }


def kernel_step(case: dict, cfg: WorldConfig) -> dict:
    c = {k: np.array(v, copy=True) for k, v in case.items()}
    out = {name: np.empty(N, dtype=bool) for name in ("collision",)}
    for name in ("bumped", "lit", "window_open", "opened"):
        out[name] = np.empty((N, LAMPS), dtype=bool)
    world_step.open_windows(
        c["history"],
        c["contact_history"],
        c["recovery_steps_left"],
        c["window_steps_left"],
        c["windows_left"],
        c["left_lamp"],
        c["eaten"],
        world_step.WindowParams.of(cfg, N),
        out["collision"],
        out["bumped"],
        out["lit"],
        out["window_open"],
        out["opened"],
    )
    params = world_step.AdvanceParams.of(cfg, N)
    gained = np.empty(N)
    world_step.advance(
        c["window_light"],
        REAR_SENSORS,
        c["usage"],
        c["xy"],
        c["prev_xy"],
        c["selected"],
        out["window_open"],
        c["window_steps_left"],
        c["windows_left"],
        c["recovery_steps_left"],
        c["eaten"],
        c["lamp_store"],
        c["energy"],
        c["restlessness"],
        c["temperature"],
        params,
        gained,
    )
    sensations = np.empty((N, 8))
    world_step.sensations(
        c["energy"],
        out["collision"],
        c["restlessness"],
        c["temperature"],
        gained,
        out["window_open"],
        c["xy"],
        c["lamp_xy"],
        c["light"],
        c["proximity"],
        world_step.SensationParams.of(cfg, N),
        sensations,
    )
    lamps = ("window_steps_left", "windows_left", "recovery_steps_left", "left_lamp", "eaten", "lamp_store")
    out.update({name: c[name] for name in lamps})
    out.update({name: c[name] for name in ("energy", "restlessness", "temperature", "selected")})
    out.update(gained=gained, sensations=sensations)
    return out


def test_the_kernels_step_as_the_numpy_code_did():
    rng = np.random.default_rng(11)
    for _ in range(3):
        case = random_case(rng)
        expected, got = reference_step(case, CONFIG), kernel_step(case, CONFIG)
        assert expected.keys() == got.keys()
        for name, value in expected.items():
            np.testing.assert_array_equal(got[name], value, err_msg=name)
        # The case reached the rules it is meant to test.
        assert got["collision"].any() and (got["window_open"] & ~case["window_steps_left"].astype(bool)).any()
        assert (got["recovery_steps_left"] == CONFIG.recovery_steps).any()  # a lamp exhausted
        assert ((case["recovery_steps_left"] == 1) & (got["windows_left"] == CONFIG.windows_per_lamp)).any()  # relit
        assert (got["energy"] == 0.0).any() and (got["energy"] == 1.0).any()
        assert (got["sensations"][:, 5] == 1.0).any() and (got["sensations"][:, 4] > 0).any()


READINGS = [
    {"lamp_spent_by": "eaten-windows"},
    {"window_reopens": "after-leaving"},
    {"lamp_spent_by": "energy-taken"},
    {"lamp_spent_by": "energy-taken", "window_reopens": "after-leaving"},
]
# What a reading of the lamps' rules may change: the lamps' state and windows (and so the smell of an open window),
# and, where a lamp holds energy, what it gives (energy, and the sensations of hunger and eating).
LAMP_OUTPUTS = {"opened", "window_open", "window_steps_left", "windows_left", "recovery_steps_left", "left_lamp"}
LAMP_OUTPUTS |= {"eaten", "lamp_store", "smell"}
FOOD_OUTPUTS = {"energy", "gained", "hunger", "eating"}


def _by_name(outputs: dict) -> dict:
    """The outputs with the sensations split by feeling, so that a change names the one it touches."""
    named = {name: value for name, value in outputs.items() if name != "sensations"}
    for column, feeling in enumerate(("hunger", "pain", "restlessness", "temperature", "eating", "smell")):
        named[feeling] = outputs["sensations"][:, column]
    named["warmth and proximity"] = outputs["sensations"][:, 6:]
    return named


@pytest.mark.parametrize("reading", READINGS, ids=lambda r: "+".join(r.values()))
def test_each_reading_of_the_lamps_rules_steps_as_written_and_changes_only_the_lamps(reading):
    cfg = dataclasses.replace(CONFIG, **reading)
    rng = np.random.default_rng(12)
    case = random_case(rng)
    expected, got, default = reference_step(case, cfg), kernel_step(case, cfg), kernel_step(case, CONFIG)
    for name, value in expected.items():
        np.testing.assert_array_equal(got[name], value, err_msg=name)
    may_change = LAMP_OUTPUTS | (FOOD_OUTPUTS if cfg.lamp_holds_energy else set())
    named, named_default = _by_name(got), _by_name(default)
    changed = {name for name in named if not np.array_equal(named[name], named_default[name])}
    assert changed <= may_change, changed - may_change
    # … and it changes what it says.
    if cfg.reopen_after_leaving:
        assert (default["opened"] & ~got["opened"]).any()  # a robot still at the lamp opens no new window
    if cfg.spend_eaten_windows_only:
        assert (got["windows_left"] != default["windows_left"]).any()
    if cfg.lamp_holds_energy:
        assert (got["gained"] < default["gained"]).any()  # a nearly empty lamp gives what it holds
        assert (got["recovery_steps_left"] != default["recovery_steps_left"]).any()
