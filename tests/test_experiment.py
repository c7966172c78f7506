"""Layer 5: the experiment — presets, batches, checkpoints, resume, backends, statistics, report."""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from processes import kill_when_written, still_running
from scipy import stats
from typer.testing import CliRunner

import khepera_emo
from khepera_emo.analysis.report import confidence_interval, table4, write_report
from khepera_emo.arena import model as model_lib
from khepera_emo.cli import app
from khepera_emo.compared_controllers import PAPER_CONTROLLERS
from khepera_emo.runs import experiment as experiment_lib
from khepera_emo.runs import results
from khepera_emo.runs.experiment import plan_batches, run_experiment
from khepera_emo.runs.experiment_config import PRESETS, ExperimentConfig, preset_config, presets_have
from khepera_emo.runs.overrides import parse_override
from khepera_emo.runs.statistics import PeriodStatistics

TINY = dataclasses.replace(PRESETS["tiny"], workers=1)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> pathlib.Path:
    return run_experiment(TINY, tmp_path_factory.mktemp("runs") / "tiny")


def _periods(run: pathlib.Path) -> pd.DataFrame:
    return pd.read_csv(run / "periods.csv")


def test_paper_preset_is_spec_section_10():
    paper = PRESETS["paper"]
    assert (paper.trials, paper.steps, paper.period) == (30, 3_000_000, 50_000)
    assert paper.controllers == (*PAPER_CONTROLLERS, "random", "random-interval")  # the five and both randoms
    for name in ("quick", "quick-all", "smoke", "tiny"):
        assert PRESETS[name].steps // PRESETS[name].period in (12, 60)


