"""The two named learners (`config.LEARNERS`), the random coordinator at the interval, and "learns its objective".

The study's learner ("linear-replay") is the default everywhere; the paper's as printed ("paper-literal") is one flag
away, and a run made before learners had names reads as the paper-literal learner.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from khepera_emo.analysis import claims, ledger
from khepera_emo.cli import app
from khepera_emo.compared_controllers import CONTROLLERS, PAPER_CONTROLLERS, RANDOM_CONTROLLERS, random_baseline
from khepera_emo.config import (
    DEFAULT_LEARNER,
    LITERAL_LEARNER,
    ControllerConfig,
    learner_config,
)
from khepera_emo.run_setup import Setup
from khepera_emo.runs import sweep
from khepera_emo.runs.experiment_config import PRESETS, ExperimentConfig, config_from_manifest
from khepera_emo.runs.overrides import directory_setup, recorded_setup, resolved_configs

DATA = pathlib.Path(__file__).parent / "data"


def test_the_default_controller_config_is_the_default_learner():
    assert DEFAULT_LEARNER == "linear-replay"
    assert ControllerConfig() == learner_config(DEFAULT_LEARNER)
    literal = learner_config(LITERAL_LEARNER)
    differing = {
        f.name
        for f in dataclasses.fields(ControllerConfig)
        if getattr(literal, f.name) != getattr(ControllerConfig(), f.name)
    }
    assert differing == {"output_unit", "replay", "min_record", "keep_memory"}
    assert (literal.output_unit, literal.replay, literal.min_record, literal.keep_memory) == ("tanh", 0, 1, False)


def test_a_set_changes_one_field_on_top_of_the_learner():
    configs = Setup.resolve([("controller.replay", 2)], LITERAL_LEARNER).controller
    assert configs == learner_config(LITERAL_LEARNER, replay=2)
    assert configs.output_unit == "tanh"


def test_an_unknown_learner_is_named():
    with pytest.raises(ValueError, match=r"learner='bogus': expected one of paper-literal, linear-replay"):
        ExperimentConfig(learner="bogus")
    with pytest.raises(ValueError, match="learner="):
        learner_config("bogus")


@pytest.mark.parametrize("reference", sorted(DATA.glob("smoke-run*")), ids=lambda p: p.name)
def test_each_smoke_reference_reads_as_the_literal_learner(reference):
    manifest = json.loads((reference / "manifest.json").read_text())
    # The older references predate named learners; a newer one (smoke-run-amd-avx512) names the literal learner.
    assert manifest["config"].get("learner", LITERAL_LEARNER) == LITERAL_LEARNER
    config = config_from_manifest(manifest)
    # `--preset smoke --learner paper-literal` is the reference's experiment, so it reruns the reference's trajectories
    # (tests/test_reference_run.py recomputes it byte for byte).
    assert config == dataclasses.replace(PRESETS["smoke"], learner=LITERAL_LEARNER, workers=1)
    # ... and the configs it resolves to are those the reference recorded, field by field: it resumes.
    now = resolved_configs(config.overrides, config.learner)
    assert recorded_setup({"resolved": now}).sections() == recorded_setup(manifest).sections()


def test_the_random_coordinators_have_their_own_streams_and_triggers():
    assert RANDOM_CONTROLLERS == ("random", "random-interval")
    assert CONTROLLERS["random-interval"].stream == 6
    assert CONTROLLERS["random-interval"].triggering == "interval"
    assert not CONTROLLERS["random-interval"].learning
    assert random_baseline("emotional") == "random"
    assert random_baseline("nonemotional") == "random-interval"
    assert random_baseline("nonemotional", ["random"]) is None
    for preset in ("paper", "quick-all"):
        assert PRESETS[preset].controllers == (*PAPER_CONTROLLERS, "random", "random-interval")
    for preset in PRESETS.values():  # a preset with a random coordinator has one to judge each learner against
        learners = [c for c in preset.controllers if CONTROLLERS[c].learning]
        if len(learners) < len(preset.controllers):
            assert all(claims.baseline_of(c, list(preset.controllers)) for c in learners), preset
    for preset in ("paper", "quick", "quick-all"):
        assert PRESETS[preset].learner == DEFAULT_LEARNER


def test_the_cli_records_the_learner_and_refuses_an_unknown_one(tmp_path):
    runner = CliRunner()
    bad = runner.invoke(app, ["experiment", "--preset", "tiny", "--learner", "bogus", "--out", str(tmp_path / "x")])
    assert bad.exit_code == 2 and "--learner='bogus': expected one of paper-literal, linear-replay" in bad.output
    out = tmp_path / "literal"
    args = ["experiment", "--preset", "tiny", "--controllers", "emotional", "--steps", "200", "--period", "100"]
    done = runner.invoke(app, [*args, "--learner", LITERAL_LEARNER, "--workers", "1", "--out", str(out)])
    assert done.exit_code == 0, done.output
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["config"]["learner"] == LITERAL_LEARNER
    assert manifest["resolved"]["controller"]["output_unit"] == "tanh"
    assert directory_setup(out) == recorded_setup(manifest) and directory_setup(out).learner == LITERAL_LEARNER
    report = runner.invoke(app, ["report", str(out)])
    assert report.exit_code == 0 and "Learner: **paper-literal**" in report.output


def test_a_sweep_takes_a_learner_in_base_and_per_setting():
    text = """
