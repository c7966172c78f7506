"""Sweeps (issue 13): the file format and its errors, a tiny sweep end to end with its report, resume after a kill."""

from __future__ import annotations

import datetime
import json
import pathlib

import pandas as pd
import pytest
from processes import kill_when_written
from typer.testing import CliRunner

from khepera_emo.cli import app
from khepera_emo.config import TABLE2_DEPENDENCIES
from khepera_emo.runs import sweep as sweep_lib

TINY_SWEEP = pathlib.Path(__file__).parent / "data" / "tiny-sweep.toml"


@pytest.fixture(scope="module")
def tiny_sweep(tmp_path_factory) -> pathlib.Path:
    out = tmp_path_factory.mktemp("sweeps") / "tiny"
    result = CliRunner().invoke(app, ["sweep", str(TINY_SWEEP), "--out", str(out)])
    assert result.exit_code == 0, result.output
    return out


def test_a_tiny_sweep_runs_every_setting_and_reports(tiny_sweep):
    manifest = json.loads((tiny_sweep / "sweep.json").read_text())
    assert manifest["state"] == "finished" and [s["name"] for s in manifest["settings"]] == [
        "baseline",
        "controller.fixed_interval=10",
    ]
    assert manifest["command"].startswith("khepera-emo sweep ")
    # One worker runs the settings' batches one after another: each setting is charged its own time, not the pool's.
    walls = [
        json.loads((tiny_sweep / s["dir"] / "manifest.json").read_text())["wall_seconds"] for s in manifest["settings"]
    ]
    started = datetime.datetime.strptime(manifest["started"], "%Y-%m-%dT%H:%M:%S%z")
    finished = datetime.datetime.strptime(manifest["finished"], "%Y-%m-%dT%H:%M:%S%z")
    assert all(wall > 0 for wall in walls) and sum(walls) <= (finished - started).total_seconds() + 2
    baseline, varied = (pd.read_csv(tiny_sweep / s["dir"] / "periods.csv") for s in manifest["settings"])
    interval = "nonemotional-triggering"
    assert baseline[baseline.controller == interval].events_pct.mean() == pytest.approx(100 / 35, abs=0.2)
    assert varied[varied.controller == interval].events_pct.mean() == pytest.approx(10.0, abs=0.2)
    # The other controllers do not trigger by interval: their trials are the baseline's, bit for bit.
    others = baseline.controller != interval
    pd.testing.assert_frame_equal(baseline[others].reset_index(drop=True), varied[others].reset_index(drop=True))
    result = CliRunner().invoke(app, ["report", str(tiny_sweep)])
    assert result.exit_code == 0, result.output
    table = pd.read_csv(tiny_sweep / "sweep.csv")
    assert list(table.setting) == ["baseline", "controller.fixed_interval=10"]
    assert {"event_p", "collisions_p", "learn_p", "event_ratio", "y_bar", "three_lamps_over"} <= set(table)
    assert table.event_ratio.iloc[1] > 2 * table.event_ratio.iloc[0]  # 35 → 10 steps: 3.5× more interval triggers
    assert (tiny_sweep / "sweep.png").stat().st_size > 10_000
    assert "| controller.fixed_interval=10 | 6 |" in (tiny_sweep / "sweep.md").read_text()


def test_a_finished_sweep_is_not_run_again(tiny_sweep):
    result = CliRunner().invoke(app, ["sweep", "--resume", str(tiny_sweep)])
    assert result.exit_code == 2 and "is finished" in result.output


def _parse(text: str) -> sweep_lib.Sweep:
    return sweep_lib.parse_sweep(text)


def test_settings_one_at_a_time_and_as_a_grid():
    one = _parse('[vary]\n"controller.temperature" = [0.05, 0.2]\n"world.window_steps" = [30]\n')
    assert [s.name for s in one.settings] == [
        "baseline",
        "controller.temperature=0.05",
        "controller.temperature=0.2",
        "world.window_steps=30",
    ]
    assert one.settings[3].overrides == (("world.window_steps", 30),)
    grid = _parse('[base]\n"world.c_motor" = 2e-4\n[vary]\nmode = "grid"\ntemperature = [0.05, 0.2]\n"world.K" = [1]\n'
                  .replace('"world.K"', '"world.windows_per_lamp"'))  # fmt: skip
    assert len(grid.settings) == 3
    assert dict(grid.settings[2].overrides) == {
        "world.c_motor": 2e-4,
        "controller.temperature": 0.2,
        "world.windows_per_lamp": 1,
    }


