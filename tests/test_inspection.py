"""`khepera-emo inspect`: on scripted coordinators whose choices are known, on a trained run, and its returns by
hand."""

from __future__ import annotations

import dataclasses
import pathlib
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from conftest_media import trained_run  # noqa: F401  (a fixture)

from khepera_emo import scripted
from khepera_emo.analysis import inspection
from khepera_emo.behaviours import BEHAVIOURS
from khepera_emo.run_setup import Setup

SMALL = dict(robots=4, steps=4000, seed=8)


@pytest.fixture(scope="module")
def oracle():
    return inspection.inspect_run("oracle", **SMALL)


def test_the_oracle_chooses_its_pick_in_every_situation(oracle):
    table = inspection.situation_table(oracle)
    seen = table[table.triggers > 0]
    assert len(seen) >= 3  # smell, hungry in the light, fed at least, in 16,000 steps
    assert (seen.agrees_with_oracle == 1.0).all()
    for _, row in seen.iterrows():
        picked = row[[f"p_{b}" for b in BEHAVIOURS]].to_numpy(dtype=float)
        assert picked[BEHAVIOURS.index(row.oracle_pick)] == 1.0
    assert table.triggers.sum() == len(oracle.triggers)
    assert table.q_spread.isna().all() and oracle.q_grid is None  # a scripted coordinator has no networks
    causes = table[[c for c in table if c.startswith("per_1000_") and c != "per_1000_steps"]].to_numpy().sum()
    assert causes == pytest.approx(table.per_1000_steps.sum())
    assert oracle.deaths == 0 and oracle.energy > 0.8
    assert oracle.starving == 0.0


def test_the_window_trace_starts_with_the_bump(oracle):
    assert oracle.windows >= 3
    window = oracle.window
    assert len(window) == inspection.WINDOW_TRACE
    shares = window[[c for c in window if c.startswith("dominant_")]].sum(axis=1)
    np.testing.assert_allclose(shares, 1.0)
    assert window.gained.sum() > 0.1  # the oracle eats through its windows


def test_an_eps_oracle_of_zero_is_the_oracle_and_of_one_the_random_coordinator(oracle):
    same = inspection.inspect_run("eps-oracle", epsilon=0.0, **SMALL)
    pd.testing.assert_frame_equal(same.triggers, oracle.triggers)
    random = inspection.inspect_run("random", **SMALL)
    coin = inspection.inspect_run("eps-oracle", epsilon=1.0, **SMALL)
    pd.testing.assert_frame_equal(coin.triggers, random.triggers)
    assert (inspection.situation_table(random).agrees_with_oracle < 0.7).all()


def test_the_starving_share_counts_the_steps_at_an_empty_battery():
    from khepera_emo.config import WorldConfig

    stay = inspection.inspect_run(
        "random", robots=2, steps=12_000, seed=8, setup=Setup(world=WorldConfig(empty_battery="stay"))
    )
    total = stay.robots * stay.steps
    assert stay.deaths >= 1  # random runs dry within ≈ 7,000 steps
    # every death is a step at E = 0, and under stay the robot stays there until it eats
    assert stay.deaths / total < stay.starving < 1.0
    assert f"{stay.starving * 100:.1f} % of steps at E = 0" in inspection.markdown(
        stay, inspection.situation_table(stay), inspection.return_table(stay)
    )


def test_returns_by_hand():
    # Robot 0: triggers at steps 0, 2, 5; a death at step 6; triggers at 7 and 9. Rewards known at every step.
    steps = 3000
    rewards = np.zeros((steps, 1))
    rewards[:10, 0] = [0.0, 0.5, 1.0, 0.0, 0.0, 2.0, 0.0, 3.0, 0.0, 4.0]
    died = np.zeros((steps, 1), dtype=bool)
    died[6, 0] = True
    at = [0, 2, 5, 7, 9] + list(range(100, 2600, 50))  # later triggers, so that the first five are not near the end
    table = pd.DataFrame({"robot": 0, "step": at})
    out = inspection._with_returns(table, rewards, died, discount=0.5, step_discount=0.9)
    got = out.return_trigger.to_numpy()
    assert got[0] == pytest.approx(1.0 + 0.5 * 2.0)  # R at trigger 2's step, then trigger 5's
    assert got[1] == pytest.approx(2.0)  # trigger 5 is the last before the death: the chain stops there
    assert np.isnan(got[2])  # the death comes between trigger 5 and the next: never learned
    assert got[3] == pytest.approx(4.0 + 0.5 * 0.0)  # trigger 9's R, then zeros
    assert out.run_length.iloc[0] == 2 and out.run_length.iloc[1] == 3
    # Per step from trigger 0: (1 − 0.9) Σ_{t ≥ 1} 0.9^(t − 1) R_t up to the death at step 6.
    expected = 0.1 * sum(0.9 ** (t - 1) * rewards[t, 0] for t in range(1, 7))
    assert out.return_step.iloc[0] == pytest.approx(expected)
    assert out.return_trigger.iloc[-1:].isna().all()  # within the tail of the run's end