def test_tiny_run_writes_its_files(tiny_run):
    names = {p.name for p in tiny_run.iterdir()}
    assert {"manifest.json", "periods.csv", "networks.npz", "parts"} <= names
    assert "checkpoints" not in names  # removed once finished
    manifest = json.loads((tiny_run / "manifest.json").read_text())
    assert manifest["state"] == "finished"
    assert manifest["config"]["steps"] == TINY.steps and "git_commit" in manifest and "versions" in manifest
    assert 0 < manifest["wall_seconds"] < 600  # a few seconds of work
    periods = _periods(tiny_run)
    assert len(periods) == 5 * TINY.trials * (TINY.steps // TINY.period)
    for column in ("controller", "trial", "period", "emotion", "events_pct", "energy", "collisions_pct", "distance"):
        assert column in periods
    networks = np.load(tiny_run / "networks.npz")
    assert networks["hidden"].shape == (5, 3, 10, 9)


def test_batches_mix_controllers_and_cover_every_trial():
    config = dataclasses.replace(PRESETS["paper"], controllers=PAPER_CONTROLLERS, workers=2)
    batches = plan_batches(config)
    assert len(batches) == 2 and {len(b) for b in batches} == {75}
    assert all(len({name for name, _ in b}) == 5 for b in batches)
    assert sorted(sum(batches, [])) == sorted((c, t) for c in config.controllers for t in range(30))


@pytest.mark.parametrize(
    ("controllers", "workers", "sizes"),
    [
        (6, 2, [45] * 4),  # the paper's five and random: 3 × 60 would leave one core idle for the third
        (6, 3, [60] * 3),
        (6, 1, [60] * 3),
        (5, 2, [75] * 2),
        (5, 4, [38, 38, 37, 37]),
    ],
)
def test_batches_are_a_whole_number_per_worker(controllers, workers, sizes):
    names = (*PRESETS["paper"].controllers, "random")[:controllers]
    config = dataclasses.replace(PRESETS["paper"], controllers=names, workers=workers)
    batches = plan_batches(config)
    assert [len(b) for b in batches] == sizes
    assert sorted(sum(batches, [])) == sorted((c, t) for c in names for t in range(30))


def test_statistics_do_not_depend_on_the_worker_count(tiny_run, tmp_path):
    two = run_experiment(dataclasses.replace(TINY, workers=2), tmp_path / "two")
    pd.testing.assert_frame_equal(_periods(tiny_run), _periods(two))
    # The pool's workers say when each job starts and ends: the run is charged that time.
    assert json.loads((two / "manifest.json").read_text())["wall_seconds"] > 0


def test_kill_and_resume_gives_the_same_statistics(tmp_path):
    arguments = ["--preset", "tiny", "--steps", "3000", "--period", "100", "--workers", "1"]
    killed = tmp_path / "killed"
    kill_when_written(["experiment", *arguments, "--out", str(killed)], killed, "checkpoints/000.npz")
    assert not (killed / "periods.csv").exists()
    partial = write_report(killed)  # an unfinished run reports the periods every trial has closed
    assert "**Partial: 10 % done.** This run is unfinished: every trial has closed 3 of its 30 periods" in partial
    assert "partial: 3 of 30 periods" in _png_title(killed / "figure11.png")
    assert "| emotional |" in partial
    result = CliRunner().invoke(app, ["experiment", "--resume", str(killed)])
    assert result.exit_code == 0, result.output
    whole = tmp_path / "whole"
    result = CliRunner().invoke(app, ["experiment", *arguments, "--out", str(whole)])
    assert result.exit_code == 0, result.output
    pd.testing.assert_frame_equal(_periods(killed), _periods(whole))
    np.testing.assert_array_equal(np.load(killed / "networks.npz")["output"], np.load(whole / "networks.npz")["output"])


def test_ray_backend_matches_local(tiny_run, tmp_path):
    ray = pytest.importorskip("ray", reason="the cluster extra (ray) is not installed")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        on_ray = run_experiment(dataclasses.replace(TINY, workers=2), tmp_path / "ray", backend="ray")
    finally:
        ray.shutdown()
    pd.testing.assert_frame_equal(_periods(tiny_run), _periods(on_ray))


def test_smoke_end_to_end_with_report(tmp_path):
    out = tmp_path / "smoke"
    result = CliRunner().invoke(app, ["experiment", "--preset", "smoke", "--workers", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    result = CliRunner().invoke(app, ["report", str(out)])
    assert result.exit_code == 0, result.output
    assert "Table 4" in result.output and "Every claim of the paper" in result.output and "emotional" in result.output
    png = (out / "figure11.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert (out / "table4.md").exists() and (out / "table4.csv").exists()


def test_overrides_are_applied_and_recorded(tmp_path):
    config = dataclasses.replace(TINY, overrides=(parse_override("world.c_idle=0.002"),))
    run = run_experiment(config, tmp_path / "hungry")
    manifest = json.loads((run / "manifest.json").read_text())
    assert manifest["resolved"]["world"]["c_idle"] == 0.002
    assert _periods(run).deaths.sum() > 0  # 0.002 per step empties a full battery in 500 steps
    assert parse_override("temperature=0.2") == ("controller.temperature", 0.2)
    assert parse_override("emotion.bias=[0.1, 0, 0, 0]") == ("emotion.bias", (0.1, 0, 0, 0))


def test_distance_collisions_events_by_hand():
    stats_ = PeriodStatistics(2, period=200)
    rng = np.random.default_rng(0)
    xy = rng.uniform(-0.4, 0.4, (200, 2, 2))
    collision = rng.random((200, 2)) < 0.1
    triggered = rng.random((200, 2)) < 0.05
    dead = np.zeros((200, 2), dtype=bool)
    dead[150, 1] = True  # robot 1 is teleported in the second interval
    for t in range(200):
        stats_.record(
            xy[t], np.full(2, 0.5), collision[t], np.zeros(2), triggered[t], np.where(triggered[t], 1, 0),
            np.zeros(2, dtype=int), np.full(2, -1), dead[t],
        )  # fmt: skip
    columns = stats_.close()

    def box_distance(points):  # (1/100)·√(Δx² + Δy²), in mm
        extent = (points.max(axis=0) - points.min(axis=0)) * 1000
        return np.hypot(*extent) / 100

    expected0 = np.mean([box_distance(xy[:100, 0]), box_distance(xy[100:, 0])])
    assert columns["distance"][0] == pytest.approx(expected0, rel=1e-12)
    assert columns["distance"][1] == pytest.approx(box_distance(xy[:100, 1]), rel=1e-12)  # interval 2 left out
    np.testing.assert_allclose(columns["collisions_pct"], 100 * collision.mean(axis=0))
    np.testing.assert_allclose(columns["events_pct"], 100 * triggered.mean(axis=0))
    onsets = (collision[0] + (collision[1:] & ~collision[:-1]).sum(axis=0)).astype(float)
    np.testing.assert_allclose(columns["collision_onsets"], onsets)


def test_confidence_interval_is_students_t():
    values = np.array([0.61, 0.64, 0.58, 0.66, 0.63])
    mean, half = confidence_interval(values)
    assert mean == pytest.approx(values.mean())
    assert half == pytest.approx(stats.t.ppf(0.975, 4) * values.std(ddof=1) / np.sqrt(5))


def test_table4_uses_the_last_half_of_the_periods():
    rows = [
        {"controller": "emotional", "trial": k, "period": p, "emotion": 0.0, "events_pct": 1.0, "energy": e,
         "collisions_pct": 1.0, "distance": 1.0, "deaths": 0.0}
        for k in range(3)
        for p, e in zip(range(1, 5), (0.1, 0.2, 0.5 + 0.1 * k, 0.7 + 0.1 * k), strict=True)
    ]  # fmt: skip
    table = table4(pd.DataFrame(rows)).set_index("controller")
    assert table.loc["emotional", "energy"] == pytest.approx(np.mean([0.6, 0.7, 0.8]))
    assert table.loc["emotional", "energy_paper"] == 0.63


@pytest.mark.parametrize(
    "arguments, message",
    [
        (["--preset", "huge"], "unknown preset 'huge'"),
        (["--preset", "tiny", "--controllers", "calm"], "controllers=['calm']"),
        (["--preset", "tiny", "--trials", "0"], "trials=0: expected an integer >= 1"),
        (["--preset", "tiny", "--set", "world.c_idel=1"], "unknown WorldConfig parameter(s) ['c_idel']"),
        (["--preset", "tiny", "--set", "nonsense"], "expected key=value"),
        (["--preset", "tiny", "--backend", "slurm"], "--backend='slurm'"),
        (["--preset", "tiny", "--set", "emotion.dependencies=0.1"], "dependencies=0.1: expected a non-empty"),
        (["--preset", "tiny", "--set", 'emotion.bias=["x",0,0,0]'], "bias=('x', 0, 0, 0): expected 4 finite"),
        (["--preset", "tiny", "--set", "emotion.dependencies=[[1],[1],[1],[1]]"], "expected a 4 × 8 matrix"),
        (["--preset", "tiny", "--set", "world.light_half_angle=90"], "light_half_angle=90: expected degrees"),
    ],
)
def test_experiment_bad_input_exits_2(tmp_path, arguments, message):
    result = CliRunner().invoke(app, ["experiment", *arguments, "--out", str(tmp_path / "x")])
    assert result.exit_code == 2
    assert message in result.output


def test_a_preset_config_changes_the_values_given_and_keeps_the_presets_others():
    """`preset_config`'s rules (the experiment command's options): None or nothing keeps the preset's value; steps
    without a period take the period closest to steps / 60; the overrides parse; a bad value is named as its field."""
    assert preset_config("tiny") == preset_config("tiny", controllers=[], overrides=[]) == PRESETS["tiny"]
    changed = preset_config(
        "tiny",
        controllers=["emotional", "random"],
        trials=2,
        seed=5,
        workers=1,
        max_batch=3,
        learner="paper-literal",
        world="paper-fit",
        overrides=["world.c_idle=0.002", "c_motor=1e-4"],
    )
    assert changed == dataclasses.replace(
        PRESETS["tiny"],
        controllers=("emotional", "random"),
        trials=2,
        seed=5,
        workers=1,
        max_batch=3,
        learner="paper-literal",
        world="paper-fit",
        overrides=(("world.c_idle", 0.002), ("world.c_motor", 1e-4)),
    )
    assert preset_config("quick", steps=1_000_000).period == 20_000  # not the preset's 5,000
    assert preset_config("quick", steps=1_000, period=500).period == 500
    assert preset_config("quick", period=10_000).steps == PRESETS["quick"].steps
    for kwargs, message in (
        ({"learner": "nope"}, r"^learner='nope': expected one of"),
        ({"world": "nope"}, r"^world='nope': expected one of default"),
        ({"trials": 0}, r"^trials=0: expected an integer >= 1"),
        ({"steps": 150}, r"^--steps=150: expected a positive multiple of 100"),
        ({"steps": 1_000, "period": 300}, r"^period=300: expected a multiple of 100 that divides steps=1000"),
        ({"overrides": ["nonsense"]}, r"^--set 'nonsense': expected key=value"),
    ):
        with pytest.raises(ValueError, match=message):
            preset_config("tiny", **kwargs)
    with pytest.raises(ValueError, match=r"^unknown preset 'huge': expected one of paper, quick, quick-all"):
        preset_config("huge")
    with pytest.raises(TypeError, match="not checkpoint_periods"):
        preset_config("tiny", checkpoint_periods=2)  # not one of the command's options


def test_the_presets_values_are_named_for_the_commands_help():
    assert presets_have("seed") == "1" and presets_have("max_batch") == "75"  # one value shared by every preset
    assert presets_have("trials") == "; ".join(f"{name} {config.trials:,}" for name, config in PRESETS.items())
    assert presets_have("steps").startswith("paper 3,000,000; quick 300,000")
    assert presets_have("controllers").startswith(
        "paper Table 3's five and both randoms; quick emotional, nonemotional-triggering, random; "
    )
    assert "smoke Table 3's five" in presets_have("controllers")


def test_resuming_a_corrupt_manifest_names_the_file(tmp_path):
    (tmp_path / "manifest.json").write_text('{"state": "running", ')
    result = CliRunner().invoke(app, ["experiment", "--resume", str(tmp_path)])
    assert result.exit_code == 2 and "manifest.json' is not valid JSON" in result.output


def test_existing_out_needs_resume_or_force(tiny_run):
    result = CliRunner().invoke(app, ["experiment", "--preset", "tiny", "--out", str(tiny_run)])
    assert result.exit_code == 2 and "--resume" in result.output and "--force" in result.output
    result = CliRunner().invoke(app, ["experiment", "--resume", str(tiny_run)])
    assert result.exit_code == 2 and "is finished" in result.output


class _AbortError(Exception):
    pass


def _abort(run):
    raise _AbortError


def _started(config, run: pathlib.Path) -> None:
    """A run directory with its manifest and nothing run yet: the run is stopped as it starts."""
    with pytest.raises(_AbortError):
        run_experiment(config, run, on_start=_abort)


def test_corrupt_checkpoint_is_named_and_other_batches_are_kept(tiny_run, tmp_path):
    config = dataclasses.replace(TINY, workers=2)
    run = tmp_path / "run"
    _started(config, run)  # a run directory with its manifest, nothing run yet
    experiment_lib.run_batch_job(str(run), 0)  # batch 0 finishes
    (run / "checkpoints" / "001.npz").write_bytes(b"garbage")  # batch 1's checkpoint is damaged
    with pytest.raises(RuntimeError, match=r"checkpoints/001\.npz' is corrupt"):
        run_experiment(config, run, resume=True)
    assert (run / "parts" / "000.csv").exists()  # the rest of the run is not lost
    (run / "checkpoints" / "001.npz").unlink()
    run_experiment(config, run, resume=True)
    pd.testing.assert_frame_equal(_periods(run), _periods(tiny_run))


def test_the_code_hash_covers_the_whole_package_and_the_models(tmp_path, monkeypatch):
    """The hash is of khepera_emo/ (every subpackage, at any depth) and models/, wherever results.py itself lives."""
    assert pathlib.Path(khepera_emo.__file__).resolve().parent == results.PACKAGE_DIR
    assert results.MODELS_DIR == model_lib.MODELS_DIR
    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(results.PACKAGE_DIR, tmp_path / "khepera_emo", ignore=ignore)
    shutil.copytree(results.MODELS_DIR, tmp_path / "models")
    monkeypatch.setattr(results, "PACKAGE_DIR", tmp_path / "khepera_emo")
    monkeypatch.setattr(results, "MODELS_DIR", tmp_path / "models")
    hashes = {results.code_hash()}
    for changed in ("arena/world.py", "runs/trial.py", "media/replay.py", "gym/coordinate.py", "controller.py"):
        with open(tmp_path / "khepera_emo" / changed, "a") as handle:
            handle.write("# changed\n")
        hashes.add(results.code_hash())
    (tmp_path / "models" / "arena.xml").write_text((tmp_path / "models" / "arena.xml").read_text() + "\n")
    hashes.add(results.code_hash())
    assert len(hashes) == 7


def test_resume_refuses_changed_code_or_configs_unless_allowed(tiny_run, tmp_path):
    """A resume compares the manifest's code hash and resolved configs with today's, and on --allow-code-change
    builds the batches from the manifest's configs, not today's defaults."""
    run = tmp_path / "run"
    _started(TINY, run)
    manifest_path = run / "manifest.json"
    manifest = json.loads(manifest_path.read_text())
    assert manifest["code_hash"] == results.code_hash()
    tampered = dict(manifest, code_hash="0" * 64)
    manifest_path.write_text(json.dumps(tampered))
    with pytest.raises(
        RuntimeError, match=r"(?s)code hash of khepera_emo/ and models/: run 0{64}.*--allow-code-change"
    ):
        run_experiment(TINY, run, resume=True)
    manifest["resolved"]["world"]["c_idle"] = 2e-3  # as if the default had changed since the run started
    manifest_path.write_text(json.dumps(manifest))
    result = CliRunner().invoke(app, ["experiment", "--resume", str(run)])
    assert result.exit_code == 2 and "world.c_idle: run 0.002, now 0.0001" in result.output
    run_experiment(TINY, run, resume=True, allow_code_change=True)
    recorded = json.loads(manifest_path.read_text())["resumed_with_changes"]
    assert recorded[0]["differences"] == ["world.c_idle: run 0.002, now 0.0001"]
    assert "resumed_on_other_cpu" not in json.loads(manifest_path.read_text())  # the same processor throughout
    # The batches ran with the run's c_idle, 20 times today's: the robots starve faster than the fresh run's.
    assert _periods(run).energy.mean() < _periods(tiny_run).energy.mean() - 0.05


def test_ray_requested_but_missing_says_which_extra(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(RuntimeError, match=r"khepera-emo\[cluster\]"):
        run_experiment(TINY, tmp_path / "r", backend="ray")
    assert not (tmp_path / "r").exists()


def test_report_on_a_missing_run_exits_2(tmp_path):
    result = CliRunner().invoke(app, ["report", str(tmp_path / "none")])
    assert result.exit_code == 2 and "periods.csv" in result.output


def test_report_writes_files(tiny_run):
    text = write_report(tiny_run)
    assert "| emotional |" in text
    assert (tiny_run / "figure11.png").exists()


def test_config_validation():
    with pytest.raises(ValueError, match="period=150"):
        ExperimentConfig(steps=3000, period=150)


@pytest.fixture
def sixth_controller():
    """A sixth controller put first in CONTROLLERS (where a list position would shift every other one's seeds)."""
    from khepera_emo.compared_controllers import CONTROLLERS, ControllerSpec

    saved = dict(CONTROLLERS)
    sixth = ControllerSpec(6, "sensations", "emotion", "interval", paper=False)
    CONTROLLERS.clear()
    CONTROLLERS.update({"sixth": sixth, **saved})
    yield sixth
    CONTROLLERS.clear()
    CONTROLLERS.update(saved)


def test_a_sixth_controller_changes_no_other_trajectory(tmp_path, sixth_controller):
    """Adding a controller (first in the dict, run in the same batches) leaves every other trial as it was, and
    the report still finds the paper's event and interval controllers from their specs."""
    from khepera_emo.analysis.report import verdicts
    from khepera_emo.compared_controllers import CONTROLLERS, ControllerSpec

    base = dataclasses.replace(TINY, controllers=("emotional", "nonemotional"), steps=600)
    before = _periods(run_experiment(base, tmp_path / "before"))
    with_sixth = dataclasses.replace(base, controllers=("sixth", "emotional", "nonemotional"))
    after = _periods(run_experiment(with_sixth, tmp_path / "after"))
    assert set(after.controller) == {"sixth", "emotional", "nonemotional"}
    kept = after[after.controller != "sixth"].reset_index(drop=True)
    pd.testing.assert_frame_equal(kept, before)
    assert after[after.controller == "sixth"].robot.unique().tolist() == [600_000]
    event = verdicts(after)[0]
    assert event.startswith("Claim 1,") and "event- and interval-triggered paper controllers" not in event
    CONTROLLERS["seventh"] = ControllerSpec(6, "feelings", "emotion", "event", paper=False)
    with pytest.raises(ValueError, match="'sixth' and 'seventh' share stream=6"):
        ExperimentConfig(controllers=("sixth", "seventh"))


def test_resume_keeps_the_recorded_batches_on_a_machine_with_more_cpus(tiny_run, tmp_path, monkeypatch):
    """workers = 0 means one per CPU: a run resumed where there are more CPUs keeps the plan its parts and
    checkpoints belong to (the manifest's), not a new one."""
    config = dataclasses.replace(TINY, workers=0)
    run = tmp_path / "run"
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    _started(config, run)
    experiment_lib.run_batch_job(str(run), 0)  # batch 0 of 2 finishes
    monkeypatch.setattr(os, "cpu_count", lambda: 3)
    assert len(plan_batches(config)) == 3  # what today's machine would plan
    run_experiment(config, run, resume=True)
    assert sorted(p.name for p in (run / "parts").glob("*.csv")) == ["000.csv", "001.csv"]
    pd.testing.assert_frame_equal(_periods(run), _periods(tiny_run))


def test_workers_stop_when_the_run_they_belong_to_is_killed(tmp_path):
    """SIGKILL of the coordinating process must not leave its worker processes running its batches."""
    arguments = ["--preset", "tiny", "--steps", "60000", "--period", "100", "--workers", "2"]
    run = tmp_path / "run"
    killed_at, workers = kill_when_written(["experiment", *arguments, "--out", str(run)], run, "checkpoints/*.npz")
    assert workers, "the run had started no worker processes"
    # A worker notices at its next checkpoint or within 1,000 steps; wait for that however slow the machine is.
    assert not still_running(workers, timeout=240), "worker processes still run after the run was killed"
    # A write that began just before the kill may end just after it; none may begin later.
    late = {path.name: path.stat().st_mtime - killed_at for path in run.glob("checkpoints/*.npz")}
    assert all(delay < 2.0 for delay in late.values()), f"checkpoints written after the kill (s after it): {late}"
    assert not list(run.glob("parts/*.csv"))


def test_progress_rate_counts_from_the_first_report_of_work_and_not_what_a_resume_found(monkeypatch, capsys):
    now = [1000.0]  # s
    monkeypatch.setattr(experiment_lib, "time", type("Clock", (), {"time": staticmethod(lambda: now[0])}))
    monkeypatch.setenv("CI", "true")  # plain log lines, no bar
    progress = experiment_lib._Progress(total=1_000_000, done=400_000)  # 400,000 done before the resume
    now[0] += 30.0  # the workers' start-up: importing, compiling, building the model
    progress.add(10_000)  # the first report of work: no estimate from it (its rate would count the start-up)
    assert capsys.readouterr().out == ""
    now[0] += 20.0
    progress.add(50_000)  # 50,000 in the 20 s since the first report
    assert "460,000/1,000,000 robot-steps, 2,500 robot-steps/s, 216 s left" in capsys.readouterr().out


class _Sink:
    def put(self, steps: int) -> None:
        pass


def test_a_worker_whose_pool_owner_is_gone_before_its_job_starts_writes_nothing(tmp_path):
    """A pool worker can take its job only after the run was killed (it was still importing): the parent it finds
    then is not the run, and it must stop, not take the new parent for its pool owner and run the batch to its end.
    """
    run = tmp_path / "run"
    _started(TINY, run)  # a run directory with its manifest, nothing run yet
    gone = 2**22 + 1  # above the default pid_max (2**22): no process has this id, so it is not this job's parent
    script = (
        "import sys; sys.path.insert(0, sys.argv[3]); from test_experiment import _Sink; "
        "from khepera_emo.runs.experiment import run_batch_job; "
        "run_batch_job(sys.argv[1], 0, _Sink(), pool_owner=int(sys.argv[2]))"
    )
    command = [sys.executable, "-c", script, str(run), str(gone), str(pathlib.Path(__file__).parent)]
    finished = subprocess.run(
        command, capture_output=True, text=True, timeout=300, env=os.environ | {"MUJOCO_GL": "disable"}
    )
    assert finished.returncode == 1, finished.stderr
    assert "the process that started it is gone; stopping" in finished.stderr
    assert not list(run.glob("checkpoints/*.npz")) and not list(run.glob("parts/*"))


def test_a_run_cloned_from_git_resumes(tiny_run, tmp_path):
    """git keeps no empty directory: a committed run in progress comes back without checkpoints/ or parts/."""
    run = tmp_path / "run"
    _started(TINY, run)
    (run / "checkpoints").rmdir()
    (run / "parts").rmdir()
    run_experiment(TINY, run, resume=True)
    pd.testing.assert_frame_equal(_periods(run), _periods(tiny_run))


def test_a_resume_on_another_kind_of_processor_is_recorded(tmp_path):
    run = tmp_path / "run"
    _started(TINY, run)
    manifest_path = run / "manifest.json"
    manifest = json.loads(manifest_path.read_text())
    assert manifest["cpu"] == results.cpu()
    other = {"vendor": "GenuineIntel", "model": "another", "isa": "AVX512"}
    manifest_path.write_text(json.dumps(dict(manifest, cpu=other)))  # as if started on another machine
    run_experiment(TINY, run, resume=True)  # no code changed: no flag needed
    recorded = json.loads(manifest_path.read_text())
    assert [entry["cpu"] for entry in recorded["resumed_on_other_cpu"]] == [results.cpu()]
    assert recorded["cpu"] == other and "resumed_with_changes" not in recorded


def test_figure11_is_the_papers_pair_and_every_controller_beside(tmp_path):
    from khepera_emo.analysis.report import figure11

    rows = [
        {"controller": c, "trial": t, "period": p, "emotion": -0.1, "events_pct": 1.0, "energy": 0.5 + 0.01 * t,
         "collisions_pct": 0.0, "distance": 1.0, "deaths": 0.0}
        for c in ("emotional", "nonemotional", "random") for t in range(3) for p in (1, 2, 3)
    ]  # fmt: skip
    periods = pd.DataFrame(rows)
    figure11(periods, tmp_path / "pair.png", tmp_path / "all.png")
    assert (tmp_path / "pair.png").stat().st_size > 10_000 and (tmp_path / "all.png").stat().st_size > 10_000
    figure11(periods[periods.controller != "nonemotional"], tmp_path / "some.png", tmp_path / "none.png")
    assert (tmp_path / "some.png").exists() and not (tmp_path / "none.png").exists()


def _png_title(path: pathlib.Path) -> str:
    from PIL import Image

    with Image.open(path) as image:
        return image.text["Title"]


@pytest.mark.parametrize("state", ["running", "finished"])
def test_figure11_of_an_unfinished_run_says_it_is_partial(tmp_path, state):
    """The report of an unfinished run says how far it got in Table 4 and in both figures' titles; a finished
    run's says nothing of it (a baseline-like manifest: its settings name the algorithm, so no learner line)."""
    run = tmp_path / state
    (run / "parts").mkdir(parents=True)
    settings = {"algo": "dqn", "steps": 3000, "period": 100}
    (run / "manifest.json").write_text(json.dumps({"state": state, "settings": settings}))
    rows = [
        {"controller": c, "trial": t, "period": p, "emotion": -0.1, "events_pct": 1.0, "energy": 0.5 + 0.01 * t * p,
         "collisions_pct": 0.0, "distance": 1.0, "deaths": 0.0}
        for c in ("emotional", "nonemotional", "random") for t in range(3) for p in range(1, 6 if t else 5)
    ]  # fmt: skip
    pd.DataFrame(rows).to_csv(run / "parts" / "000.csv", index=False)
    text = write_report(run)
    titles = [_png_title(run / name) for name in ("figure11.png", "figure11_all.png")]
    if state == "running":  # trial 0 has closed 4 periods, the others 5: the report stops at 4
        assert "**Partial: 13 % done.** This run is unfinished: every trial has closed 4 of its 30 periods" in text
        assert all("partial: 4 of 30 periods" in title for title in titles), titles
    else:
        assert "Partial" not in text and not any("partial" in title for title in titles), titles
    assert titles[0].startswith("Figure 11: emotional vs non-emotional")
    assert titles[1].startswith("Figure 11, every controller")
