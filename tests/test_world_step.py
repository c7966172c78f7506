"""The compiled step of the world core (`world_step.py`) does what the numpy code it replaced did, bit for bit.

`reference_step` below is that numpy code (world.py's `observe` and `_observation` before the kernels), kept as the
oracle; random states put every lamp, energy and restlessness rule at its edges.
"""

from __future__ import annotations

import numpy as np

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
    opens = bumped & lit & (c["window_steps_left"] == 0) & (c["windows_left"] > 0)
    c["window_steps_left"][opens] = cfg.window_steps
    c["windows_left"][opens] -= 1
    window_open = c["window_steps_left"] > 0

    gained = cfg.energy_gain * c["window_light"][:, list(REAR_SENSORS)].mean(axis=1)
    spent = cfg.c_idle + cfg.c_motor * c["usage"]
    energy = np.clip(c["energy"] - spent + gained, 0.0, 1.0)
    c["window_steps_left"][window_open] -= 1
    exhausted = window_open & (c["window_steps_left"] == 0) & (c["windows_left"] == 0)
    recovering = c["recovery_steps_left"] > 0
    c["recovery_steps_left"][recovering] -= 1
    relit = recovering & (c["recovery_steps_left"] == 0)
    c["windows_left"][relit] = cfg.windows_per_lamp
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
        "window_steps_left": c["window_steps_left"],
        "windows_left": c["windows_left"],
        "recovery_steps_left": c["recovery_steps_left"],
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
    for name in ("bumped", "lit", "window_open"):
        out[name] = np.empty((N, LAMPS), dtype=bool)
    world_step.open_windows(
        c["history"],
        c["contact_history"],
        c["recovery_steps_left"],
        c["window_steps_left"],
        c["windows_left"],
        world_step.WindowParams.of(cfg),
        out["collision"],
        out["bumped"],
        out["lit"],
        out["window_open"],
    )
    params = world_step.AdvanceParams.of(cfg)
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
        world_step.SensationParams.of(cfg),
        sensations,
    )
    out.update({name: c[name] for name in ("window_steps_left", "windows_left", "recovery_steps_left")})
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
