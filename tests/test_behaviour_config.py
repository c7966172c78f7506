"""The behaviours' thresholds and gains as a config section (issue 24, item 4): `--set behaviour.<field>=…` reaches
the kernels, manifests record it, a sweep varies it, and runs made before the section existed still read and resume."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from khepera_emo import behaviours
from khepera_emo.cli import app
from khepera_emo.config import BehaviourConfig
from khepera_emo.run_setup import Setup
from khepera_emo.runs import checkpoint
from khepera_emo.runs.overrides import ADDED_LATER, parse_override, recorded_setup, resolved_configs
from khepera_emo.runs.trial import TrialBatch


def test_the_section_is_set_by_full_or_short_key():
    assert parse_override("behaviour.wall_target=0.6") == ("behaviour.wall_target", 0.6)
    assert parse_override("seek_turn=3") == ("behaviour.seek_turn", 3)
    setup = Setup.resolve([("behaviour.wall_target", 0.6)])
    assert setup.behaviour == BehaviourConfig(wall_target=0.6)
    assert resolved_configs([("behaviour.wall_target", 0.6)])["behaviour"]["wall_target"] == 0.6


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("wall_target", 1.5, r"wall_target=1.5: expected a reading in \(0, 1\]"),
        ("light_threshold", -0.1, r"light_threshold=-0.1: expected a finite number >= 0"),
        ("spin_rate", 0.0, r"spin_rate=0.0: expected a finite number > 0"),
        ("seek_spin_angle", 0.0, r"seek_spin_angle=0.0: expected degrees in \(seek_full_angle = 0.0, 180\]"),
        ("seek_turn", "fast", r"seek_turn='fast': expected a finite number >= 0"),
    ],
)
def test_bad_values_are_named(field, value, message):
    with pytest.raises(ValueError, match=message):
        Setup.resolve([(f"behaviour.{field}", value)])


def test_a_manifest_without_the_section_ran_with_the_behaviours_of_its_time():
    resolved = resolved_configs()
    del resolved["behaviour"]
    assert recorded_setup({"resolved": resolved}).behaviour == BehaviourConfig(**ADDED_LATER["behaviour"])
    # Today's defaults are still those (when a default changes, ADDED_LATER keeps the old value and this changes).
    assert ADDED_LATER["behaviour"] == dataclasses.asdict(BehaviourConfig())


def test_the_coordinator_drives_with_its_tuning():
    default = TrialBatch(["random"] * 2, steps=300, period=100, seed=5)
    tuned = TrialBatch(
        ["random"] * 2, steps=300, period=100, seed=5, setup=Setup(behaviour=BehaviourConfig(wall_slow=0.5))
    )
    for batch in (default, tuned):
        batch.run()
    assert tuned.coordinator.behaviour_config.wall_slow == 0.5
    assert not np.array_equal(default.world.last.proximity, tuned.world.last.proximity)
    with pytest.raises(ValueError, match="steering weight"):
        TrialBatch(
            ["random"], steps=100, period=100, seed=5, setup=Setup(behaviour=BehaviourConfig(seek_spin_angle=10.0))
        )


def test_a_sweep_over_one_behaviour_value(tmp_path):
    sweep = tmp_path / "behaviour.toml"
    sweep.write_text(
        '[experiment]\npreset = "tiny"\ncontrollers = ["random"]\ntrials = 2\nsteps = 600\nperiod = 100\n'
        'workers = 1\n\n[vary]\n"behaviour.wall_target" = [0.8]\n'
    )
    out = tmp_path / "sweep"
    result = CliRunner().invoke(app, ["sweep", str(sweep), "--out", str(out)])
    assert result.exit_code == 0, result.output
    settings = json.loads((out / "sweep.json").read_text())["settings"]
    assert [s["name"] for s in settings] == ["baseline", "behaviour.wall_target=0.8"]
    manifests = [json.loads((out / s["dir"] / "manifest.json").read_text()) for s in settings]
    assert [m["resolved"]["behaviour"]["wall_target"] for m in manifests] == [0.5, 0.8]
    baseline, varied = (pd.read_csv(out / s["dir"] / "periods.csv") for s in settings)
    assert list(baseline.columns) == list(varied.columns) and not baseline.equals(varied)
    result = CliRunner().invoke(app, ["report", str(out)])
    assert result.exit_code == 0, result.output
    assert "behaviour.wall_target=0.8" in (out / "sweep.md").read_text()


def test_default_tuning_is_the_one_analyses_read():
    assert behaviours.LIGHT_THRESHOLD == behaviours.DEFAULT_TUNING.light_threshold == BehaviourConfig().light_threshold


BATCH = dict(controllers=["emotional", "random"], steps=600, period=100, seed=4)


def test_a_checkpoint_from_before_the_section_restores_and_continues_bit_for_bit(tmp_path):
    batch = TrialBatch(**BATCH)
    batch.run(until=300)
    del batch.coordinator.behaviour_config  # as a coordinator of the code before the section was
    path = tmp_path / "old.npz"
    checkpoint.save(batch, path)
    restored = checkpoint.restore(path, TrialBatch(**BATCH))
    restored.run()
    whole = TrialBatch(**BATCH)
    whole.run()
    assert restored.result().periods.to_csv() == whole.result().periods.to_csv()


def test_a_checkpoint_missing_state_or_of_another_tuning_does_not_fit(tmp_path):
    batch = TrialBatch(**BATCH)
    batch.run(until=200)
    path = tmp_path / "000.npz"
    checkpoint.save(batch, path)
    with pytest.raises(checkpoint.CheckpointError, match="configuration .* differs from the run's"):
        checkpoint.restore(path, TrialBatch(**BATCH, setup=Setup(behaviour=BehaviourConfig(wall_target=0.6))))
    del batch.coordinator._run_return  # state, not configuration: never made up
    checkpoint.save(batch, path)
    with pytest.raises(checkpoint.CheckpointError, match=r"attributes \['_run_return'\] differ"):
        checkpoint.restore(path, TrialBatch(**BATCH))


def test_a_configuration_saved_before_its_class_gained_a_field_matches_only_on_the_fields_it_has():
    assert checkpoint._same_configuration({"a": 1}, {"a": 1, "b": 2})  # b added since: read from the manifest
    assert not checkpoint._same_configuration({"a": 1, "b": 2}, {"a": 1})  # a field the code no longer has
    assert not checkpoint._same_configuration({"a": 1}, {"a": 2, "b": 2})
