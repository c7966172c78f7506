"""Tests of the MCAP recording: read back = recorded, valid MCAP and schemas, metadata, bad files, the CLI."""

from __future__ import annotations

import dataclasses
import json

import conftest_media
import numpy as np
import pytest
import typer
from conftest_media import LOG_STEPS, LOG_TRIAL, TRAINED_TRIALS, truncated_copy
from mcap.reader import make_reader
from typer.testing import CliRunner

from khepera_emo import behaviours, cli_media
from khepera_emo import config as config_lib
from khepera_emo.config import ControllerConfig, EmotionConfig, WorldConfig
from khepera_emo.media import log_reader, log_schemas, recording
from khepera_emo.run_setup import Setup
from khepera_emo.runs import results

DT_NS = 50_000_000
small_log = conftest_media.small_log  # shared fixtures (tests/conftest_media.py)
trained_run = conftest_media.trained_run


def _check(schema: dict, value, where: str = "message") -> None:
    """Fails unless `value` has every field its JSON schema requires, of the right JSON type, recursively."""
    kind = schema.get("type")
    if kind == "object":
        assert isinstance(value, dict), f"{where}: expected an object, got {value!r}"
        missing = [name for name in schema.get("required", []) if name not in value]
        assert not missing, f"{where}: missing required fields {missing}"
        for name, sub in schema.get("properties", {}).items():
            if name in value:
                _check(sub, value[name], f"{where}.{name}")
    elif kind == "array":
        assert isinstance(value, list), f"{where}: expected an array"
        for i, item in enumerate(value):
            if "items" in schema:
                _check(schema["items"], item, f"{where}[{i}]")
    elif kind == "number":
        assert isinstance(value, (int, float)) and not isinstance(value, bool), f"{where}: expected a number"
    elif kind == "integer":
        assert isinstance(value, int) and not isinstance(value, bool), f"{where}: expected an integer"
        assert value >= schema.get("minimum", value), f"{where}: below its minimum"
    elif kind == "boolean":
        assert isinstance(value, bool), f"{where}: expected a boolean"
    elif kind == "string":
        assert isinstance(value, str), f"{where}: expected a string"


# ----------------------------------------------------------------------------------------------------------
# Read back = recorded


def test_read_back_equals_what_the_hook_saw(small_log):
    log = log_reader.read_recording(small_log.path)
    expected = small_log.expected
    assert log.complete and len(log) == LOG_STEPS
    np.testing.assert_array_equal(log.step, np.arange(1, LOG_STEPS + 1))
    np.testing.assert_array_equal(log.step, expected["step"])
    np.testing.assert_allclose(log.time, log.step * 0.05)
    for name in (
        "xy",
        "heading",
        "collision",
        "sensations",
        "feelings",
        "hormones",
        "intensities",
        "dominant",
        "emotion_reward",
        "reward",
        "behaviour",
        "triggered",
        "energy",
        "gained",
        "dead",
        "motor_usage",
        "lamp_lit",
        "window_open",
        "bumped",
        "wheels",
    ):
        np.testing.assert_array_equal(getattr(log, name), expected[name], err_msg=name)
    # The wheel commands drove the step: the motor usage is their mean magnitude (SPEC §2).
    assert np.all(np.abs(log.wheels) <= 1.0)
    np.testing.assert_allclose(np.abs(log.wheels).mean(axis=1), log.motor_usage, atol=1e-12)
    # Triggers: one row per triggered step, with its cause.
    np.testing.assert_array_equal(log.triggers["step"], expected["step"][expected["triggered"]])
    np.testing.assert_array_equal(log.triggers["cause"], expected["cause"][expected["triggered"]])
    assert log.triggers["cause_name"].iloc[0] == "start"
    # The period statistics of the run are a by-product, kept in the file.
    assert log.statistics is not None
    np.testing.assert_allclose(log.statistics["energy"], small_log.periods["energy"])


def test_frame_has_named_columns_indexed_by_step(small_log):
    log = log_reader.read_recording(small_log.path)
    frame = log.frame()
    assert len(frame) == LOG_STEPS and frame.index.name == "step"
    assert {"sensation_hunger", "feeling_pain", "hormone_smell", "emotion_anger", "wheel_left", "lamp_lit_2"} <= set(
        frame.columns
    )
    assert set(frame["dominant"].cat.categories) == set(config_lib.DOMINANT_NAMES)
    assert set(frame["behaviour"].unique()) <= set(behaviours.BEHAVIOURS)
    np.testing.assert_array_equal(frame["energy"].to_numpy(), log.energy)


# ----------------------------------------------------------------------------------------------------------
# The file: valid MCAP, Foxglove schemas, simulated time, metadata


