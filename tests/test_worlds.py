"""The free constants of a fitted world and the values added for them (issue 36; docs/departures.md, item 22): each
does what it says when moved, and at its default changes nothing (the smoke references recompute byte for byte,
tests/test_reference_run.py)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest
from test_world_step import CONFIG, kernel_step, random_case, reference_step

from khepera_emo import behaviours
from khepera_emo.config import BehaviourConfig, EmotionConfig, WorldConfig
from khepera_emo.emotion import FEELINGS, EmotionModel
from khepera_emo.run_setup import Setup
from khepera_emo.runs import screening, sweep
from khepera_emo.worlds import FIT_BASE, FREE_CONSTANTS, WORLDS, FreeConstant, check_world, free_constant

HUNGER = FEELINGS.index("hunger")


def test_every_free_constant_is_a_config_field_whose_default_lies_in_its_range():
    defaults = Setup.resolve(tuple(FIT_BASE.items()))
    for constant in FREE_CONSTANTS:
        section, field = constant.key.split(".")
        value = getattr(getattr(defaults, section), field)  # raises if the key is not a field
        assert constant.low <= value <= constant.high, constant.key  # today's world is a point the fit can reach
        assert constant.why, constant.key
    assert len({c.key for c in FREE_CONSTANTS}) == len(FREE_CONSTANTS)


@pytest.mark.parametrize("constant", FREE_CONSTANTS, ids=lambda c: c.key)
def test_a_constant_maps_its_range_and_back(constant):
    assert constant.value(0.0) == pytest.approx(constant.low, rel=1e-5)
    assert constant.value(1.0) == pytest.approx(constant.high, rel=1e-5)
    if not constant.integer:
        assert constant.unit(constant.value(0.3)) == pytest.approx(0.3, abs=1e-5)
    Setup.resolve(((constant.key, constant.value(0.5)),))  # a valid value of its field


def test_bad_ranges_and_names_are_named():
    with pytest.raises(ValueError, match="low=2, high=1"):
        FreeConstant("world.c_motor", 2, 1)
    with pytest.raises(ValueError, match="expected > 0 on a log scale"):
        FreeConstant("world.c_motor", 0, 1, log=True)
    with pytest.raises(ValueError, match="unit=1.5"):
        FREE_CONSTANTS[0].value(1.5)
    with pytest.raises(ValueError, match="world='nope': expected one of default"):
        check_world("nope")
    with pytest.raises(ValueError, match="expected a free constant"):
        free_constant("world.c_idle")
    assert WORLDS["default"] == {}


def test_temperature_saturates_at_one_over_its_gain():
    rng = np.random.default_rng(5)
    case = random_case(rng)
    hot = dataclasses.replace(CONFIG, temperature_gain=2.5)
    got = kernel_step(case, hot)["temperature"]
    heat = np.minimum(1.0, 2.5 * case["usage"])
    np.testing.assert_allclose(got, case["temperature"] + hot.temperature_rate * (heat - case["temperature"]))
    # At the default gain, the kernel is the numpy code of before, bit for bit.
    np.testing.assert_array_equal(kernel_step(case, CONFIG)["temperature"], reference_step(case, CONFIG)["temperature"])
    with pytest.raises(ValueError, match="temperature_gain=0.5"):
        WorldConfig(temperature_gain=0.5)


def _wall_readings() -> np.ndarray:
    """Two robots: one with a wall at its left side (sensors 0 and 1), one on open floor."""
    readings = np.zeros((2, 16))
    readings[0, 0], readings[0, 1] = 0.5, 0.1
    return readings


def test_wall_following_goes_at_wall_speed_along_a_wall_and_at_full_speed_without_one():
    full = behaviours.wall_following(_wall_readings())
    slow = behaviours.wall_following(_wall_readings(), BehaviourConfig(wall_speed=0.4))
    np.testing.assert_allclose(slow[0], 0.4 * full[0])
    np.testing.assert_array_equal(slow[1], [1.0, 1.0])  # no wall in sight: full speed ahead (§3.3)
    np.testing.assert_array_equal(behaviours.wall_following(_wall_readings(), BehaviourConfig(wall_speed=1.0)), full)
    with pytest.raises(ValueError, match="wall_speed=0"):
        BehaviourConfig(wall_speed=0.0)


@pytest.mark.parametrize(("exponent", "energy"), [(1.0, 0.6), (2.0, 0.6), (3.0, 0.2)])
def test_the_hunger_feeling_as_a_power_of_the_deficit(exponent, energy):
    sensations = np.zeros((1, len(FEELINGS)))
    sensations[0, HUNGER] = 1.0 - energy
    config = EmotionConfig(hunger_shape="power", hunger_exponent=exponent)
    felt = EmotionModel(config).step(sensations).feelings[0, HUNGER]
    assert felt == pytest.approx((1.0 - energy) ** exponent)
    linear = EmotionModel(EmotionConfig()).step(sensations).feelings[0, HUNGER]
    if exponent == 1.0:
        assert felt == linear  # p = 1 is the paper's linear hunger, bit for bit


def test_the_screening_sweep_holds_one_setting_per_morris_point(tmp_path):
    path = screening.write_screening(tmp_path, trajectories=2, levels=4, trials=2, steps=500_000)
    parsed = sweep.load_sweep(path)
    record = json.loads((tmp_path / screening.MORRIS_FILE).read_text())
    units = np.asarray(record["units"])
    assert units.shape == (2 * (len(FREE_CONSTANTS) + 1), len(FREE_CONSTANTS))
    points = [s for s in parsed.settings if s.name.startswith("p")]
    assert len(points) == len(units) and parsed.settings[0].name == "baseline"
    assert parsed.experiment.controllers == ("emotional",) and parsed.experiment.trials == 2
    assert (parsed.experiment.steps, parsed.experiment.period, parsed.experiment.workers) == (500_000, 10_000, 1)
    first = dict(points[0].overrides)
    for constant, unit in zip(FREE_CONSTANTS, units[0], strict=True):
        assert first[constant.key] == pytest.approx(constant.value(float(unit)), rel=1e-5)
    assert first["emotion.hunger_shape"] == "power"


def test_the_screening_finds_the_constant_that_moves_a_statistic(tmp_path, monkeypatch):
    constants = FREE_CONSTANTS[:3]
    screening.write_screening(tmp_path, trajectories=4, levels=4, trials=2, steps=1_000, constants=constants)
    units = np.asarray(json.loads((tmp_path / screening.MORRIS_FILE).read_text())["units"])
    # Statistics built so that only the first constant moves the energy, and nothing moves the rest.
    rng = np.random.default_rng(3)
    made = pd.DataFrame(
        {
            "point": [f"p{k:03d}" for k in range(len(units))],
            "emotion": 0.1 + 1e-4 * rng.standard_normal(len(units)),
            "events_pct": 0.5 + 1e-4 * rng.standard_normal(len(units)),
            "energy": 0.5 + 0.2 * units[:, 0],
            "collisions_pct": 1.0 + 1e-4 * rng.standard_normal(len(units)),
            "distance": 2.5 + 1e-4 * rng.standard_normal(len(units)),
        }
    )
    monkeypatch.setattr(screening, "point_statistics", lambda _: made)
    indices = screening.analyse_screening(tmp_path)
    energy = indices[indices.statistic == "energy"].set_index("constant")
    assert energy.loc[constants[0].key, "mu_star"] == pytest.approx(0.2, rel=1e-6)
    assert energy.loc[constants[0].key, "moves"] and not energy.loc[constants[1].key, "moves"]
    assert not indices[indices.statistic == "emotion"].mu_star.gt(0.01).any()


def test_a_points_statistics_come_from_its_part_before_the_sweep_has_finished(tmp_path):
    path = screening.write_screening(
        tmp_path, trajectories=2, levels=4, trials=2, steps=200, constants=FREE_CONSTANTS[:2]
    )
    sweep.run_sweep(sweep.load_sweep(path), tmp_path / "sweep", workers=1)
    finished = screening.point_statistics(tmp_path / "sweep")
    for periods in (tmp_path / "sweep").glob("settings/*/periods.csv"):
        periods.unlink()  # as while the sweep runs: only each point's part is there
    pd.testing.assert_frame_equal(screening.point_statistics(tmp_path / "sweep"), finished)
    assert finished.emotion.notna().all() and len(finished) == 2 * 3


def test_an_effect_within_the_noise_of_the_points_trials_moves_nothing(tmp_path, monkeypatch):
    constants = FREE_CONSTANTS[:3]
    screening.write_screening(tmp_path, trajectories=4, levels=4, trials=2, steps=1_000, constants=constants)
    units = np.asarray(json.loads((tmp_path / screening.MORRIS_FILE).read_text())["units"])
    n = len(units)
    # Energy: the points' means have a standard error of 0.03; the first constant's effect is 0.2 per range, the
    # second's 0.03 (15 % of the largest, but below what noise of that size alone makes μ*: 0.051).
    made = pd.DataFrame(
        {
            "point": [f"p{k:03d}" for k in range(n)],
            **{s: np.full(n, 0.5) for s in ("emotion", "events_pct", "collisions_pct", "distance")},
            "energy": 0.5 + 0.2 * units[:, 0] + 0.03 * units[:, 1],
            **{f"se:{s}": np.full(n, 0.03) for s in ("emotion", "events_pct", "energy", "collisions_pct", "distance")},
        }
    )
    monkeypatch.setattr(screening, "point_statistics", lambda _: made)
    energy = screening.analyse_screening(tmp_path).query("statistic == 'energy'").set_index("constant")
    floor = 2 * 0.03 / (np.sqrt(np.pi) * (4 / 6))  # √(2/π)·√2·SE/Δ, Δ = 2/3 at 4 levels
    assert energy.noise_floor.iloc[0] == pytest.approx(floor)
    assert energy.loc[constants[0].key, "moves"]
    second = energy.loc[constants[1].key]
    assert second.mu_star == pytest.approx(0.03) and second.share > 0.1
    assert not energy.loc[constants[1].key, "moves"]  # above 0 and a tenth of the largest, not above the floor


def test_the_fit_keeps_the_surest_movers_of_each_statistic():
    rows = []
    for statistic, movers in {"energy": {"a": 0.05, "b": 0.03, "c": 0.02}, "distance": {"c": 1.0, "d": 0.5}}.items():
        for constant, mu_star in movers.items():
            rows.append({"statistic": statistic, "constant": constant, "mu_star": mu_star, "mu_star_conf": 0.0})
    rows.append({"statistic": "emotion", "constant": "e", "mu_star": 0.5, "mu_star_conf": 0.0})
    indices = pd.DataFrame(rows).assign(moves=lambda t: t.constant != "e")  # e is big but does not clear its floor
    named = {"a": FREE_CONSTANTS[0].key, "b": FREE_CONSTANTS[1].key, "c": FREE_CONSTANTS[2].key}
    named |= {"d": FREE_CONSTANTS[3].key, "e": FREE_CONSTANTS[4].key}
    indices["constant"] = indices.constant.map(named)
    assert screening.kept_constants(indices, per_statistic=2) == [named[k] for k in "abcd"]
    assert screening.kept_constants(indices, per_statistic=1) == [named["a"], named["c"]]