[experiment]
preset = "tiny"
controllers = ["emotional", "random"]
[base]
learner = "paper-literal"
"controller.temperature" = 0.2
[[setting]]
name = "study"
learner = "linear-replay"
"""
    parsed = sweep.parse_sweep(text)
    configs = [sweep.setting_config(parsed, s) for s in parsed.settings]
    assert [c.learner for c in configs] == [LITERAL_LEARNER, DEFAULT_LEARNER]
    assert all(dict(c.overrides)["controller.temperature"] == 0.2 for c in configs)
    with pytest.raises(ValueError, match=r"setting\[0\].learner: learner='nope'"):
        sweep.parse_sweep(text.replace('learner = "linear-replay"', 'learner = "nope"'))


def test_a_sweep_directory_made_before_learners_had_names_ran_the_literal_learner(tmp_path):
    text = '[experiment]\npreset = "tiny"\ncontrollers = ["emotional"]\n'
    manifest = {"format": sweep.FORMAT, "text": text, "settings": [{"name": "baseline", "dir": "settings/00"}]}
    (tmp_path / "sweep.json").write_text(json.dumps(manifest))
    parsed, _ = sweep.read_sweep_dir(tmp_path)
    assert sweep.setting_config(parsed, parsed.settings[0]).learner == LITERAL_LEARNER


def _periods(emotion_gain: float, rng_seed: int = 0) -> pd.DataFrame:
    """Synthetic periods, 6 trials × 20 periods: each paper controller's emotion rises by `emotion_gain` in its last
    half; the random coordinators' stays at 0."""
    rng = np.random.default_rng(rng_seed)
    rows = []
    for controller in (*PAPER_CONTROLLERS, *RANDOM_CONTROLLERS):
        for trial in range(6):
            for period in range(1, 21):
                gain = emotion_gain if controller in PAPER_CONTROLLERS and period > 10 else 0.0
                rows.append(
                    {
                        "controller": controller,
                        "trial": trial,
                        "period": period,
                        "emotion": gain + rng.normal(0, 0.01),
                        "events_pct": 1.0,
                        "energy": 0.5 + rng.normal(0, 0.01),
                        "collisions_pct": 1.0 + rng.normal(0, 0.05),
                        "distance": 1.0,
                        "deaths": 1.0,
                    }
                )
    return pd.DataFrame(rows)


def test_learns_its_objective_needs_emotion_above_random_at_the_same_triggers_and_above_its_start():
    learnt = claims.claim_verdicts(_periods(0.1), sweep.Margins())
    flat = claims.claim_verdicts(_periods(0.0), sweep.Margins())
    for controller in PAPER_CONTROLLERS:
        assert learnt[f"objective/{controller}"] == "holds"
        assert flat[f"objective/{controller}"] == "does not hold"
        assert learnt[f"objective/{controller}_baseline"] == random_baseline(controller)
    assert learnt["objective/emotional_emotion_random"] == pytest.approx(0.1, abs=0.01)
    lines = claims.claim_lines(_periods(0.1), sweep.Margins())
    objective = next(line for line in lines if line.startswith("Learns its objective"))
    assert "5 of 5" in objective and "vs random-interval" in objective


def test_without_random_interval_the_interval_controllers_are_judged_against_random():
    periods = _periods(0.1)
    periods = periods[periods.controller != "random-interval"]
    row = claims.claim_verdicts(periods, sweep.Margins())
    assert row["objective/nonemotional_baseline"] == "random"
    assert row["learn"] in ("holds", "does not hold")
    learn = ledger.ledger(periods)[2].line
    assert "(the interval-triggered against `random`: no `random-interval` ran)" in learn


def test_without_any_random_the_hint_gives_a_command_that_decides():
    periods = _periods(0.1)
    periods = periods[~periods.controller.isin(RANDOM_CONTROLLERS)]
    learn = ledger.ledger(periods)[2]
    assert learn.verdict == "undecided" and learn.line.startswith("Claim 3, all learn: undecided")
    assert "--controllers random --controllers random-interval" in learn.line and "--preset quick" in learn.line


def test_the_food_budget_records_whose_triggering_it_used(tmp_path):
    runner = CliRunner()
    args = ["budget", "--oracle-robots", "1", "--random-robots", "1", "--steps", "1000", "--period", "1000"]
    bad = runner.invoke(app, [*args, "--learner", "bogus", "--out", str(tmp_path / "bad")])
    assert bad.exit_code == 2 and "--learner='bogus'" in bad.output
    done = runner.invoke(app, [*args, "--learner", LITERAL_LEARNER, "--out", str(tmp_path / "literal")])
    assert done.exit_code == 0, done.output
    assert json.loads((tmp_path / "literal" / "budget.json").read_text())["learner"] == LITERAL_LEARNER