def test_file_is_valid_mcap_and_every_message_has_its_schema_fields(small_log):
    with open(small_log.path, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count > 12 * LOG_STEPS
        assert {chunk.compression for chunk in summary.chunk_indexes} == {"zstd"}
        counts: dict[str, int] = {}
        times: dict[str, list[int]] = {}
        for schema, channel, message in reader.iter_messages():
            assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
            body = json.loads(message.data)
            _check(json.loads(schema.data), body, f"{channel.topic}")
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            times.setdefault(channel.topic, []).append(message.log_time)
            if "step" in body:
                assert message.log_time == body["step"] * DT_NS
            if "timestamp" in body:
                assert body["timestamp"]["sec"] * 10**9 + body["timestamp"]["nsec"] == message.log_time
    assert set(counts) == set(log_schemas.TOPICS)
    for topic in ("/tf", *log_schemas.STEP_TOPICS):
        assert counts[topic] == LOG_STEPS, topic
        assert times[topic] == [step * DT_NS for step in range(1, LOG_STEPS + 1)], topic
    assert counts["/scene/arena"] == 1 and times["/scene/arena"] == [0]
    assert 1 <= counts["/scene/robot"] < LOG_STEPS and 1 <= counts["/scene/lamps"] < LOG_STEPS


def test_foxglove_schemas_are_named_and_draw_the_scene(small_log):
    with open(small_log.path, "rb") as stream:
        reader = make_reader(stream)
        schemas = {
            channel.topic: reader.get_summary().schemas[channel.schema_id].name
            for channel in reader.get_summary().channels.values()
        }
        assert schemas["/tf"] == "foxglove.FrameTransform"
        assert schemas["/scene/arena"] == schemas["/scene/lamps"] == schemas["/scene/robot"] == "foxglove.SceneUpdate"
        first = {}
        for _, channel, message in reader.iter_messages(topics=["/tf", "/scene/arena", "/scene/robot"]):
            first.setdefault(channel.topic, json.loads(message.data))
    assert first["/tf"]["parent_frame_id"] == "world" and first["/tf"]["child_frame_id"] == "robot"
    arena = first["/scene/arena"]["entities"][0]
    assert arena["frame_id"] == "world" and len(arena["cubes"]) >= 5  # floor and the four walls at least
    robot = first["/scene/robot"]["entities"][0]
    assert robot["frame_id"] == "robot" and robot["frame_locked"] and robot["cylinders"]


def test_metadata_records_the_configs_and_the_commit(small_log, trained_run):
    log = log_reader.read_recording(small_log.path)
    meta = log.metadata
    assert meta["settings"]["controller"] == "emotional" and meta["settings"]["steps"] == LOG_STEPS
    assert meta["settings"]["source"] == {"from_run": str(trained_run), "trial": LOG_TRIAL}
    assert WorldConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in meta["world_config"].items()}) == (
        WorldConfig()
    )
    assert set(meta["controller_config"]) == {f.name for f in dataclasses.fields(ControllerConfig)}
    assert set(meta["emotion_config"]) == {f.name for f in dataclasses.fields(EmotionConfig)}
    assert "git_commit" in meta and meta["versions"]["mujoco"]


# ----------------------------------------------------------------------------------------------------------
# Trained networks


def test_trained_weights_pick_the_trial_row_of_an_experiment(trained_run):
    with np.load(trained_run / "networks.npz") as networks:
        rows = {
            (str(c), int(k)): i for i, (c, k) in enumerate(zip(networks["controller"], networks["trial"], strict=True))
        }
        hidden, output = networks["hidden"], networks["output"]
    for controller in ("emotional", "nonemotional"):
        for trial in range(TRAINED_TRIALS):
            weights = results.trained_weights(trained_run, controller, trial)
            row = rows[(controller, trial)]
            np.testing.assert_array_equal(weights["hidden"], hidden[row : row + 1])
            np.testing.assert_array_equal(weights["output"], output[row : row + 1])
    assert weights["hidden"].shape == (1, 3, 10, 9) and weights["output"].shape == (1, 3, 10)


