"""A newcomer's first hour (issue 38): each friction that was behaviour, with a test that fails without its mend.

The documents' frictions (a file they name that the repository lacks, helps cut at 80 columns or without their
defaults' values) are tested in test_docs.py beside the other checks of the documents.
"""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

import conftest_media
import pytest
from typer.testing import CliRunner

from khepera_emo.cli import app
from khepera_emo.runs.periods import check_period, default_period

ROOT = pathlib.Path(__file__).resolve().parents[1]
trained_run = conftest_media.trained_run  # a small trained run, shared with the other tests (tests/conftest_media.py)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["experiment", "--steps", "-5"], "--steps=-5: expected a positive multiple of 100"),
        (["experiment", "--trials", "0"], "--trials=0: expected an integer >= 1"),
        (["experiment", "--max-batch", "0"], "--max-batch=0: expected an integer >= 1"),
        (["experiment", "--seed", "-1"], "--seed=-1: expected a non-negative integer"),
        (["experiment", "--workers", "-1"], "--workers=-1: expected an integer >= 0"),
        (["experiment", "--controllers", "nope"], "--controllers=['nope']: expected names among emotional"),
        (["experiment", "--set", "world.c_idle=-1"], "--set world.c_idle=-1: expected a finite number >= 0"),
        (["experiment", "--set", "controller.replay=-2"], "--set controller.replay=-2: expected an integer >= 0"),
        (["experiment", "--learner", "nope"], "--learner='nope': expected one of"),
        (["trial", "--steps", "10"], "--steps=10: expected a positive multiple of 100"),
        (["trial", "--steps", "1000", "--period", "300"], "--period=300: expected a multiple of 100"),
        (["inspect", "oracle", "--epsilon", "3"], "--epsilon=3.0: expected a share in [0, 1]"),
    ],
)
def test_each_error_names_the_option_as_the_user_typed_it(args, message, tmp_path):
    result = CliRunner().invoke(app, [*args, "--out", str(tmp_path / "out")])
    assert result.exit_code == 2 and message in result.output, result.output


def test_a_library_error_names_its_fields_as_the_options_the_user_typed():
    """`cli_errors.as_typed`: a leading `field=` among the command's fields is written `--field=`; with `listed`, so
    is a leading list of fields (`set, learner: …`); any other message is left as it is."""
    from khepera_emo.cli_errors import as_typed

    assert (
        as_typed(ValueError("max_batch=0: expected an integer >= 1"), ("max_batch",))
        == "--max-batch=0: expected an integer >= 1"
    )
    assert as_typed(ValueError("seed=-1: bad"), ("steps",)) == "seed=-1: bad"
    listed = ValueError("set, learner: a run directory's own configs are used")
    assert as_typed(listed, ("set", "learner")) == str(listed)  # not without `listed`
    assert (
        as_typed(listed, ("set", "learner"), listed=True) == "--set, --learner: a run directory's own configs are used"
    )
    assert as_typed(listed, ("set",), listed=True) == str(listed)  # every name listed must be one of the fields
    assert as_typed(ValueError("'runs/x': no fit there"), ("set",), listed=True) == "'runs/x': no fit there"


@pytest.mark.parametrize(
    ("steps", "period"),
    [(1_000_000, 20_000), (300_000, 5_000), (3_000_000, 50_000), (150_000, 2_500), (200_000, 4_000), (1_000, 100)],
)
def test_a_period_of_its_own_divides_any_round_number_of_steps(steps, period):
    # `experiment --steps 1000000` alone picked 16,600 (a 60th, rounded down), which does not divide the steps.
    assert default_period(steps) == period
    check_period(default_period(steps), steps)


def test_experiment_with_steps_alone_runs_and_trial_picks_its_own_period(tmp_path):
    runner = CliRunner()
    run = runner.invoke(app, ["experiment", "--preset", "tiny", "--steps", "1000", "--out", str(tmp_path / "e")])
    assert run.exit_code == 0, run.output
    config = json.loads((tmp_path / "e" / "manifest.json").read_text())["config"]
    assert (config["steps"], config["period"]) == (1_000, 100)
    trial = runner.invoke(app, ["trial", "--steps", "1200", "--out", str(tmp_path / "t")])
    assert trial.exit_code == 0, trial.output
    assert "12 periods of 100" in trial.output


def test_inspect_says_where_it_wrote(tmp_path):
    out = tmp_path / "inspect"
    args = ["inspect", "oracle", "--robots", "1", "--steps", "300", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert f"written: {out}/inspect.md" in result.output


def test_inspect_reports_its_progress():
    from khepera_emo.analysis.inspection import inspect_run

    done: list[int] = []
    inspect_run("random", robots=1, steps=2_500, progress=done.append)
    assert done == [1_000, 1_000, 500]


def test_named_triggers_hold_names_not_codes():
    from khepera_emo.analysis.inspection import inspect_run

    triggers = inspect_run("oracle", robots=2, steps=600, seed=77).named_triggers
    assert set(triggers.situation) <= {"smell", "hungry_light", "hungry_dark", "fed"}
    assert set(triggers.behaviour) <= {"avoid_obstacles", "seek_light", "wall_following"}
    assert set(triggers.cause) <= {"dominant", "intensity", "limit", "interval", "start", "forced"}


def test_a_notebook_run_as_a_script_prints_its_tables_as_text(trained_run, tmp_path):
    env = {"KHEPERA_RUN": str(trained_run), "KHEPERA_FIGURES": str(tmp_path), "MUJOCO_GL": "disable"}
    script = [sys.executable, "notebooks/learning_curves.py"]
    shown = subprocess.run(script, capture_output=True, text=True, env=env, cwd=ROOT, timeout=300)
    assert shown.returncode == 0, shown.stderr
    assert "IPython.core.display" not in shown.stdout
    assert "| controller |" in shown.stdout  # Table 4, as Markdown text
