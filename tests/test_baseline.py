"""`khepera-emo baseline`: Stable-Baselines3 agents on Coordinate-v0, with the runner's per-period statistics."""

from __future__ import annotations

import json
import sys

import pandas as pd
import pytest
from processes import kill_when_written, still_running
from typer.testing import CliRunner

pytest.importorskip("stable_baselines3", reason="the gym extra is not installed")

from khepera_emo.cli import app  # noqa: E402
from khepera_emo.gym import baseline  # noqa: E402
from khepera_emo.runs.trial import run_batch  # noqa: E402

runner = CliRunner()


@pytest.mark.parametrize("steps", [20_000, 500_000, 3_000_000])
def test_hyperparameters_scale_with_the_budget(steps):
    """Enough target updates, rollouts and exploration within the budget's expected decisions."""
    decisions = baseline.DECISIONS_PER_STEP * steps
    dqn = baseline.scaled_hyperparameters("dqn", steps)
    assert decisions / dqn["target_update_interval"] >= 20  # SB3's default 10,000 gives < 1 at 500,000 steps
    assert dqn["buffer_size"] >= decisions and dqn["learning_starts"] <= decisions / 5
    explored = dqn["exploration_fraction"] * steps  # the trainer's cap on decisions is `steps`
    assert explored == pytest.approx(baseline.EXPLORATION_SHARE * decisions)
    ppo = baseline.scaled_hyperparameters("ppo", steps)
    assert decisions / ppo["n_steps"] >= 10 and ppo["n_steps"] % ppo["batch_size"] == 0
    assert dqn["gamma"] == ppo["gamma"] == 0.9  # the paper's discount


def test_trial_seeds_are_distinct_across_trials_and_runs():
    seeds = {baseline.trial_seed(seed, trial) for seed in range(3) for trial in range(5)}
    assert len(seeds) == 15 and all(0 <= s < 2**32 for s in seeds)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--algo", "sac"], "--algo='sac': expected one of dqn, ppo"),
        (["--algo", "dqn", "--steps", "1000", "--period", "300"], "period=300: expected a multiple of 100"),
        (["--algo", "dqn", "--perception", "smell"], "perception='smell': expected one of feelings, sensations"),
        (["--algo", "ppo", "--reinforcement", "pain"], "reinforcement='pain': expected one of emotion, sensation"),
        (["--algo", "dqn", "--trials", "0"], "trials=0: expected an integer >= 1"),
        (["--algo", "dqn", "--seed", "-1"], "seed=-1: expected a non-negative integer"),
        (["--algo", "dqn", "--workers", "-1"], "--workers=-1: expected an integer >= 0"),
    ],
)
def test_bad_input_is_named(arguments, message, tmp_path):
    result = runner.invoke(app, ["baseline", *arguments, "--out", str(tmp_path / "run")])
    assert result.exit_code == 2
    assert message in result.output