def test_trained_weights_pick_the_trial_row_of_a_trial_directory(tmp_path):
    """`khepera-emo trial --out DIR` writes the experiment's layout of networks.npz: each row names its trial."""
    from typer.testing import CliRunner

    from khepera_emo.cli import app

    arguments = ["trial", "--controller", "emotional", "--controller", "random", "--trials", "3"]
    result = CliRunner().invoke(app, [*arguments, "--steps", "100", "--period", "100", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    with np.load(tmp_path / "networks.npz", allow_pickle=False) as networks:
        assert networks["controller"].tolist() == ["emotional"] * 3 + ["random"] * 3
        assert networks["trial"].tolist() == [0, 1, 2] * 2
        hidden, output = networks["hidden"], networks["output"]
    weights = results.trained_weights(tmp_path, "random", 2)
    np.testing.assert_array_equal(weights["hidden"], hidden[5:6])
    np.testing.assert_array_equal(weights["output"], output[5:6])
    with pytest.raises(ValueError, match=r"--trial=3.*trials \[0, 1, 2\]"):
        results.trained_weights(tmp_path, "emotional", 3)
    np.savez_compressed(tmp_path / "networks.npz", hidden=hidden, output=output)  # an old layout: no names
    with pytest.raises(ValueError, match="does not name each row's controller and trial"):
        results.trained_weights(tmp_path, "random", 2)


def test_trained_weights_errors_name_the_problem(trained_run, tmp_path):
    with pytest.raises(ValueError, match="no controller 'random'.*emotional, nonemotional"):
        results.trained_weights(trained_run, "random", 0)
    with pytest.raises(ValueError, match=r"--trial=5.*trials \[0, 1\]"):
        results.trained_weights(trained_run, "emotional", 5)
    with pytest.raises(FileNotFoundError, match="nowhere"):
        results.trained_weights(tmp_path / "nowhere", "emotional", 0)
    with pytest.raises(ValueError, match="not a run directory"):
        results.trained_weights(tmp_path, "emotional", 0)


# ----------------------------------------------------------------------------------------------------------
# Bad files


def test_truncated_file_gives_its_complete_steps_with_a_warning(small_log, tmp_path):
    full = log_reader.read_recording(small_log.path)
    cut = truncated_copy(small_log.path, tmp_path / "cut.mcap", 0.6)
    with pytest.warns(log_reader.TruncatedRecordingWarning, match="cut.mcap"):
        log = log_reader.read_recording(cut)
    assert not log.complete and log.statistics is None
    assert 0 < len(log) < len(full)
    np.testing.assert_array_equal(log.step, full.step[: len(log)])
    np.testing.assert_array_equal(log.feelings, full.feelings[: len(log)])
    np.testing.assert_array_equal(log.lamp_lit, full.lamp_lit[: len(log)])
    assert (log.triggers["step"] <= log.step[-1]).all()


def test_file_cut_before_its_first_chunk_is_an_error(small_log, tmp_path):
    stub = truncated_copy(small_log.path, tmp_path / "stub.mcap", 0.001)
    with pytest.raises(log_reader.RecordingError, match="stub.mcap.*truncated before its first complete step"):
        log_reader.read_recording(stub)
    cut = truncated_copy(small_log.path, tmp_path / "cut.mcap", 0.02)  # metadata, no chunk
    no_step = pytest.raises(log_reader.RecordingError, match="cut.mcap.*holds no complete step")
    with pytest.warns(log_reader.TruncatedRecordingWarning, match="cut.mcap"), no_step:
        log_reader.read_recording(cut)


def test_missing_file_and_not_mcap_are_errors_naming_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="absent.mcap"):
        log_reader.read_recording(tmp_path / "absent.mcap")
    text = tmp_path / "notes.mcap"
    text.write_text("not an mcap file\n" * 10)
    with pytest.raises(log_reader.RecordingError, match="notes.mcap.*not an MCAP file"):
        log_reader.read_recording(text)
    from mcap.writer import Writer

    other = tmp_path / "other.mcap"
    with open(other, "wb") as stream:
        writer = Writer(stream)
        writer.start()
        writer.finish()
    with pytest.raises(log_reader.RecordingError, match="other.mcap.*not a khepera-emo recording"):
        log_reader.read_recording(other)


def test_an_interrupted_run_still_leaves_a_finished_file(tmp_path):
    path = tmp_path / "stopped.mcap"

    def stop(step, observation, decision, actions):
        if step == 150:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        recording.record(path, "random", steps=1000, seed=0, on_step=stop)
    log = log_reader.read_recording(path)  # finished in `finally`: no warning
    assert log.complete and len(log) == 150 and log.statistics is None


def test_recording_period_divides_the_steps():
    assert recording.recording_period(1000) == 1000
    assert recording.recording_period(150_000) == 50_000
    assert recording.recording_period(70_000) == 35_000
    for bad in (0, 250, -100):
        with pytest.raises(ValueError, match="multiple of 100"):
            recording.recording_period(bad)


# ----------------------------------------------------------------------------------------------------------
# The command line


def _app() -> typer.Typer:
    app = typer.Typer()
    cli_media.register(app)
    return app


def test_cli_record_from_a_trained_run(trained_run, tmp_path):
    out = tmp_path / "cli.mcap"
    args = ["record", "--from-run", str(trained_run), "--trial", "1", "--steps", "200", "--seed", "2"]
    result = CliRunner().invoke(_app(), [*args, "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "200 steps of 'emotional'" in result.output and str(out) in result.output
    log = log_reader.read_recording(out)
    assert len(log) == 200 and log.metadata["settings"]["source"]["trial"] == 1
    # It names the run it read, and runs with that run's configs, not today's defaults.
    assert f"from {trained_run} (learner linear-replay, the run's configs)" in result.output
    resolved = json.loads((trained_run / "manifest.json").read_text())["resolved"]
    assert log.metadata["controller_config"] == resolved["controller"]
    assert log.metadata["settings"]["source"]["learner"] == "linear-replay"
    assert log.metadata["settings"]["source"]["world"] == "default"  # the run's world, named in the log


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--controller", "calm"], "unknown controller 'calm'"),
        (["--steps", "250"], "--steps=250: expected a positive multiple of 100"),
        (["--trial", "3"], "--trial=3 needs --from-run"),
        (["--from-run", "/nonexistent/run"], "'/nonexistent/run' does not exist"),
        (["--seed", "-1"], "--seed=-1"),
    ],
)
def test_cli_record_bad_usage_exits_2(args, message, tmp_path):
    result = CliRunner().invoke(_app(), ["record", *args, "--out", str(tmp_path / "x.mcap")])
    assert result.exit_code == 2 and message in result.output, result.output
    assert not (tmp_path / "x.mcap").exists()


def test_cli_record_trial_out_of_range_exits_2(trained_run, tmp_path):
    args = ["record", "--from-run", str(trained_run), "--trial", "7", "--out", str(tmp_path / "x.mcap")]
    result = CliRunner().invoke(_app(), args)
    assert result.exit_code == 2 and "--trial=7" in result.output


def test_weights_for_several_robots_are_refused_before_writing(trained_run, tmp_path):
    weights = results.trained_weights(trained_run, "emotional", 0)
    doubled = {key: np.concatenate([value, value]) for key, value in weights.items()}
    with pytest.raises(ValueError, match="one robot's networks"):
        recording.record(tmp_path / "two.mcap", steps=100, initial_weights=doubled)
    assert not (tmp_path / "two.mcap").exists()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"controller": "calm"}, r"^unknown controller 'calm': expected one of emotional"),
        ({"steps": 250}, r"^steps=250: expected a positive multiple of 100"),
        ({"seed": -1}, r"^seed=-1: expected a non-negative integer"),
        ({"learner": "nope"}, r"^learner='nope': expected one of"),
        ({"world": "nope"}, r"^world='nope': expected one of default"),
        ({"trial": 3}, r"^trial=3 needs --from-run DIR"),
        ({"from_run": "/run", "world": "default"}, r"^learner, world: with --from-run the run's own learner, world"),
    ],
)
def test_a_recording_is_checked_before_it_runs(kwargs, message, tmp_path):
    with pytest.raises(ValueError, match=message):
        recording.prepare_recording(tmp_path / "x.mcap", **{"steps": 100, **kwargs})


