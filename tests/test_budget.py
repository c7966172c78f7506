"""The food budget's files (`runs/budget.py`): every committed budget.md says what its budget.json measured, SPEC §2's
two margins included, and the fitted world passes both."""

from __future__ import annotations

import json
import pathlib
import re

import pytest
from typer.testing import CliRunner

from khepera_emo.cli import app
from khepera_emo.config import WorldConfig
from khepera_emo.runs import budget
from khepera_emo.worlds import WORLDS

ROOT = pathlib.Path(__file__).resolve().parent.parent
COMMITTED = sorted(path.parent for path in (ROOT / "results").rglob("budget.json"))


def _oracle(y: float, u: float) -> budget.Budget:
    return budget.Budget(1, 100, 0.7, 0.0, 10, y, u, 0.0, {}, {})


def test_the_margins_are_spec_2s_two_conditions():
    world = WorldConfig()
    k, r = world.windows_per_lamp, world.recovery_steps
    # At the ȳ where K lamps' windows just feed a robot standing by one (K ȳ = c_idle R), one lamp is not short.
    one, _ = budget.lamp_margins(_oracle(world.c_idle * r / k, 0.0), world)
    assert one == pytest.approx(0.0, abs=1e-12)
    # Three lamps feed a moving robot exactly when 3 K ȳ = (c_idle + c_motor ū) R.
    u = 0.5
    y = (world.c_idle + world.c_motor * u) * r / (3 * k)
    assert budget.lamp_margins(_oracle(y, u), world)[1] == pytest.approx(0.0, abs=1e-12)
    assert budget.lamp_margins(_oracle(y / 2, u), world)[0] > 0 > budget.lamp_margins(_oracle(y / 2, u), world)[1]


@pytest.mark.parametrize("directory", COMMITTED, ids=[str(d.relative_to(ROOT)) for d in COMMITTED])
def test_every_committed_budget_md_says_what_its_budget_json_measured(directory):
    data = json.loads((directory / "budget.json").read_text())
    text = (directory / "budget.md").read_text()
    assert text == budget.budget_markdown(data), f"stale: khepera-emo budget --out {directory} --report"
    assert "SPEC §2's two margins" in text


def test_the_fitted_world_passes_both_margins():
    directory = ROOT / "results" / "world-fit" / "budget-paper-fit"
    data = json.loads((directory / "budget.json").read_text())
    assert data["named_world"] == "paper-fit"
    recorded = data["world"]
    for key, value in WORLDS["paper-fit"].items():
        section, field = key.split(".")
        if section == "world":
            assert recorded[field] == value, key
    oracle = budget.Budget(**data["budgets"]["oracle"])
    one, three = budget.lamp_margins(oracle, WorldConfig(**recorded))
    assert one > 0 and three > 0
    assert "both HOLD" in (directory / "budget.md").read_text()


def test_report_rewrites_budget_md_from_budget_json(tmp_path):
    source = ROOT / "results" / "world-fit" / "budget-paper-fit"
    (tmp_path / "budget.json").write_text((source / "budget.json").read_text())
    result = CliRunner().invoke(app, ["budget", "--out", str(tmp_path), "--report"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "budget.md").read_text() == (source / "budget.md").read_text()
    missing = CliRunner().invoke(app, ["budget", "--out", str(tmp_path / "none"), "--report"])
    assert missing.exit_code != 0 and "no budget.json" in missing.output


def test_a_budget_changes_world_fields_only():
    assert budget.check_overrides([("world.c_motor", 1e-4)]) == (("world.c_motor", 1e-4),)
    # A generator (the command line's parsed --set values) keeps its values through the check.
    assert budget.check_overrides(pair for pair in [("world.c_motor", 1e-4)]) == (("world.c_motor", 1e-4),)
    with pytest.raises(ValueError, match=r"set=\['emotion.hunger_exponent'\]: expected world.<field> keys only"):
        budget.check_overrides([("world.c_motor", 1e-4), ("emotion.hunger_exponent", 2.0)])
    result = CliRunner().invoke(app, ["budget", "--out", "unused", "--set", "controller.event_tolerance=0.1"])
    assert (
        result.exit_code == 2 and "--set=['controller.event_tolerance']: expected world.<field> keys" in result.output
    )


def test_the_command_lines_set_reaches_the_budgets_world(tmp_path):
    """--set world.* changes the world the budget runs in, and its record says so."""
    arguments = ["budget", "--oracle-robots", "1", "--random-robots", "0", "--steps", "1000", "--period", "500"]
    result = CliRunner().invoke(app, [*arguments, "--set", "world.window_steps=30", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    record = json.loads((tmp_path / "budget.json").read_text())
    assert record["world"]["window_steps"] == 30 and record["configs"]["world"]["window_steps"] == 30


def test_a_budgets_emotion_is_the_emotion_statistic_of_a_trial_of_the_same_robots():
    """Random at the triggers in a budget is the `random` controller of a trial with the same seed: its mean R_e is
    the trial's emotion statistic, period by period."""
    from khepera_emo.run_setup import Setup
    from khepera_emo.runs.trial import run_batch

    setup = Setup.resolve()
    budgets = budget.run_at_triggers(
        0,
        2,
        2000,
        seed=4,
        period=1000,
        setup=setup,
    )
    periods = run_batch(
        ["random", "random"],
        2000,
        1000,
        seed=4,
        setup=setup,
    ).periods
    by_period = periods.groupby("period").emotion.mean().to_numpy()
    assert budgets["random"].emotion_by_period == pytest.approx(tuple(by_period), rel=1e-9)
    assert budgets["random"].emotion == pytest.approx(by_period.mean(), rel=1e-9)
    assert budgets["random"].energy_by_period == pytest.approx(tuple(periods.groupby("period").energy.mean()))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"oracle_robots": -1}, "oracle_robots=-1: expected an integer >= 0"),
        ({"steps": 0}, "steps=0: expected an integer >= 1"),
        ({"steps": 1000, "period": 300}, "period=300: expected a positive divisor of steps=1000"),
        ({"world": "mars"}, "world='mars'"),
        ({"overrides": [("emotion.bias", 0.0)]}, "expected world.<field> keys only"),
    ],
)
def test_a_budgets_bad_settings_are_named_before_it_runs(kwargs, message, tmp_path):
    with pytest.raises(ValueError, match=re.escape(message)):
        setup_keys = {key: kwargs.pop(key) for key in ("overrides", "learner", "world") if key in kwargs}
        budget.measure_budget(tmp_path / "out", budget.BudgetRun(**kwargs), budget.budget_setup(**setup_keys))
    assert not (tmp_path / "out").exists()
