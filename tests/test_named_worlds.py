"""Named worlds (`--world`, `worlds.WORLDS`): chosen everywhere a world is, recorded in the manifest, changing nothing
unless chosen, and a run in one reproducible and resumable bit for bit. Every fitted world of the product (`paper-fit`)
is tested so, and a world made for the test stands in for one where the door's test needs no real fit."""

from __future__ import annotations

import dataclasses
import json
import pathlib

import pandas as pd
import pytest
from typer.testing import CliRunner

from khepera_emo import worlds
from khepera_emo.cli import app
from khepera_emo.run_setup import Setup
from khepera_emo.runs.experiment import run_experiment
from khepera_emo.runs.experiment_config import PRESETS, config_from_manifest
from khepera_emo.runs.overrides import directory_setup
from khepera_emo.task import make_env

TEST_WORLD = {"world.c_motor": 2e-4, "behaviour.wall_speed": 0.5, "emotion.hunger_shape": "power"}
SMALL = dataclasses.replace(PRESETS["tiny"], controllers=("emotional", "random"), steps=1_200, workers=1)


@pytest.fixture
def test_world(monkeypatch):
    monkeypatch.setitem(worlds.WORLDS, "test-world", TEST_WORLD)
    return "test-world"


def test_a_world_sets_its_values_and_overrides_come_after_it(test_world):
    setup = Setup.resolve((("world.c_motor", 3e-4),), world=test_world)
    assert setup.world.c_motor == 3e-4  # --set wins over the world
    assert setup.behaviour.wall_speed == 0.5 and setup.emotion.hunger_shape == "power"
    assert Setup.resolve(()) == Setup.resolve((), world="default")
    with pytest.raises(ValueError, match="world='nope': expected one of default"):
        Setup.resolve((), world="nope")


def test_the_default_world_is_the_configs_defaults():
    from khepera_emo.config import BehaviourConfig, ControllerConfig, EmotionConfig, WorldConfig

    assert worlds.WORLDS["default"] == {}
    setup = Setup.resolve(())
    assert setup.world == WorldConfig() and setup.emotion == EmotionConfig()
    assert setup.behaviour == BehaviourConfig() and setup.controller == ControllerConfig()


def test_a_world_changes_nothing_unless_chosen(tmp_path, monkeypatch):
    plain = run_experiment(SMALL, tmp_path / "plain")  # before any other world is there
    monkeypatch.setitem(worlds.WORLDS, "test-world", TEST_WORLD)
    beside = run_experiment(SMALL, tmp_path / "beside")  # another world there, not chosen
    named = run_experiment(dataclasses.replace(SMALL, world="default"), tmp_path / "named")
    assert (plain / "periods.csv").read_bytes() == (beside / "periods.csv").read_bytes()
    assert (plain / "periods.csv").read_bytes() == (named / "periods.csv").read_bytes()
    assert json.loads((plain / "manifest.json").read_text())["config"]["world"] == "default"


def test_every_fitted_world_names_the_rows_it_was_fitted_to():
    # The comparison of worlds judges a world on the rows its fit did not see (worlds.FITTED_ROWS): a world without
    # its entry would have all 25 cells counted as held out.
    from khepera_emo.runs.paper_table import PAPER_TABLE4

    assert set(worlds.FITTED_ROWS) == set(worlds.WORLDS) - {worlds.DEFAULT_WORLD}
    for world, rows in worlds.FITTED_ROWS.items():
        assert rows and set(rows) <= set(PAPER_TABLE4), world


# Every named world of the product is tested as the test's own is; the test's stands in while there is none.
NAMED_WORLDS = sorted(set(worlds.WORLDS) - {worlds.DEFAULT_WORLD}) or ["test-world"]