def test_a_trained_run_gives_q_values_and_a_grid(trained_run, tmp_path):  # noqa: F811
    result = inspection.inspect_run(trained_run, robots=2, steps=1500, seed=3)
    assert np.isfinite(result.triggers[[f"q_{b}" for b in BEHAVIOURS]].to_numpy()).all()
    grid = result.q_grid
    assert grid["q"].shape == (2, inspection.GRID, inspection.GRID, 3) and np.isfinite(grid["q"]).all()
    out = inspection.write_inspection(result, tmp_path / "inspect", command="khepera-emo inspect RUN")
    for name in ("inspect.md", "inspect.csv", "returns.csv", "window.csv", "q_grid.npz", "inspect_q.png"):
        assert (out / name).is_file(), name
    text = (out / "inspect.md").read_text()
    assert "khepera-emo inspect RUN" in text and "| smell |" in text
    assert len(pd.read_csv(out / "inspect.csv")) == len(scripted.SITUATIONS)


def test_the_command_on_bad_input_exits_2(tmp_path):
    taken = tmp_path / "taken"
    taken.mkdir()
    (taken / "inspect.md").write_text("an earlier inspection")
    for arguments, message in (
        (["oracle", "--out", str(taken)], f"--out {str(taken)!r} exists: use --force to replace it"),
        ([str(tmp_path)], "expected a run directory with manifest.json"),
        (["oracle", "--out", str(tmp_path / "out"), "--robots", "0"], "--robots=0"),
        (["oracle", "--out", str(tmp_path / "out"), "--epsilon", "2"], "epsilon=2.0"),
    ):
        done = subprocess.run(
            [sys.executable, "-m", "khepera_emo.cli", "inspect", *arguments], capture_output=True, text=True
        )
        assert done.returncode == 2 and message in done.stderr, (arguments, done.stderr)


def test_the_emotion_statistic_breaks_down_by_dominant_emotion_and_adds_up():
    result = inspection.inspect_run("random", **SMALL)
    sources = result.emotion_sources
    assert list(sources.dominant) == ["happiness", "sadness", "fear", "anger", "neutral"]
    assert sources.share.sum() == pytest.approx(1.0)
    valence = np.array([1.0, -1.0, -1.0, -1.0])
    np.testing.assert_allclose(sources.contribution[:4], sources.share[:4] * valence * sources.intensity[:4])
    assert sources.contribution.iloc[4] == 0.0  # neutral: R_e = 0
    # The same robots through the runner: the statistic the report's Table 4 gives, to rounding.
    from khepera_emo.runs.trial import run_batch

    periods = run_batch(["random"] * SMALL["robots"], SMALL["steps"], SMALL["steps"], SMALL["seed"]).periods
    assert sources.contribution.sum() == pytest.approx(periods.emotion.mean(), abs=1e-12)
    assert "share of steps × valence × mean intensity" in inspection.markdown(
        result, inspection.situation_table(result), inspection.return_table(result)
    )


def test_an_unfinished_run_is_inspected_from_its_checkpoints(tmp_path):
    from processes import kill_when_written

    killed = tmp_path / "killed"
    arguments = ["--preset", "tiny", "--controllers", "emotional", "--steps", "3000", "--period", "100"]
    kill_when_written(["experiment", *arguments, "--workers", "1", "--out", str(killed)], killed, "checkpoints/000.npz")
    assert not (killed / "networks.npz").exists() and not list((killed / "parts").glob("*.npz"))
    result = inspection.inspect_run(killed, robots=1, steps=300, seed=3)
    assert "(emotional, 1 trials)" in result.source
    assert np.isfinite(result.triggers[[f"q_{b}" for b in BEHAVIOURS]].to_numpy()).all()
    # The networks' step is the checkpoint's own (its saved TrialBatch.step), said in inspect.md.
    from khepera_emo.runs import checkpoint

    tree, _ = checkpoint.read(killed / "checkpoints" / "000.npz")
    saved_at = tree["items"]["step"]
    assert 0 < saved_at < 3000 and result.checkpoint_steps == (saved_at,) and result.planned_steps == 3000
    written = (inspection.write_inspection(result, tmp_path / "inspect") / "inspect.md").read_text()
    said = f"Networks from the checkpoints at step {saved_at:,} of 3,000 (unfinished run)."
    assert result.networks_from == said and said in written
    mixed = dataclasses.replace(result, checkpoint_steps=(300, 1_200, 2_500), finished_trials=2)
    assert mixed.networks_from == (
        "Networks from the checkpoints at steps 300, 1,200 and 2,500 of 3,000 (unfinished run; 2 trials' from "
        "finished batches)."
    )


