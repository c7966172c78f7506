"""`--set section.field=value`: a JSON value, a bare word as a string, and a malformed list or object named as such."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from khepera_emo.cli import app
from khepera_emo.runs.overrides import parse_override


def test_values_are_json_and_a_bare_word_is_a_string():
    assert parse_override("emotion.bias=[0.1, 0, 0, 0]") == ("emotion.bias", (0.1, 0, 0, 0))
    assert parse_override("world.c_idle=2e-4") == ("world.c_idle", 2e-4)
    assert parse_override("world.empty_battery=recharge") == ("world.empty_battery", "recharge")


@pytest.mark.parametrize("value", ["[0.1,", "[0.1, 0, 0", '{"a": 1', " [1, 2,,]"])
def test_a_malformed_list_or_object_is_bad_json_not_a_wrong_length(value):
    with pytest.raises(ValueError, match=r"--set emotion\.bias=.*: the value is not valid JSON") as raised:
        parse_override(f"emotion.bias={value}")
    assert "expected" not in str(raised.value)  # not reported as a wrong length ("expected 4 values")


def test_the_command_names_the_key_and_the_bad_json(tmp_path):
    done = CliRunner().invoke(
        app, ["experiment", "--preset", "tiny", "--set", "emotion.bias=[0.1,", "--out", str(tmp_path / "run")]
    )
    assert done.exit_code == 2
    assert "emotion.bias=[0.1," in done.output and "not valid JSON" in done.output
    assert not (tmp_path / "run").exists()