@pytest.mark.parametrize("world", NAMED_WORLDS)
def test_a_run_in_a_named_world_records_it_differs_and_resumes_bit_for_bit(world, monkeypatch, tmp_path):
    monkeypatch.setitem(worlds.WORLDS, "test-world", TEST_WORLD)
    config = dataclasses.replace(SMALL, world=world, checkpoint_periods=3)
    whole = run_experiment(config, tmp_path / "whole")
    manifest = json.loads((whole / "manifest.json").read_text())
    assert config_from_manifest(manifest).world == world
    expected = Setup.resolve((), world=world)
    assert directory_setup(whole) == expected  # the manifest's resolved configs are the world's
    for key, value in worlds.WORLDS[world].items():
        section, field = key.split(".")
        assert getattr(getattr(expected, section), field) == value, key
    default = run_experiment(SMALL, tmp_path / "default")
    assert (whole / "periods.csv").read_bytes() != (default / "periods.csv").read_bytes()
    # Stopped after its first checkpoint, then resumed: the same bytes as the run that went through.
    from khepera_emo.runs import experiment as experiment_lib

    stopped = tmp_path / "stopped"
    run, manifest = experiment_lib.open_run(config, stopped)
    batch = experiment_lib.fresh_batch(manifest, 0)
    batch.run(until=300)
    from khepera_emo.runs import checkpoint

    checkpoint.save(batch, experiment_lib.checkpoint_path(run, 0))
    resumed = run_experiment(config, stopped, resume=True)
    pd.testing.assert_frame_equal(
        pd.read_csv(resumed / "periods.csv"), pd.read_csv(whole / "periods.csv"), check_exact=True
    )


def test_every_door_takes_a_world(test_world, tmp_path):
    runner = CliRunner()
    out = tmp_path / "trial"
    args = ["trial", "--steps", "200", "--period", "100", "--world", test_world, "--out", str(out)]
    assert runner.invoke(app, args).exit_code == 0
    assert json.loads((out / "manifest.json").read_text())["settings"]["world"] == test_world
    assert directory_setup(out).world.c_motor == 2e-4
    from khepera_emo.analysis.worlds_compared import run_world

    assert run_world(out) == test_world  # a trial's world, read from its settings as an experiment's from its config
    doors = (
        ["experiment"],
        ["trial"],
        ["budget", "--out", str(tmp_path / "b")],
        ["record"],
        ["baseline", "--algo=dqn"],
    )
    for command in doors:
        bad = runner.invoke(app, [*command, "--world", "nope"])
        assert bad.exit_code == 2 and "--world='nope': expected one of default" in bad.output, command
    budget = tmp_path / "budget"
    args = ["budget", "--oracle-robots", "1", "--random-robots", "1", "--steps", "200", "--period", "100"]
    assert runner.invoke(app, [*args, "--world", test_world, "--out", str(budget)]).exit_code == 0
    recorded = json.loads((budget / "budget.json").read_text())
    assert recorded["named_world"] == test_world and recorded["world"]["c_motor"] == 2e-4
    assert recorded["configs"]["behaviour"]["wall_speed"] == 0.5  # the triggers ran in the world's behaviours
    inspect = runner.invoke(app, ["inspect", "oracle", "--world", "nope", "--out", str(tmp_path / "i")])
    assert inspect.exit_code == 2 and "--world='nope'" in inspect.output
    env = make_env(seed=1, world=test_world)
    assert env.task.core.config.c_motor == 2e-4
    env.close()


@pytest.mark.slow  # ≈ 40 s: two baselines, each training in a spawned worker
def test_a_baseline_runs_in_a_named_world(test_world, tmp_path):
    from khepera_emo.gym.baseline import BaselineSettings, run_baseline

    tiny = {"workers": 1, "command": "khepera-emo baseline (test)"}
    named = run_baseline(
        BaselineSettings("dqn", 300, 2, trials=1, period=100, world=test_world), tmp_path / "named", **tiny
    )
    manifest = json.loads((named / "manifest.json").read_text())
    assert manifest["settings"]["world"] == test_world and manifest["resolved"]["world"]["c_motor"] == 2e-4
    assert directory_setup(named).behaviour.wall_speed == 0.5
    default = run_baseline(BaselineSettings("dqn", 300, 2, trials=1, period=100), tmp_path / "default", **tiny)
    assert json.loads((default / "manifest.json").read_text())["settings"]["world"] == "default"
    # The trial ran in the world's configs (the spawned worker reads the manifest's), not today's defaults.
    assert (named / "periods.csv").read_bytes() != (default / "periods.csv").read_bytes()