def test_an_element_of_a_tuple_field_flips_one_table2_sign():
    flipped = _parse('[vary]\n"emotion.dependencies[0][1]" = [0.3]\n').settings[1]
    (key, value), = flipped.overrides  # fmt: skip
    assert key == "emotion.dependencies"
    expected = [list(row) for row in TABLE2_DEPENDENCIES]
    expected[0][1] = 0.3
    assert [list(row) for row in value] == expected


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[grid]\n", "grid: unknown table: expected among base, budget, experiment, margins, setting, vary"),
        ("[experiment]\ntrails = 3\n", "experiment.trails: unknown field: expected among preset, checkpoint_periods"),
        ("[experiment]\ntrials = 'six'\n", "trials='six': expected an integer >= 1"),
        (
            "[experiment]\npreset = 'huge'\n",
            "preset='huge'.*expected one of paper, quick, quick-all, claims, smoke, tiny",
        ),
        ('[vary]\n"controller.temprature" = [0.1]\n', "controller.temprature.*expected one of"),
        ('[vary]\n"controller.temperature" = ["hot"]\n', "temperature='hot': expected"),
        ('[vary]\n"controller.temperature" = 0.1\n', "vary.controller.temperature: 0.1: expected a non-empty list"),
        ('[vary]\nmode = "random"\n', "vary.mode='random': expected 'one-at-a-time' or 'grid'"),
        ('[vary]\n"emotion.dependencies[9][0]" = [1.0]\n', "index 9 is outside emotion.dependencies"),
        ("[margins]\nenergy = 'some'\n", "margins.energy: 'some': expected a non-negative float"),
        ("[margins]\nenergie = 0.1\n", "margins.energie: unknown field: expected among energy"),
        ("[budget]\nrobots = 2.5\n", "budget.robots: 2.5: expected a >= 1 int"),
        ('[[setting]]\nname = "baseline"\n', "two settings share this name"),
        ('[[setting]]\nname = "x"\nsett = {}\n', r"setting\[0\].sett: unknown field: expected name, set"),
        ("[experiment\n", "not valid TOML"),
    ],
)
def test_bad_sweep_files_name_the_problem(text, message):
    with pytest.raises(ValueError, match=message):
        _parse(text)