def test_the_default_out_is_under_runs_and_an_existing_one_needs_force(trained_run, tmp_path, monkeypatch):  # noqa: F811
    """`inspect SOURCE` writes runs/inspect-NAME (NAME: the run directory's or the coordinator's name), never into
    SOURCE (a committed run directory), and refuses to write over an earlier inspection without --force."""
    from typer.testing import CliRunner

    from khepera_emo.cli import app

    runner = CliRunner()
    monkeypatch.chdir(tmp_path)
    small = ["--robots", "1", "--steps", "300", "--seed", "2"]
    before = sorted(p.name for p in trained_run.iterdir())
    done = runner.invoke(app, ["inspect", str(trained_run), *small])
    assert done.exit_code == 0, done.output
    written = (tmp_path / "runs" / f"inspect-{trained_run.name}" / "inspect.md").read_text()
    assert "Networks from the checkpoints" not in written  # a finished run's networks are its final ones
    assert sorted(p.name for p in trained_run.iterdir()) == before  # nothing written into the source
    first = runner.invoke(app, ["inspect", "oracle", *small])
    written = tmp_path / "runs" / "inspect-oracle" / "inspect.md"
    assert first.exit_code == 0 and written.is_file(), first.output
    written.write_text("kept")
    again = runner.invoke(app, ["inspect", "oracle", *small])
    assert again.exit_code == 2 and "runs/inspect-oracle' exists: use --force to replace it" in again.output
    assert written.read_text() == "kept"
    forced = runner.invoke(app, ["inspect", "oracle", *small, "--force"])
    assert forced.exit_code == 0 and written.read_text().startswith("#"), forced.output


def test_a_run_directorys_inspection_takes_no_scripted_coordinators_options(tmp_path):
    from typer.testing import CliRunner

    from khepera_emo.cli import app

    assert inspection.check_sources_options("oracle", overrides=True, learner=True, world=True)
    assert not inspection.check_sources_options(tmp_path, overrides=False, learner=False, world=False)
    with pytest.raises(ValueError, match=r"^set, world: a run directory's own configs, learner and world are used"):
        inspection.check_sources_options(tmp_path, overrides=True, learner=False, world=True)
    result = CliRunner().invoke(app, ["inspect", str(tmp_path), "--learner", "paper-literal"])
    assert result.exit_code == 2 and "--learner: a run directory's own configs" in result.output


def test_an_inspection_is_prepared_before_any_robot_runs(tmp_path, monkeypatch):
    """`prepare_inspection`'s rules: the counts, the learner and the world checked, the options a source takes, the
    directory (runs/inspect-NAME unless told; refused when it holds something, cleared with force), and a scripted
    coordinator's configs from its learner, world and overrides."""
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match=r"^--robots=0 --steps=1 --seed=0: expected robots and steps >= 1, a seed"):
        inspection.prepare_inspection("oracle", robots=0, steps=1, seed=0)
    with pytest.raises(ValueError, match=r"^--robots=1 --steps=1 --seed=-1: "):
        inspection.prepare_inspection("oracle", robots=1, steps=1, seed=-1)
    with pytest.raises(ValueError, match=r"^set, learner: a run directory's own configs"):
        inspection.prepare_inspection(tmp_path, overrides=["world.c_idle=0.001"], learner="paper-literal")
    with pytest.raises(ValueError, match=r"^world='nope': expected one of default"):
        inspection.prepare_inspection("oracle", world="nope")
    with pytest.raises(ValueError, match=r"^learner='nope': expected one of"):
        inspection.prepare_inspection("oracle", learner="nope")
    plan = inspection.prepare_inspection(
        "random", robots=2, steps=300, seed=4, overrides=["world.c_idle=0.001"], learner="paper-literal"
    )
    assert (plan.source, plan.name, plan.out) == ("random", "random", pathlib.Path("runs/inspect-random"))
    assert (plan.robots, plan.steps, plan.seed) == (2, 300, 4)
    assert plan.setup.world.c_idle == 0.001
    assert plan.setup.controller == Setup.resolve((), "paper-literal", "default").controller
    run = tmp_path / "some-run"
    run.mkdir()
    plan = inspection.prepare_inspection(str(run))
    assert plan.source == run and plan.name == "some-run" and plan.out == pathlib.Path("runs/inspect-some-run")
    held = tmp_path / "held"
    held.mkdir()
    (held / "inspect.md").write_text("kept")
    with pytest.raises(FileExistsError, match=r"held' exists: use --force to replace it"):
        inspection.prepare_inspection("oracle", held)
    assert (held / "inspect.md").read_text() == "kept"
    assert inspection.prepare_inspection("oracle", held, force=True).out == held and not any(held.iterdir())


def test_a_prepared_inspection_runs_and_writes_its_directory(tmp_path):
    plan = inspection.prepare_inspection("oracle", tmp_path / "out", robots=1, steps=300, seed=2)
    done: list[int] = []
    written = inspection.run_inspection(plan, command="khepera-emo inspect oracle", progress=done.append)
    assert written == tmp_path / "out" and sum(done) == 300
    assert "khepera-emo inspect oracle" in (written / "inspect.md").read_text()
    with pytest.raises(ValueError, match=r"^epsilon=2: expected a share in \[0, 1\]"):
        inspection.run_inspection(plan, epsilon=2)
