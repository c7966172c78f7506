"""The commands are thin: what `demo` and `trial` do is library code (scripted.demo_rollout, trial.run_trials),
tested here without the command line; the commands turn its errors into one line and exit code 2."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from khepera_emo.cli import app
from khepera_emo.runs.trial import run_trials
from khepera_emo.scripted import demo_rollout


def test_the_demo_rollout_is_a_forager_through_the_composer_door():
    rollout = demo_rollout(steps=400, seed=0)
    assert len(rollout.energy) == 400 and np.all((rollout.energy >= 0) & (rollout.energy <= 1))
    assert rollout.energy[-1] < 1.0 and rollout.alive  # it spends, and 400 steps cannot empty the battery
    assert rollout.lamps_lit.shape == (3,) and rollout.control_dt == pytest.approx(0.05)
    shown = CliRunner().invoke(app, ["demo", "--steps", "200"])
    assert shown.exit_code == 0 and "scripted forager, 200 steps of 50 ms" in shown.output


@pytest.mark.parametrize(("steps", "seed", "message"), [(0, 0, "--steps=0"), (10, -1, "--seed=-1")])
def test_the_demo_names_bad_input(steps, seed, message):
    with pytest.raises(ValueError, match=message):
        demo_rollout(steps, seed)
    shown = CliRunner().invoke(app, ["demo", "--steps", str(steps), "--seed", str(seed)])
    assert shown.exit_code == 2 and message in shown.output


def test_run_trials_writes_a_trial_directory_whole(tmp_path):
    result = run_trials(["emotional", "random"], steps=400, trials=2, period=200, seed=3, out=tmp_path / "run")
    assert sorted(result.periods.controller.unique()) == ["emotional", "random"] and len(result.periods) == 8
    manifest = json.loads((tmp_path / "run" / "manifest.json").read_text())
    assert manifest["kind"] == "trial" and manifest["settings"]["trials"] == 2


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"controllers": ["bogus"]}, "unknown controller 'bogus'"),
        ({"steps": 0}, "--steps=0"),
        ({"trials": 0}, "--trials=0"),
        ({"period": 150}, "--period=150"),
        ({"seed": -1}, "--seed=-1"),
    ],
)
def test_run_trials_checks_before_it_writes(tmp_path, kwargs, message):
    arguments = {"controllers": ["emotional"], "steps": 1000, "trials": 1, "period": 100, "seed": 1} | kwargs
    with pytest.raises(ValueError, match=message):
        run_trials(**arguments, out=tmp_path / "run")
    assert not (tmp_path / "run").exists()