def test_the_sweep_command_says_what_is_wrong(tmp_path):
    runner = CliRunner()
    result = runner.invoke(app, ["sweep", str(tmp_path / "none.toml"), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2 and "none.toml' does not exist" in result.output
    result = runner.invoke(app, ["sweep"])
    assert result.exit_code == 2 and "expected a sweep file, or --resume DIR" in result.output
    (tmp_path / "bad.toml").write_text("[experiment]\nsteps = 0\n")
    result = runner.invoke(app, ["sweep", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2 and "steps=0: expected an integer >= 1" in result.output
    result = runner.invoke(app, ["sweep", "--resume", str(tmp_path)])
    assert result.exit_code == 2 and "no sweep there" in result.output


@pytest.mark.slow
def test_a_killed_sweep_resumes_to_the_same_numbers(tmp_path):
    longer = TINY_SWEEP.read_text().replace("steps = 600", "steps = 3000")
    (tmp_path / "sweep.toml").write_text(longer)
    killed = tmp_path / "killed"
    arguments = ["sweep", str(tmp_path / "sweep.toml"), "--out", str(killed)]
    kill_when_written(arguments, killed, "packs/*.npz")  # a pack of the settings' batches has checkpointed
    assert json.loads((killed / "sweep.json").read_text())["state"] == "running"
    result = CliRunner().invoke(app, ["sweep", "--resume", str(killed)])
    assert result.exit_code == 0, result.output
    whole = tmp_path / "whole"
    result = CliRunner().invoke(app, ["sweep", str(tmp_path / "sweep.toml"), "--out", str(whole)])
    assert result.exit_code == 0, result.output
    for setting in json.loads((whole / "sweep.json").read_text())["settings"]:
        periods = (directory / setting["dir"] / "periods.csv" for directory in (killed, whole))
        assert next(periods).read_bytes() == next(periods).read_bytes(), setting["name"]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('[vary]\n"emotion.dependencie[0]" = [1.0]\n', "emotion.dependencie.*expected one of"),
        ('[vary]\n"emotoin.bias[0]" = [1.0]\n', "emotoin.bias.*expected a key starting with one of"),
        ("vary = 3\n", "vary: 3: expected a table"),
        ("experiment = 3\n", "experiment: 3: expected a table"),
        ("setting = [1]\n", r"setting: \[1\]: expected an array of tables"),
        ('[[setting]]\nname = "x"\nset = 3\n', r"setting\[0\].set: 3: expected a table of overrides"),
        ("[margins]\nenergy = nan\n", "margins.energy: nan: expected a non-negative float"),
        ("[budget]\nrobots = 0\n", "budget.robots: 0: expected a >= 1 int"),
    ],
)
def test_misspelt_element_keys_and_bad_tables_are_named(text, message):
    with pytest.raises(ValueError, match=message):
        _parse(text)


def test_short_keys_are_recorded_in_full():
    setting = _parse("[vary]\ntemperature = [0.2]\n").settings[1]
    assert (setting.name, setting.key) == ("controller.temperature=0.2", "controller.temperature")


class _AbortError(Exception):
    pass


def _abort(out):
    raise _AbortError


def test_a_sweep_killed_while_setting_up_resumes_and_reports_partially(tiny_sweep, tmp_path):
    from khepera_emo.analysis.sweep_report import write_sweep_report

    out = tmp_path / "sweep"
    with pytest.raises(_AbortError):
        sweep_lib.run_sweep(sweep_lib.load_sweep(TINY_SWEEP), out, on_start=_abort)
    second = out / json.loads((out / "sweep.json").read_text())["settings"][1]["dir"]
    (second / "manifest.json").unlink()  # killed after making its directories, before writing its manifest
    assert "| baseline | not started |" in write_sweep_report(out)  # a report before any period closes
    sweep_lib.run_sweep(None, out, resume=True)
    for setting in json.loads((out / "sweep.json").read_text())["settings"]:
        periods = (directory / setting["dir"] / "periods.csv" for directory in (out, tiny_sweep))
        assert next(periods).read_bytes() == next(periods).read_bytes(), setting["name"]


MIXED_SWEEP = """
[experiment]
preset = "tiny"
controllers = ["emotional", "random"]
trials = 2
steps = 600
period = 100
workers = 1

[vary]
"world.c_motor" = [4e-4]
"emotion.c_h" = [0.5]
"behaviour.light_threshold" = [0.12]
"""


def test_a_sweep_packs_its_settings_into_one_batch_and_each_holds_what_it_holds_alone(tmp_path):
    """Settings that differ in world, emotion and behaviour values share one pack (issue 50); each setting's periods
    and networks are byte for byte those of the same experiment run by itself."""
    from khepera_emo.runs import experiment as experiment_lib

    sweep = sweep_lib.parse_sweep(MIXED_SWEEP)
    out = sweep_lib.run_sweep(sweep, tmp_path / "sweep")
    manifest = json.loads((out / "sweep.json").read_text())
    assert len(manifest["packs"]) == 1 and len(manifest["packs"][0]) == 4  # the four settings' batches, one pack
    assert not (out / "packs").exists()  # the packs' checkpoints are gone once the sweep is finished
    for setting, entry in zip(sweep.settings, manifest["settings"], strict=True):
        alone = experiment_lib.run_experiment(sweep_lib.setting_config(sweep, setting), tmp_path / entry["dir"])
        for name in ("periods.csv", "networks.npz"):
            packed = (out / entry["dir"] / name).read_bytes()
            assert packed == (alone / name).read_bytes(), f"{setting.name}: {name}"


def test_a_sweep_started_before_packs_resumes_with_its_settings_batches_apart(tiny_sweep, tmp_path):
    """A sweep.json without "packing" (a sweep started before packs) runs each setting's batches apart, as it began,
    to the same numbers."""
    out = tmp_path / "sweep"
    with pytest.raises(_AbortError):
        sweep_lib.run_sweep(sweep_lib.load_sweep(TINY_SWEEP), out, on_start=_abort)
    manifest = json.loads((out / "sweep.json").read_text())
    del manifest["packing"]
    (out / "sweep.json").write_text(json.dumps(manifest))
    sweep_lib.run_sweep(None, out, resume=True)
    manifest = json.loads((out / "sweep.json").read_text())
    assert "packs" not in manifest and manifest["state"] == "finished"
    for setting in manifest["settings"]:
        periods = (directory / setting["dir"] / "periods.csv" for directory in (out, tiny_sweep))
        assert next(periods).read_bytes() == next(periods).read_bytes(), setting["name"]


def test_packs_join_only_batches_that_may_share_one_and_fill_every_worker(tmp_path):
    """A sweep's packs (`packs.plan_packs`): settings of another controller config or `config.BATCH_FIELDS` value
    get packs of their own; the others share packs, at least one per worker, none over max_batch robots."""
    from khepera_emo.runs import packs

    text = MIXED_SWEEP.replace("workers = 1", "workers = 2") + (
        '"controller.temperature" = [0.2]\n"world.empty_battery" = ["stay"]\n'
    )
    sweep = sweep_lib.parse_sweep(text)
    out = tmp_path / "sweep"
    with pytest.raises(_AbortError):
        sweep_lib.run_sweep(sweep, out, on_start=_abort)
    directories = sweep_lib.setting_dirs(sweep)
    names = {directory: setting.name for directory, setting in zip(directories, sweep.settings, strict=True)}
    planned = packs.plan_packs(out, directories, workers=2, max_batch=75)
    settings_of = [sorted({names[directory] for directory, _ in pack}) for pack in planned]
    alike = ["baseline", "behaviour.light_threshold=0.12", "emotion.c_h=0.5", "world.c_motor=0.0004"]
    # Each setting's 4 robots are 2 batches (workers = 2); the four alike settings' 8 batches fill 2 packs of 8 robots.
    assert sorted(map(tuple, settings_of)) == sorted(
        [tuple(alike), tuple(alike), ("controller.temperature=0.2",), ("controller.temperature=0.2",)]
        + [('world.empty_battery="stay"',)] * 2
    )
    assert all(packs.pack_robots(out, pack) <= 8 for pack in planned)
    small = packs.plan_packs(out, directories, workers=1, max_batch=4)  # max_batch splits the alike settings' robots
    assert all(packs.pack_robots(out, pack) <= 4 for pack in small)


def test_the_report_of_an_unfinished_packed_sweep_reads_its_packs_checkpoints(tmp_path):
    """A packed sweep's settings close their periods in the sweep's packs: a report before the packs end reads their
    checkpoints, as it reads an unpacked setting's own."""
    from khepera_emo.analysis.sweep_report import sweep_table
    from khepera_emo.runs import checkpoint, packs

    sweep = sweep_lib.parse_sweep(MIXED_SWEEP)
    out = tmp_path / "sweep"
    with pytest.raises(_AbortError):
        sweep_lib.run_sweep(sweep, out, on_start=_abort)
    manifest = json.loads((out / "sweep.json").read_text())
    sweep_lib._pack_jobs(out, manifest, 1, sweep.experiment.max_batch)  # plans and records the packs
    (planned,) = packs.recorded_packs(out)
    batch, _ = packs.load_pack(out, planned, 0)
    batch.run(until=300)
    packs.pack_path(out, 0).parent.mkdir()
    checkpoint.save(batch, packs.pack_path(out, 0))
    table = sweep_table(out)
    assert list(table.state) == ["running"] * 4 and list(table.periods) == [3] * 4, table[["setting", "periods"]]