def test_missing_extra_names_it(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # None in sys.modules makes the import fail
    result = runner.invoke(app, ["baseline", "--algo", "dqn", "--out", str(tmp_path / "run")])
    assert result.exit_code == 2
    assert 'pip install "khepera-emo[gym]"' in result.output


def test_resume_refuses_what_is_not_a_baseline(tmp_path):
    (tmp_path / "manifest.json").write_text(json.dumps({"state": "running", "config": {}}))
    result = runner.invoke(app, ["baseline", "--algo", "dqn", "--resume", str(tmp_path)])
    assert result.exit_code == 2 and "expected a baseline run" in result.output


@pytest.mark.slow  # ≈ 1 min on idle cores: training in spawned workers twice, and two trials
def test_a_tiny_baseline_writes_the_runner_columns_resumes_exactly_and_reports_beside_a_trial(tmp_path):
    out = tmp_path / "sb3-dqn"
    arguments = ["baseline", "--algo", "dqn", "--steps", "2000", "--period", "1000", "--trials", "2"]
    result = runner.invoke(app, [*arguments, "--seed", "3", "--workers", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["state"] == "finished" and manifest["hyperparameters"] == baseline.scaled_hyperparameters(
        "dqn", 2000
    )
    assert manifest["command"].startswith("khepera-emo baseline --algo=dqn --steps=2000 --seed=3")
    periods = pd.read_csv(out / "periods.csv")
    assert list(periods.trial) == [0, 0, 1, 1] and list(periods.period) == [1, 2, 1, 2]
    assert set(periods.controller) == {"sb3-dqn"}
    runner_columns = list(run_batch(["random"], 1000, 1000, seed=3).periods.columns)
    assert list(periods.columns) == runner_columns
    selections = periods.filter(like="selections_").sum(axis=1).groupby(periods.trial).sum()
    assert (selections > 0).all()  # every trial made decisions (a period may hold none: one long run)
    assert all((out / "models" / f"trial-{k}.zip").stat().st_size > 0 for k in range(2))

    # A killed run resumes with the trials it had not finished, and the same seed gives the same trial.
    (out / "parts" / "trial-1.csv").unlink()
    (out / "periods.csv").unlink()
    manifest["state"] = "running"
    (out / "manifest.json").write_text(json.dumps(manifest))
    result = runner.invoke(app, ["baseline", "--algo", "dqn", "--resume", str(out), "--workers", "1"])
    assert result.exit_code == 0, result.output
    pd.testing.assert_frame_equal(pd.read_csv(out / "periods.csv"), periods)
    # A resume under other code is refused by name, and goes on only when told to.
    manifest = json.loads((out / "manifest.json").read_text())
    (out / "manifest.json").write_text(json.dumps(dict(manifest, state="running", code_hash="f" * 64)))
    result = runner.invoke(app, ["baseline", "--algo", "dqn", "--resume", str(out)])
    assert result.exit_code == 2 and "code hash" in result.output and "--allow-code-change" in result.output
    result = runner.invoke(app, ["baseline", "--algo", "dqn", "--resume", str(out), "--allow-code-change"])
    assert result.exit_code == 0, result.output
    assert "resumed_with_changes" in json.loads((out / "manifest.json").read_text())

    trial = tmp_path / "random"
    result = runner.invoke(
        app, ["trial", "--controller", "random", "--steps", "2000", "--period", "1000", "--out", str(trial)]
    )
    assert result.exit_code == 0, result.output
    result = runner.invoke(app, ["report", str(out), "--beside", str(trial)])
    assert result.exit_code == 0, result.output
    table = pd.read_csv(out / "table4.csv")
    assert list(table.controller) == ["sb3-dqn", "random"]
    assert "beside random" in (out / "table4.md").read_text()

    # A run of another shape is refused by name.
    other = tmp_path / "short"
    runner.invoke(app, ["trial", "--controller", "random", "--steps", "1000", "--period", "1000", "--out", str(other)])
    result = runner.invoke(app, ["report", str(out), "--beside", str(other)])
    assert result.exit_code == 2 and "1 periods" in result.output


@pytest.mark.slow
@pytest.mark.parametrize("algo", baseline.ALGORITHMS)
def test_a_few_hundred_decisions_train_and_save_a_loadable_agent(algo, tmp_path):
    """The issue's check: a few hundred decisions of training, the files, and an agent that loads and acts."""
    from stable_baselines3 import DQN, PPO

    out, steps, period = tmp_path / algo, 75_000, 25_000  # ≈ 0.4 % of steps trigger: ≈ 300 decisions
    arguments = ["--steps", str(steps), "--period", str(period), "--trials", "1", "--out", str(out)]
    result = runner.invoke(app, ["baseline", "--algo", algo, *arguments])
    assert result.exit_code == 0, result.output
    periods = pd.read_csv(out / "periods.csv")
    assert len(periods) == steps // period
    decisions = periods.filter(like="selections_").to_numpy().sum()
    assert decisions >= 200
    assert periods.events_pct.sum() * period / 100 == pytest.approx(decisions, abs=3)  # a selection per trigger
    agent = (DQN if algo == "dqn" else PPO).load(out / "models" / "trial-0.zip", device="cpu")
    action, _ = agent.predict(periods.iloc[0][["energy"] * 8].to_numpy(dtype=float), deterministic=True)
    assert 0 <= int(action) < 3


# The smallest run of each level the tests make (two periods a trial): DQN choosing behaviours, and PPO at the wheels,
# whose steps must be a multiple of both its rollout (256) and a period (a multiple of 100).
SMALLEST = {
    "decisions": ["--algo", "dqn", "--steps", "2000", "--period", "1000"],
    "wheels": ["--algo", "ppo", "--level", "wheels", "--steps", "6400", "--period", "3200", "--robots", "2"],
}


@pytest.mark.slow  # decisions ≈ 0.5–1 min, wheels 1–2.5 min on a busy core: three runs, each trial in a spawned worker
@pytest.mark.parametrize("level", list(SMALLEST))
def test_a_baseline_killed_after_its_first_trial_resumes_to_an_uninterrupted_runs_periods(level, tmp_path):
    """SIGKILL once the first trial's part is written, while the second trains in the run's worker: the worker
    stops, writing nothing more; the resume trains the second trial only; the periods are an uninterrupted run's.

    Equal byte for byte, not within a tolerance: every trial trains in a freshly spawned worker on one torch thread
    from its own seed (`trial_seed`), so SB3's training repeats exactly from one process to another (as the resumes
    of `test_a_tiny_baseline_writes_the_runner_columns_resumes_exactly_and_reports_beside_a_trial` find too).
    """
    arguments = ["baseline", *SMALLEST[level], "--trials", "2", "--seed", "3", "--workers", "1"]
    killed = tmp_path / "killed"
    killed_at, workers = kill_when_written([*arguments, "--out", str(killed)], killed, "parts/trial-0.csv")
    assert workers, "the run had started no worker processes"
    assert not still_running(workers, timeout=60), "worker processes still run after the run was killed"
    # A write that began just before the kill may end just after it; none may begin later.
    late = {path.name: path.stat().st_mtime - killed_at for path in killed.glob("*/trial-1.*")}
    assert all(delay < 2.0 for delay in late.values()), f"trial 1 written after the kill (s after it): {late}"
    assert json.loads((killed / "manifest.json").read_text())["state"] == "running"
    first = (killed / "parts" / "trial-0.csv").stat().st_mtime_ns
    algo = SMALLEST[level][1]
    result = runner.invoke(app, ["baseline", "--algo", algo, "--resume", str(killed), "--workers", "1"])
    assert result.exit_code == 0, result.output
    assert (killed / "parts" / "trial-0.csv").stat().st_mtime_ns == first  # the finished trial is not trained again
    whole = tmp_path / "whole"
    result = runner.invoke(app, [*arguments, "--out", str(whole)])
    assert result.exit_code == 0, result.output
    assert json.loads((killed / "manifest.json").read_text())["state"] == "finished"
    assert (killed / "periods.csv").read_bytes() == (whole / "periods.csv").read_bytes()