def test_the_gymnasium_doors_take_a_world(test_world):
    import gymnasium

    from khepera_emo.gym.vector import SurvivalVectorEnv

    coordinate = gymnasium.make("khepera_emo.gym:khepera-emo/Coordinate-v0", world=test_world)
    inner = coordinate.unwrapped
    assert inner.world.core.config.c_motor == 2e-4
    assert inner.behaviour_config.wall_speed == 0.5 and inner.emotions.config.hunger_shape == "power"
    coordinate.close()
    survival = gymnasium.make("khepera_emo.gym:khepera-emo/Survival-v0", world=test_world)
    survival.reset(seed=1)
    assert survival.unwrapped._env.task.core.config.c_motor == 2e-4
    survival.close()
    vector = SurvivalVectorEnv(2, world=test_world, window_steps=60)
    assert vector.world.core.config.c_motor == 2e-4 and vector.world.core.config.window_steps == 60
    with pytest.raises(ValueError, match="world='nope'"):
        SurvivalVectorEnv(1, world="nope")


def test_a_sweep_takes_a_world_for_all_settings_and_per_setting(test_world, tmp_path):
    from khepera_emo.runs import sweep

    text = f"""
[experiment]
preset = "tiny"
controllers = ["emotional"]
trials = 1
steps = 200
period = 100
[base]
"controller.temperature" = 0.2
[[setting]]
name = "fitted"
world = "{test_world}"
"""
    parsed = sweep.parse_sweep(text)
    configs = [sweep.setting_config(parsed, s) for s in parsed.settings]
    assert [c.world for c in configs] == ["default", test_world]
    assert all(dict(c.overrides)["controller.temperature"] == 0.2 for c in configs)  # the base is under each world
    with pytest.raises(ValueError, match=r"setting\[0\].world: world='nope': expected one of default"):
        sweep.parse_sweep(text.replace(f'world = "{test_world}"', 'world = "nope"'))
    # A world for every setting, in [experiment], and a setting back in the default world.
    everywhere = text.replace("period = 100", f'period = 100\nworld = "{test_world}"')
    fitted_line = f'"fitted"\nworld = "{test_world}"'
    everywhere = sweep.parse_sweep(everywhere.replace(fitted_line, '"fitted"\nworld = "default"'))
    assert [sweep.setting_config(everywhere, s).world for s in everywhere.settings] == [test_world, "default"]
    out = sweep.run_sweep(parsed, tmp_path / "sweep", workers=1)
    manifest = json.loads((out / "sweep.json").read_text())
    assert [entry["world"] for entry in manifest["settings"]] == ["default", test_world]
    fitted = out / manifest["settings"][1]["dir"]
    assert json.loads((fitted / "manifest.json").read_text())["config"]["world"] == test_world
    assert directory_setup(fitted).world.c_motor == 2e-4
    reread, _ = sweep.read_sweep_dir(out)  # as a resume reads it
    assert [sweep.setting_config(reread, s).world for s in reread.settings] == ["default", test_world]


def test_every_fitted_world_holds_the_values_of_the_fit_it_names():
    # worlds.py holds a fitted world's values by hand, so that a run needs neither Optuna nor the study to read them;
    # they must be those of the fit and candidate that FITTED_FROM names (results/world-fit/fit is committed).
    from khepera_emo.runs import fit

    root = pathlib.Path(__file__).resolve().parents[1]
    assert set(worlds.FITTED_FROM) == set(worlds.FITTED_ROWS)
    for world, (directory, candidate) in worlds.FITTED_FROM.items():
        assert worlds.WORLDS[world] == fit.fitted_world(root / directory, candidate=candidate), world