def test_a_recording_prepared_from_a_trained_run_takes_its_networks_and_configs(trained_run, tmp_path):
    from khepera_emo.runs import overrides

    plan = recording.prepare_recording(tmp_path / "x.mcap", steps=200, from_run=trained_run, trial=1)
    assert plan.setup == overrides.directory_setup(trained_run) and plan.source["learner"] == "linear-replay"
    assert plan.source == {
        "from_run": str(trained_run.resolve()),
        "controller": "emotional",
        "trial": 1,
        "world": "default",
        "learner": "linear-replay",
    }
    expected = results.trained_weights(trained_run, "emotional", 1)
    assert all(np.array_equal(plan.weights[key], expected[key]) for key in expected)
    assert plan.note == f"networks of 'emotional' trial 1 from {trained_run} (learner linear-replay, the run's configs)"
    fresh = recording.prepare_recording(tmp_path / "y.mcap", world="paper-fit", learner="paper-literal")
    assert fresh.weights is None and fresh.note is None
    assert fresh.source == {"networks": "fresh", "world": "paper-fit", "learner": "paper-literal"}
    assert fresh.setup == Setup.resolve((), "paper-literal", "paper-fit")


def test_a_prepared_recording_runs_and_says_what_it_wrote(tmp_path):
    plan = recording.prepare_recording(tmp_path / "run.mcap", steps=200, seed=3)
    done: list[int] = []
    said = recording.run_recording(plan, progress=done.append)
    assert sum(done) == 200 and said.startswith(f"200 steps of 'emotional' (seed 3) written to {tmp_path}/run.mcap (")
    assert "last period: energy " in said and log_reader.read_recording(tmp_path / "run.mcap").metadata
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    blocked = recording.prepare_recording(blocker / "run.mcap", steps=100)
    with pytest.raises(OSError, match=r"^out='.*file/run.mcap' cannot be written: "):
        recording.run_recording(blocked)
