"""The fit of the free constants to the paper's emotional row (`runs/fit.py`): its objective, its constraints, and a
study that resumes from its SQLite storage."""

from __future__ import annotations

import dataclasses
import json
import pathlib

import pandas as pd
import pytest
from processes import kill_when_written, running, still_running
from typer.testing import CliRunner

from khepera_emo.analysis import fit_report
from khepera_emo.cli import app
from khepera_emo.runs import fit
from khepera_emo.runs import paper_table as the_paper
from khepera_emo.runs.periods import default_period

TINY = fit.FitSettings(
    constants=("behaviour.wall_speed", "world.c_motor"),
    trials=2,
    steps=1_000,
    prune_at=500,
    budget_robots=1,
    budget_steps=300,
)


@pytest.fixture
def feasible(monkeypatch):
    """TINY's food budget (1 robot, 300 steps) measures almost no yield, so three lamps never feed a robot and SPEC
    §2 rejects every candidate: the real budget runs, and its margins are set feasible."""
    measure = fit.food_budget

    def feasible_budget(values, settings):
        return {**measure(values, settings), "one_lamp_short": 0.5, "three_lamps_over": 0.5}

    monkeypatch.setattr(fit, "food_budget", feasible_budget)


# A candidate's statistics at the paper's emotional row, for tests that need a run without running one.
PAPER_LIKE = {**{name: mean for name, (mean, _) in fit.PAPER_ROW.items()}, "deaths": 0.0}


def test_the_distance_is_zero_at_the_papers_row_and_counts_errors_in_cis():
    paper = {s: mean for s, (mean, _) in fit.PAPER_ROW.items()}
    assert fit.distance(paper) == 0.0
    one_off = {**paper, "energy": paper["energy"] + 0.01}  # one CI off in one of five statistics
    assert fit.distance(one_off) == pytest.approx((1 / 5) ** 0.5)
    assert fit.errors(one_off)["energy"] == pytest.approx(1.0)
    assert fit.scales()["events_pct"] == the_paper.FLOORS["events_pct"]  # the paper prints 0.5 ± 0.0


def test_bad_settings_are_named():
    with pytest.raises(ValueError, match="expected a free constant"):
        fit.FitSettings(constants=("world.c_idle",))
    with pytest.raises(ValueError, match="prune_at=1000"):
        fit.FitSettings(constants=("world.c_motor",), steps=1_000, prune_at=1_000)
    with pytest.raises(ValueError, match="constants=()"):
        fit.FitSettings(constants=())
    with pytest.raises(ValueError, match="seed=-1: expected a non-negative integer"):
        fit.FitSettings(constants=("world.c_motor",), seed=-1)


def test_a_fit_runs_its_candidates_keeps_them_and_resumes_from_its_storage(tmp_path, feasible):
    study = fit.run_fit(tmp_path, candidates=2, settings=TINY)
    finished = [t for t in study.trials if t.state.is_finished()]
    assert len(finished) == 2 and (tmp_path / "study.db").is_file()
    for trial in finished:
        assert set(trial.params) == set(TINY.constants)
        assert 0.2 <= trial.params["behaviour.wall_speed"] <= 1.0
        assert {"one_lamp_short", "three_lamps_over"} <= set(trial.user_attrs["budget"])
        assert set(trial.constraints) == {"one_lamp", "three_lamps"}
    assert json.loads((tmp_path / fit.SETTINGS_FILE).read_text())["constants"] == list(TINY.constants)
    # Resumed without settings: the recorded ones; one more candidate, the first two kept.
    resumed = fit.run_fit(tmp_path, candidates=3)
    assert [t.number for t in resumed.trials if t.state.is_finished()][:2] == [t.number for t in finished]
    assert len([t for t in resumed.trials if t.state.is_finished()]) == 3
    with pytest.raises(ValueError, match="a fit with other settings is there"):
        fit.open_study(tmp_path, fit.FitSettings(constants=("world.c_motor",), steps=1_000, prune_at=500))


def test_a_fit_resumed_at_once_after_its_process_died_reruns_the_candidate_it_left_running(tmp_path, feasible):
    """A fit killed mid-candidate leaves it RUNNING, its heartbeat fresh for the grace period (4 minutes): resumed at
    once, the fit must run it again, not count it as running and end one short."""
    import os
    import socket
    import subprocess
    import sys

    import optuna

    fit.run_fit(tmp_path, candidates=1, settings=TINY)
    study, _ = fit.open_study(tmp_path)
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()  # a process id that has exited: the killed fit's
    distributions = _distributions()
    left = _ask(study, distributions)
    left.set_user_attr("runner", {"host": socket.gethostname(), "pid": gone.pid})
    assert fit.candidate_counts(study) == {"ran": 1, "rejected": 0, "running": 1}

    resumed = fit.run_fit(tmp_path, candidates=2)
    states = {t.number: t.state for t in resumed.trials}
    assert states[left.number] == optuna.trial.TrialState.FAIL
    rerun = [t for t in resumed.trials if t.system_attrs.get("failed_trial") == left.number]
    assert len(rerun) == 1 and rerun[0].state.is_finished() and rerun[0].params == left.params
    assert fit.candidate_counts(resumed) == {"ran": 2, "rejected": 0, "running": 0}
    # A candidate of a live process (this one) is left to the heartbeat.
    alive = _ask(resumed, distributions)
    alive.set_user_attr("runner", {"host": socket.gethostname(), "pid": os.getpid()})
    assert fit.reclaim_dead_candidates(resumed) == []


# TINY at a scale where a candidate's second half (after its checkpoint at prune_at) outlasts the wait for a kill.
KILLED = dataclasses.replace(TINY, steps=6_000, prune_at=3_000)
STARTS = ({"behaviour.wall_speed": 0.5, "world.c_motor": 1e-4}, {"behaviour.wall_speed": 0.8, "world.c_motor": 5e-5})


def _started_fit(directory):
    """A new fit of KILLED in `directory` whose first two candidates wait, enqueued with their values (STARTS) and a
    feasible food budget."""
    study, _ = fit.open_study(directory, KILLED)
    for values in STARTS:
        study.enqueue_trial(values, user_attrs={"budget": {"one_lamp_short": 0.5, "three_lamps_over": 0.5}})


def _candidate_periods(directory) -> dict[str, bytes]:
    """Each finished candidate's candidates/NNNN.csv, by its values (a retried candidate has a number of its own)."""
    import optuna

    study, _ = fit.open_study(directory)
    finished = study.get_trials(states=(optuna.trial.TrialState.COMPLETE,))
    return {
        json.dumps(t.params, sort_keys=True): (directory / "candidates" / f"{t.number:04d}.csv").read_bytes()
        for t in finished
    }


@pytest.mark.slow  # ≈ 20–40 s (one worker), ≈ 1 min (two) on a busy core: the killed fit, its resume, a whole fit
@pytest.mark.parametrize("workers", [1, 2])
def test_a_fit_killed_mid_candidate_resumes_to_an_uninterrupted_fits_candidates(workers, tmp_path):
    """`khepera-emo fit` SIGKILLed at a candidate's checkpoint and resumed at once (the same command, within the
    heartbeat's grace): each candidate the kill cut off runs again as Optuna's retry of it (from its checkpoint,
    which the retry shares: `candidate_key`), none that had finished runs again, the fit ends with the two
    candidates wanted and none RUNNING, and each candidate's periods (candidates/NNNN.csv) are byte for byte those
    of an uninterrupted fit's.

    One worker runs the candidates in the fit's own process; it is killed at the second's checkpoint, the first
    finished. Two are spawned workers, a candidate each, killed at the first checkpoint either writes: they must
    stop by themselves (`pool`), and the candidates they leave RUNNING, their processes gone (zombies, maybe, until
    init reaps them), must be reclaimed.

    What is compared: each fit's finished candidates, by their values (a retry has a number of its own). Both fits
    start from the same two candidates, enqueued with their values and a feasible food budget in their user
    attributes, as a retried candidate carries its own: TINY's budget (1 robot, 300 steps) rejects every world, and
    the `feasible` fixture cannot reach a process of its own. TPE then samples none, and a retry keeps its
    candidate's values, so every candidate of one fit has its counterpart in the other.
    """
    import optuna

    states = optuna.trial.TrialState
    killed, whole = tmp_path / "killed", tmp_path / "whole"
    for directory in (killed, whole):
        _started_fit(directory)
    command = ["fit", "--candidates", "2", "--workers", str(workers), "--out"]
    cut_off = f"candidates/{fit.candidate_key(STARTS[1], KILLED)}.npz" if workers == 1 else "candidates/*.npz"
    _, started = kill_when_written([*command, str(killed)], killed, cut_off)
    assert not still_running(started, timeout=60), "the fit's workers still run after it was killed"
    study, _ = fit.open_study(killed)
    at_kill = {t.number: t.state for t in study.trials}
    if workers == 1:
        assert list(at_kill.values()) == [states.COMPLETE, states.RUNNING]
    cut = [number for number, state in at_kill.items() if state == states.RUNNING]
    assert cut, "the kill cut off no candidate"
    written = {
        n: (killed / "candidates" / f"{n:04d}.csv").stat().st_mtime_ns for n, s in at_kill.items() if s.is_finished()
    }

    for directory in (killed, whole):
        result = CliRunner().invoke(app, [*command, str(directory)])
        assert result.exit_code == 0, result.output
    study, _ = fit.open_study(killed)
    assert fit.candidate_counts(study) == {"ran": 2, "rejected": 0, "running": 0}
    assert [t.number for t in study.trials if t.state == states.FAIL] == cut
    for number in cut:
        retries = [t for t in study.trials if t.system_attrs.get("failed_trial") == number]
        assert [(t.state, t.params) for t in retries] == [(states.COMPLETE, study.trials[number].params)]
    # A candidate finished before the kill did not run again; no checkpoint outlives its candidate.
    assert {n: (killed / "candidates" / f"{n:04d}.csv").stat().st_mtime_ns for n in written} == written
    assert not list(killed.glob("candidates/*.npz"))
    periods = _candidate_periods(killed)
    assert len(periods) == 2 and periods == _candidate_periods(whole)


@pytest.mark.slow  # ≈ 30 s: the killed packed fit, its resume, a whole one
def test_a_packed_fit_killed_mid_pack_resumes_to_an_uninterrupted_fits_candidates(tmp_path, monkeypatch):
    """A fit that runs its two candidates as one pack (pack = 2), SIGKILLed at the pack's checkpoint and resumed at
    once: both candidates are reclaimed and retried with their values, asked again together, and their pack resumes
    from its checkpoint (keyed by the candidates' values); the fit ends with the two candidates, none RUNNING, each
    one's periods byte for byte those of an uninterrupted packed fit's."""
    import optuna

    states = optuna.trial.TrialState
    killed, whole = tmp_path / "killed", tmp_path / "whole"
    for directory in (killed, whole):
        study, _ = fit.open_study(directory, dataclasses.replace(KILLED, pack=2))
        for values in STARTS:
            study.enqueue_trial(values, user_attrs={"budget": {"one_lamp_short": 0.5, "three_lamps_over": 0.5}})
    command = ["fit", "--candidates", "2", "--out"]
    _, started = kill_when_written([*command, str(killed)], killed, "candidates/pack-*.npz")
    assert not still_running(started, timeout=60), "the fit still runs after it was killed"
    study, _ = fit.open_study(killed)
    assert [t.state for t in study.trials] == [states.RUNNING, states.RUNNING]
    checkpoint = next(killed.glob("candidates/pack-*.npz"))
    from khepera_emo.runs import checkpoint as checkpoints

    restored, restore = [], checkpoints.restore
    monkeypatch.setattr(checkpoints, "restore", lambda path, fresh: restored.append(path) or restore(path, fresh))
    for directory in (killed, whole):
        result = CliRunner().invoke(app, [*command, str(directory)])
        assert result.exit_code == 0, result.output
    assert restored == [checkpoint], "the resumed pack did not start from its checkpoint"
    study, _ = fit.open_study(killed)
    assert fit.candidate_counts(study) == {"ran": 2, "rejected": 0, "running": 0}
    assert [t.state for t in study.trials[:2]] == [states.FAIL, states.FAIL]
    assert not checkpoint.exists() and not list(killed.glob("candidates/*.npz"))
    periods = _candidate_periods(killed)
    assert len(periods) == 2 and periods == _candidate_periods(whole)


def test_the_workers_of_a_fit_take_a_waiting_candidate_one_at_a_time(tmp_path):
    """A worker takes a waiting candidate (an enqueued start, or a retry) only while it holds the fit's lock, so two
    workers never both take it (on SQLite they could: optuna/optuna#4621). While another holder keeps the lock, a
    worker's take (what `Study.ask` calls first) waits; once it is released, the worker takes the candidate."""
    import fcntl
    import threading

    _started_fit(tmp_path)
    study, _ = fit.open_study(tmp_path, worker=0)
    taken = []
    with open(tmp_path / fit.POP_LOCK, "a") as held:
        fcntl.flock(held, fcntl.LOCK_EX)  # another worker, taking a candidate
        asking = threading.Thread(target=lambda: taken.append(study._pop_waiting_trial_id()))
        asking.start()
        asking.join(timeout=1.0)
        assert asking.is_alive() and not taken, "the worker took a candidate while another held the lock"
    asking.join(timeout=30)
    assert len(taken) == 1 and study._storage.get_trial(taken[0]).system_attrs["fixed_params"] == STARTS[0]


def test_a_candidate_whose_process_exited_but_is_not_reaped_yet_is_reclaimed(tmp_path):
    """A killed fit's spawned worker is a zombie until init reaps it, which some inits (a container's) do late or
    never: its candidate is dead all the same, and a resume must reclaim it, not leave it to the heartbeat."""
    import socket
    import subprocess
    import sys
    import time

    study, _ = fit.open_study(tmp_path, TINY)
    left = _ask(study, _distributions())
    zombie = subprocess.Popen([sys.executable, "-c", "pass"])  # not waited for until the end: a zombie once it exits
    try:
        while running(zombie.pid):
            time.sleep(0.05)
        assert pathlib.Path(f"/proc/{zombie.pid}").exists(), "the exited process was reaped: no zombie to test"
        left.set_user_attr("runner", {"host": socket.gethostname(), "pid": zombie.pid})
        assert fit.reclaim_dead_candidates(study) == [left.number]
    finally:
        zombie.wait()


def _distributions():
    """TINY's constants as Optuna distributions, for candidates started by hand (`_ask`)."""
    import optuna

    return {c: optuna.distributions.FloatDistribution(*_range(c), log=c == "world.c_motor") for c in TINY.constants}


def _ask(study, distributions):
    """A candidate started by hand, as a fit's worker starts one (Optuna warns that a heartbeat wants optimize)."""
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "Heartbeat of storage is supposed to be used with Study.optimize")
        return study.ask(distributions)


def _range(key: str) -> tuple[float, float]:
    from khepera_emo.worlds import free_constant

    constant = free_constant(key)
    return constant.low, constant.high


@pytest.mark.parametrize("candidates", [0, -1, 2.5])
def test_a_fit_of_no_candidates_is_refused(tmp_path, candidates):
    with pytest.raises(ValueError, match=f"candidates={candidates!r}: expected an integer >= 1"):
        fit.run_fit(tmp_path, candidates=candidates, settings=TINY)
    assert not (tmp_path / fit.SETTINGS_FILE).exists()


def test_the_constraints_are_the_food_budgets_two_conditions():
    # Feasible on the first (one lamp is 20 % short of feeding), not on the second (three are 10 % short).
    assert fit.constraints({"one_lamp_short": 0.2, "three_lamps_over": -0.1}) == {"one_lamp": -0.2, "three_lamps": 0.1}


def test_the_fitted_world_is_the_base_and_the_best_candidates_constants(tmp_path, monkeypatch):
    study = fit.run_fit(tmp_path, candidates=2, settings=TINY)
    feasible = {t.number for t in study.trials if t.state.is_finished()}
    monkeypatch.setattr(fit, "best_fits", lambda s, count: _best(s, feasible))
    world = fit.fitted_world(tmp_path)
    assert world["emotion.hunger_shape"] == "power"
    assert set(world) == {"emotion.hunger_shape", *TINY.constants}
    with pytest.raises(ValueError, match="no feasible finished candidate 99"):
        fit.fitted_world(tmp_path, candidate=99)


def _best(study, numbers):
    import pandas as pd

    rows = [{"candidate": t.number, "distance": t.value} for t in study.trials if t.number in numbers]
    return pd.DataFrame(rows).sort_values("distance").reset_index(drop=True)


def test_a_candidate_cut_off_resumes_from_its_checkpoint_bit_for_bit(tmp_path, monkeypatch):
    from khepera_emo.runs import checkpoint

    values = {"behaviour.wall_speed": 0.5, "world.c_motor": 1e-4}
    monkeypatch.setattr(fit, "CHECKPOINT_STEPS", 200)
    whole, whole_periods = fit.evaluate(values, TINY)
    saved, original = tmp_path / "candidate.npz", checkpoint.save

    def save_then_die(batch, path):
        original(batch, path)
        if batch.step == 600:
            raise KeyboardInterrupt  # a fit killed just after the candidate's third checkpoint

    monkeypatch.setattr(checkpoint, "save", save_then_die)
    with pytest.raises(KeyboardInterrupt):
        fit.evaluate(values, TINY, checkpoint_to=saved)
    assert saved.exists()
    monkeypatch.setattr(checkpoint, "save", original)
    reported = []
    resumed, resumed_periods = fit.evaluate(values, TINY, lambda d, step: reported.append(step), checkpoint_to=saved)
    assert resumed == whole and resumed_periods.equals(whole_periods)
    assert reported == [TINY.prune_at]  # resumed past prune_at, the retried candidate is still judged there
    assert not saved.exists()  # removed once the candidate is finished


def test_a_pruned_candidate_leaves_no_checkpoint(tmp_path):
    class PrunedError(Exception):
        pass

    def prune(distance, step):
        raise PrunedError

    saved = tmp_path / "candidate.npz"
    with pytest.raises(PrunedError):
        fit.evaluate({"behaviour.wall_speed": 0.5, "world.c_motor": 1e-4}, TINY, prune, checkpoint_to=saved)
    assert not saved.exists()


def test_a_retried_candidate_shares_the_key_of_its_values():
    values = {"behaviour.wall_speed": 0.5, "world.c_motor": 1e-4}
    assert fit.candidate_key(values, TINY) == fit.candidate_key(dict(values), TINY)
    assert fit.candidate_key({**values, "world.c_motor": 2e-4}, TINY) != fit.candidate_key(values, TINY)


def test_a_fit_starts_from_the_screening_points_nearest_the_papers_row(tmp_path):
    import pandas as pd

    from khepera_emo.worlds import free_constant

    paper = {s: mean for s, (mean, _) in fit.PAPER_ROW.items()}
    points = pd.DataFrame(
        [
            {"point": "p000", **paper, "energy": 0.40, "unit:behaviour.wall_speed": 0.0, "unit:world.c_motor": 0.0},
            {"point": "p001", **paper, "energy": 0.62, "unit:behaviour.wall_speed": 0.5, "unit:world.c_motor": 1.0},
        ]
    )
    points.to_csv(tmp_path / "points.csv", index=False)
    starts = fit.screening_starts(tmp_path, TINY.constants, 1)
    assert [s["point"] for s in starts] == ["p001"]
    assert starts[0]["values"] == {
        "behaviour.wall_speed": free_constant("behaviour.wall_speed").value(0.5),
        "world.c_motor": free_constant("world.c_motor").high,
    }
    study = fit.run_fit(tmp_path / "fit", candidates=1, settings=TINY, starts=starts)
    first = study.trials[0]
    assert first.params == starts[0]["values"] and first.user_attrs["start"] == "p001"
    assert json.loads((tmp_path / "fit" / fit.SETTINGS_FILE).read_text())["starts"][0]["point"] == "p001"
    with pytest.raises(FileNotFoundError, match="screen --out"):
        fit.screening_starts(tmp_path / "none", TINY.constants, 1)


def test_the_report_says_how_far_the_best_fits_agree():
    import pandas as pd

    from khepera_emo.worlds import free_constant

    wall = free_constant("behaviour.wall_speed")
    best = pd.DataFrame(
        {
            "behaviour.wall_speed": [wall.value(0.2), wall.value(0.7)],
            "world.c_motor": [1e-4, 1e-4],
            **{f"ours:{s}": [m, m] for s, (m, _) in fit.PAPER_ROW.items()},
        }
    )
    best.loc[1, "ours:energy"] += 0.02  # two of the paper's CIs (0.01)
    spread = fit_report.agreement(best, TINY.constants)
    assert spread["behaviour.wall_speed"] == pytest.approx(0.5) and spread["world.c_motor"] == 0.0
    assert spread["energy"] == pytest.approx(2.0) and spread["emotion"] == 0.0
    assert "behaviour.wall_speed 50 %" in fit_report.agreement_line(best, TINY.constants)


def test_the_best_fits_predictions_run_the_papers_five_rows_in_each_fit_on_new_robots(tmp_path, monkeypatch):
    from khepera_emo.analysis import predictions
    from khepera_emo.runs import sweep

    study = fit.run_fit(tmp_path, candidates=2, settings=TINY)
    numbers = {t.number for t in study.trials if t.state.is_finished()}
    monkeypatch.setattr(fit, "best_fits", lambda s, count: _best(s, numbers).head(count))
    parsed = sweep.load_sweep(fit.write_predictions_sweep(tmp_path, count=2))
    assert parsed.experiment.controllers == (*the_paper.PAPER_TABLE4, "random", "random-interval")
    assert (parsed.experiment.trials, parsed.experiment.steps) == (TINY.trials, TINY.steps)
    assert parsed.experiment.seed == TINY.seed + 1  # robots the fit never ran
    names = [s.name for s in parsed.settings]
    assert names[0] == "baseline" and len(names) == 3
    for setting in parsed.settings[1:]:
        params = study.trials[int(setting.name.removeprefix("candidate-"))].params
        assert {k: v for k, v in setting.overrides if k in TINY.constants} == params
        assert dict(setting.overrides)["emotion.hunger_shape"] == "power"
    with pytest.raises(FileNotFoundError, match="no predictions there"):
        predictions.write_predictions(tmp_path)

    sweep.run_sweep(parsed, tmp_path / fit.PREDICTIONS_DIR, workers=1)
    text = predictions.write_predictions(tmp_path)
    table = pd.read_csv(tmp_path / "predictions.csv")
    assert set(table.controller) == set(the_paper.PAPER_TABLE4) and len(table) == 25
    assert not table[table.controller == "emotional"].held_out.any() and table.held_out.sum() == 20
    assert "today's world" in text and "emotional (fitted)" in text and "Do the fits agree" in text
    assert "The fit for the full run: candidate-" in text
    starving = pd.read_csv(tmp_path / "starvation.csv")  # every learner beside the random chooser at its triggers
    assert len(starving) == 3 * 5 and set(starving.random) == {"random", "random-interval"}
    assert "The fourth hypothesis" in text


def test_the_predictions_set_each_learners_deaths_beside_the_random_chooser_at_its_triggers():
    from khepera_emo.analysis import predictions

    def table(emotional: float, nonemotional: float, random: float, interval: float) -> pd.DataFrame:
        deaths = {"emotional": emotional, "nonemotional": nonemotional, "random": random, "random-interval": interval}
        return pd.DataFrame({"controller": list(deaths), "deaths": list(deaths.values()), "deaths_ci": 0.2})

    # Deaths per period of 20,000 steps: 2 a period is 10 per 100,000 steps.
    tables = [table(1.8, 1.0, 2.0, 2.0), table(0.4, 1.0, 2.0, 4.0)]
    starving = predictions.starvation(tables, ["candidate-0001", "today's world"], period=20_000)
    assert starving.random.tolist() == ["random", "random-interval", "random", "random-interval"]
    assert starving.deaths_per_100k.tolist() == pytest.approx([9.0, 5.0, 2.0, 5.0])
    assert starving.ratio.tolist() == pytest.approx([0.9, 0.5, 0.2, 0.25])
    lines = "\n".join(predictions.starvation_lines(starving, ["candidate-0001"]))
    assert (
        "9.0 ± 1.0 (0.90×)" in lines
        and "0.90–0.90× as often as random in the 1 fitted world(s) where random died: **supported**" in lines
    )
    # The verdict reads the fitted worlds only: today's world's 0.20× does not count, a fit's own 0.20× does.
    lines = "\n".join(predictions.starvation_lines(starving, ["candidate-0001", "today's world"]))
    assert "**not supported**: it holds in 1 of 2, and fails in today's world (0.200×)." in lines
    # Where random never died (a short run), the cell says so, and the hypothesis is not judged.
    calm = predictions.starvation([table(0.0, 0.0, 0.0, 0.0)], ["candidate-0001"], period=20_000)
    lines = "\n".join(predictions.starvation_lines(calm, ["candidate-0001"]))
    assert "0.0 ± 1.0 (random did not die)" in lines and "so these runs cannot test it" in lines
    # A world without one of the learners leaves that learner's cell empty instead of shifting the others (and its
    # random chooser's, since no learner there is judged against it).
    fewer = predictions.starvation([tables[0], tables[1].iloc[1:]], ["candidate-0001", "today's world"], 20_000)
    row = [line for line in predictions.starvation_lines(fewer, ["candidate-0001"]) if "today's world" in line][0]
    assert row == "| today's world |  | 5.0 ± 1.0 (0.25×) |  | 20.0 ± 1.0 |"
    # A predictions sweep without the random choosers (from before they were added) has no such section.
    assert predictions.starvation_lines(predictions.starvation([tables[0].iloc[:2]], ["x"], 20_000), ["x"]) == []


def test_the_spread_of_predictions_is_the_range_of_the_fits_errors_per_held_out_cell():
    from khepera_emo.analysis import predictions

    comparison = pd.DataFrame(
        {
            "controller": ["emotional", "nonemotional"],
            "statistic": ["energy", "energy"],
            "held_out": [False, True],
            "a:error": [0.0, 1.0],
            "b:error": [5.0, -0.5],
        }
    )
    spread = predictions.prediction_spread(comparison, ["a", "b"])
    assert spread.controller.tolist() == ["nonemotional"] and spread.spread.tolist() == [1.5]
    # The full run's fit is chosen on the fitted row alone: a's, though b predicts the held-out cell better.
    assert predictions.chosen_fit(comparison, ["a", "b"]) == ("a", 0.0)


def test_predictions_need_a_count_of_at_least_one(tmp_path):
    with pytest.raises(ValueError, match="count=0: expected an integer >= 1"):
        fit.predictions_sweep_text(tmp_path, count=0)


def test_the_command_line_names_a_bad_count_of_predictions_and_a_missing_fit(tmp_path):
    from typer.testing import CliRunner

    from khepera_emo.cli import app

    shown = CliRunner().invoke(app, ["fit", "--out", str(tmp_path), "--predictions", "0"])
    assert shown.exit_code != 0 and "--predictions=0: expected an integer >= 1" in shown.output
    shown = CliRunner().invoke(app, ["fit", "--out", str(tmp_path / "none"), "--predictions", "2"])
    assert shown.exit_code != 0 and "no fit there" in shown.output


def test_a_candidate_the_food_budget_rejects_ends_before_its_run(tmp_path, monkeypatch):
    import optuna

    monkeypatch.setattr(fit, "food_budget", lambda values, settings: {"one_lamp_short": -0.5, "three_lamps_over": 1})

    def no_run(*args, **kwargs):
        raise AssertionError("a rejected candidate ran")

    monkeypatch.setattr(fit, "evaluate", no_run)
    study = fit.run_fit(tmp_path, candidates=1, settings=TINY)
    # A rejected candidate does not count as one run: the fit samples on, and stops at REJECTED_PER_CANDIDATE of them.
    assert len(study.trials) == fit.REJECTED_PER_CANDIDATE
    assert fit.candidate_counts(study) == {"ran": 0, "rejected": fit.REJECTED_PER_CANDIDATE, "running": 0}
    trial = study.trials[0]
    assert trial.state == optuna.trial.TrialState.PRUNED and trial.user_attrs["rejected"]
    assert trial.constraints == {"one_lamp": 0.5, "three_lamps": -1}  # one lamp feeds a robot: infeasible
    report = fit_report.write_fit_report(tmp_path)
    assert "3 of them rejected by the food budget" in report and "a trial fit" in report  # TINY is below the scale


def test_rejected_candidates_do_not_count_toward_the_candidates_a_fit_runs(tmp_path, monkeypatch):
    # Every other candidate is rejected: a fit of 2 candidates runs 2, and rejects the ones between them.
    budgets = iter(
        [{"one_lamp_short": -0.5, "three_lamps_over": 1}, {"one_lamp_short": 0.5, "three_lamps_over": 1}] * 4
    )
    monkeypatch.setattr(fit, "food_budget", lambda values, settings: next(budgets))
    monkeypatch.setattr(fit, "evaluate", lambda values, settings, report, checkpoint_to: (PAPER_LIKE, pd.DataFrame()))
    study = fit.run_fit(tmp_path, candidates=2, settings=TINY)
    assert fit.candidate_counts(study) == {"ran": 2, "rejected": 2, "running": 0}


def test_each_worker_samples_its_own_candidates(tmp_path):
    # Workers seeded alike drew the same candidates while TPE sampled at random (candidate 5 was candidate 3 again).
    from khepera_emo.worlds import free_constant

    fit.open_study(tmp_path, TINY)
    drawn = []

    def draw(trial) -> float:
        drawn.append({key: fit._suggest(trial, free_constant(key)) for key in TINY.constants})
        return 0.0

    studies = [fit.open_study(tmp_path, worker=worker)[0] for worker in (0, 1)]  # opened together, as a fit's workers
    for study in studies:
        study.optimize(draw, n_trials=1)
    assert drawn[0] != drawn[1]
    seeds = {fit.sampler_seed_of(TINY, worker, held) for worker in (0, 1) for held in (0, 2)}
    assert len(seeds) == 4  # and a resumed fit's workers (more candidates held) draw anew


def test_the_report_says_on_which_statistics_the_best_fit_lands_and_how_near_the_others_came():
    paper = {s: mean for s, (mean, _) in fit.PAPER_ROW.items()}
    scale = fit.scales()
    rows = [
        {"candidate": 3, **{f"ours:{s}": paper[s] for s in paper}},
        {"candidate": 7, **{f"ours:{s}": paper[s] for s in paper}},
    ]
    rows[0]["ours:distance"] = paper["distance"] + 3 * scale["distance"]  # the best misses distance by 3 CIs …
    rows[1]["ours:distance"] = paper["distance"] + 1.5 * scale["distance"]  # … another comes within 1.5
    rows[0]["ours:energy"] = rows[1]["ours:energy"] = paper["energy"] + 5 * scale["energy"]  # none reaches energy
    feasible = pd.DataFrame(rows)
    line = fit_report.reach_line(feasible.iloc[0], feasible)
    assert "within 2 of the paper's CIs on 3 of 5 statistics (emotion, events_pct, collisions_pct)" in line
    assert "energy 5.0 (candidate 3)" in line and "distance 1.5 (candidate 7)" in line
    assert "No candidate tried brings energy within 2 CIs" in line


def test_a_fit_keeps_its_study_in_the_storage_it_was_started_with(tmp_path, feasible):
    elsewhere = tmp_path / "server.db"  # stands in for a database server that a cluster's nodes reach
    url = f"sqlite:///{elsewhere}"
    fit.run_fit(tmp_path / "fit", candidates=1, settings=TINY, storage=url)
    assert elsewhere.is_file() and not (tmp_path / "fit" / "study.db").exists()
    assert json.loads((tmp_path / "fit" / fit.SETTINGS_FILE).read_text())["storage"] == url
    study, _ = fit.open_study(tmp_path / "fit")  # reopened without it: the recorded storage, with its candidate
    assert len(study.trials) == 1


def test_a_retried_candidate_keeps_the_constraints_it_carries_without_a_warning(tmp_path, feasible):
    import warnings

    import optuna

    study = fit.run_fit(tmp_path, candidates=1, settings=TINY)
    cut_off = next(t for t in study.trials if t.state.is_finished())
    # What the heartbeat does to a candidate a killed fit cut off: a waiting copy, with its attributes.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        optuna.storages.RetryHeartbeatStaleTrialCallback()(study, cut_off)
    resumed = fit.run_fit(tmp_path, candidates=2)  # warnings are errors here: setting the constraints again warns
    retried = next(t for t in resumed.trials if t.number > cut_off.number and t.state.is_finished())
    assert retried.params == cut_off.params and retried.user_attrs["budget"] == cut_off.user_attrs["budget"]
    assert retried.constraints == cut_off.constraints


def test_the_report_says_whether_the_food_or_the_forager_holds_energy_back():
    paper = fit.PAPER_ROW["energy"][0]
    fed = pd.DataFrame(
        {"ours:energy": [0.53, 0.55], "oracle_energy": [0.80, 0.70], "random_energy": [0.50, 0.51]},
    )
    line = fit_report.supply_line(fed, TINY)
    assert "the fitted controller kept 0.53–0.55, the privileged oracle 0.70–0.80, random 0.50–0.51" in line
    assert f"at least the paper's {paper:g} in 2 of them" in line and "the learner's foraging" in line
    starved = fed.assign(oracle_energy=[0.60, 0.61])
    assert "the food budget caps energy" in fit_report.supply_line(starved, TINY)
    assert "in the others" in fit_report.supply_line(fed.assign(oracle_energy=[0.80, 0.61]), TINY)
    no_oracle = fed.assign(oracle_energy=float("nan"))  # a study from before the budget kept the oracle's energy
    assert fit_report.supply_line(no_oracle, TINY) == ""
    # Three worlds on a line: the learner gains 0.2 of what the oracle gains, so 0.63 needs an oracle past a battery.
    line = fit_report.follow_line(
        pd.DataFrame({"oracle_energy": [0.7, 0.8, 0.9], "ours:energy": [0.52, 0.54, 0.56]}),
    )
    assert "follows the oracle's as 0.380 + 0.20 × the oracle's (r = +1.00)" in line
    assert "would need an oracle at 1.25, more than a full battery" in line
    assert fit_report.follow_line(fed) == ""  # two worlds draw no line


def test_the_report_says_how_often_the_learner_starves_beside_the_oracle_and_random():
    period = default_period(TINY.steps)  # the learner's deaths are per robot per period
    worlds = pd.DataFrame(
        {
            "ours:deaths": [9.0 * period / 100_000, 10.0 * period / 100_000],
            "oracle_deaths_per_100k": [0.0, 2.0],
            "random_deaths_per_100k": [8.0, 12.0],
        }
    )
    line = fit_report.starvation_line(worlds, TINY)
    assert "the learner 9.0–10.0 over its last half, random 8.0–12.0 and the oracle 0.0–2.0" in line
    # Random's runs start from a full battery and undercount its deaths: the ratio is an upper bound, never "as often".
    assert "the learner dies 0.95× as often as random on the means, which overstates" in line
    assert "about as often" not in line
    fewer = worlds.assign(**{"ours:deaths": worlds["ours:deaths"] / 4})
    assert "the learner dies 0.24× as often as random" in fit_report.starvation_line(fewer, TINY)
    immortal = worlds.assign(random_deaths_per_100k=0.0)
    assert "random did not starve in its budget runs" in fit_report.starvation_line(immortal, TINY)
    assert fit_report.starvation_line(worlds.drop(columns="ours:deaths"), TINY) == ""  # an older study
    assert fit_report.starvation_line(worlds.assign(oracle_deaths_per_100k=float("nan")), TINY) == ""


def test_the_report_says_whether_two_statistics_out_of_reach_pull_against_each_other():
    paper = {s: mean for s, (mean, _) in fit.PAPER_ROW.items()}
    scale = fit.scales()
    # Errors in CIs on (energy, collisions): they rise together, so the candidate that eats most collides most.
    misses = [(-8.0, 3.0), (-3.0, 9.0), (-5.0, 5.0)]
    rows = []
    for n, (energy, collisions) in enumerate(misses):
        row = {"candidate": n, **{f"ours:{s}": paper[s] for s in paper}}
        row["ours:energy"] = paper["energy"] + energy * scale["energy"]
        row["ours:collisions_pct"] = paper["collisions_pct"] + collisions * scale["collisions_pct"]
        rows.append(row)
    feasible = pd.DataFrame(rows)
    pull = fit_report.trade_off(feasible, "energy", "collisions_pct")
    assert pull["r"] > 0.9
    assert (pull["energy_candidate"], pull["energy_other"]) == (1, pytest.approx(9.0))
    assert (pull["collisions_pct_candidate"], pull["collisions_pct_other"]) == (0, pytest.approx(8.0))
    line = fit_report.trade_off_line(feasible)
    assert "energy and collisions_pct: r = +0.9" in line
    assert "the nearest on energy (candidate 1, 3.0 CIs off) is 9.0 CIs off on collisions_pct" in line
    assert "the nearest on collisions_pct (candidate 0, 3.0 CIs off) is 8.0 CIs off on energy" in line
    # One statistic out of reach has no pair: no line.
    assert fit_report.trade_off_line(feasible.assign(**{"ours:collisions_pct": paper["collisions_pct"]})) == ""


def test_the_report_says_which_constant_moves_a_missed_statistic_and_whether_its_range_reaches_the_paper():
    from khepera_emo.worlds import free_constant

    paper = {s: mean for s, (mean, _) in fit.PAPER_ROW.items()}
    scale = fit.scales()
    wall, motor = free_constant("behaviour.wall_speed"), free_constant("world.c_motor")
    rows = []
    for n, unit in enumerate([0.0, 0.25, 0.5]):
        row = {"candidate": n, **{f"ours:{s}": paper[s] for s in paper}}
        row["behaviour.wall_speed"], row["world.c_motor"] = wall.value(unit), motor.value([0.3, 0.9, 0.1][n])
        # Collisions fall 2 CIs per quarter of wall_speed's range from 10 CIs off; emotion rises 1 CI per quarter.
        row["ours:collisions_pct"] = paper["collisions_pct"] + (10 - 8 * unit) * scale["collisions_pct"]
        row["ours:emotion"] = paper["emotion"] + 4 * unit * scale["emotion"]
        rows.append(row)
    feasible = pd.DataFrame(rows)
    found = fit_report.lever(feasible, "collisions_pct", TINY.constants)
    # Within 2 CIs at 10 − 8u = 2, so u = 1: the range's high end, where emotion's line is 4 CIs off.
    assert found["key"] == "behaviour.wall_speed" and found["r"] == pytest.approx(-1.0)
    assert found["unit"] == pytest.approx(1.0) and found["value"] == pytest.approx(wall.high)
    assert found["others"]["emotion"] == pytest.approx(4.0) and found["others"]["energy"] == pytest.approx(0.0)
    line = fit_report.lever_line(feasible, TINY.constants)
    assert "collisions_pct follows behaviour.wall_speed most (r = -1.00)" in line
    assert f"within 2 CIs at {wall.high:.3g}, within the range" in line and "emotion +4.0" in line
    # From 14 CIs off, the line needs u = 1.5: beyond the range, at a value the fit does not allow.
    farther = feasible.assign(**{"ours:collisions_pct": feasible["ours:collisions_pct"] + 4 * scale["collisions_pct"]})
    assert fit_report.lever(farther, "collisions_pct", TINY.constants)["unit"] == pytest.approx(1.5)
    assert "beyond the range" in fit_report.lever_line(farther, TINY.constants)
    assert fit_report.lever_line(feasible.head(2), TINY.constants) == ""  # too few candidates for a line
    # Candidates that all had the same constants give no line to follow, and the sentence says so.
    alike = feasible.assign(**{key: feasible.loc[0, key] for key in TINY.constants})
    assert fit_report.lever(alike, "collisions_pct", TINY.constants) is None
    assert "collisions_pct follows no fitted constant" in fit_report.lever_line(alike, TINY.constants)


def test_a_new_fit_is_started_from_its_options_and_one_there_resumed_with_its_own(tmp_path, monkeypatch):
    """`fit_from_options`'s rules: a new fit (no fit.json) needs its constants, takes its settings and, with a
    screening, its starting points from the options; a fit there resumes with its own settings, the options unused."""
    ran = []
    monkeypatch.setattr(fit, "run_fit", lambda directory, candidates, settings, **given: ran.append((settings, given)))
    with pytest.raises(ValueError, match=r"^--constants: a new fit needs the constants it fits \(repeat the option\)"):
        fit.fit_from_options(tmp_path / "new", 2)
    paper = {s: mean for s, (mean, _) in fit.PAPER_ROW.items()}
    points = [
        {"point": "p000", **paper, "energy": 0.40, "unit:behaviour.wall_speed": 0.0, "unit:world.c_motor": 0.0},
        {"point": "p001", **paper, "energy": 0.62, "unit:behaviour.wall_speed": 0.5, "unit:world.c_motor": 1.0},
    ]
    pd.DataFrame(points).to_csv(tmp_path / "points.csv", index=False)
    options = dict(constants=list(TINY.constants), trials=2, steps=1_000, prune_at=500, seed=3)
    fit.fit_from_options(tmp_path / "new", 2, **options, workers=2, start_from=tmp_path, starts=1, storage="s")
    settings, given = ran[-1]
    assert settings == fit.FitSettings(TINY.constants, 2, 1_000, 500, 3)
    assert [s["point"] for s in given["starts"]] == ["p001"]
    assert (given["workers"], given["backend"], given["address"], given["storage"]) == (2, "local", None, "s")
    with pytest.raises(ValueError, match=r"^starts=0: expected an integer >= 1"):
        fit.fit_from_options(tmp_path / "new", 2, **options, start_from=tmp_path, starts=0)
    with pytest.raises(ValueError, match=r"^trials=0: expected an integer >= 1"):
        fit.fit_from_options(tmp_path / "new", 2, **{**options, "trials": 0})
    with pytest.raises(TypeError, match="not budget_steps"):
        fit.fit_from_options(tmp_path / "new", 2, **options, budget_steps=100)  # not one of the command's options
    there = tmp_path / "there"
    there.mkdir()
    (there / fit.SETTINGS_FILE).write_text("{}")
    fit.fit_from_options(there, 3, start_from=tmp_path / "none", starts=0)  # nothing of a new fit is read
    assert ran[-1] == (None, {"workers": 1, "backend": "local", "address": None, "starts": [], "storage": None})


def test_the_predictions_step_names_a_bad_count_and_says_what_to_run_next(tmp_path, monkeypatch):
    with pytest.raises(ValueError, match=r"^predictions=0: expected an integer >= 1 \(how many of the best fits"):
        fit.prepare_predictions(tmp_path, 0)
    monkeypatch.setattr(fit, "predictions_sweep_text", lambda directory, count: f"# {count} fits\n")
    said = fit.prepare_predictions(tmp_path, 2)
    path = tmp_path / fit.PREDICTIONS_FILE
    assert path.read_text() == "# 2 fits\n"
    assert said.splitlines() == [
        f"written: {path}; run it, then report it with:",
        f"  khepera-emo sweep {path} --out {tmp_path / fit.PREDICTIONS_DIR} --workers 2",
        f"  khepera-emo fit --out {tmp_path} --report",
    ]


def test_the_fits_report_says_fit_md_and_then_the_predictions_once_they_ran(tmp_path, monkeypatch):
    from khepera_emo.analysis import predictions

    monkeypatch.setattr(fit_report, "write_fit_report", lambda directory: "# The fit\n")
    said: list[str] = []
    fit_report.report_fit(tmp_path, say=said.append)
    assert said == ["# The fit\n", f"written: {tmp_path}/fit.md, fit.csv"]
    (tmp_path / fit.PREDICTIONS_DIR).mkdir()
    (tmp_path / fit.PREDICTIONS_DIR / "sweep.json").write_text("{}")
    monkeypatch.setattr(predictions, "write_predictions", lambda directory: "# The predictions")
    said.clear()
    fit_report.report_fit(tmp_path, say=said.append)
    assert said[2:] == ["\n# The predictions", f"written: {tmp_path}/predictions.md, predictions.csv"]

    def not_started(directory):
        raise ValueError("no setting of the predictions has started")

    monkeypatch.setattr(predictions, "write_predictions", not_started)
    said.clear()
    with pytest.raises(ValueError, match="has started"):
        fit_report.report_fit(tmp_path, say=said.append)
    assert said == ["# The fit\n", f"written: {tmp_path}/fit.md, fit.csv"]  # said before the predictions were read


def test_a_packed_fit_runs_its_candidates_together_and_each_as_it_runs_alone(tmp_path, feasible, monkeypatch):
    """A fit with pack = 3 asks three candidates at a time and runs them in one batch of mixed settings (issue 50):
    each candidate that runs to its end has the periods of its run alone (`evaluate`), byte for byte; one the pruner
    stops at prune_at (here every odd-numbered one) is told pruned and its pack runs on without it."""
    import optuna

    sizes = []
    evaluate_pack = fit.evaluate_pack

    def counted(candidates, *args, **kwargs):
        sizes.append(len(candidates))
        return evaluate_pack(candidates, *args, **kwargs)

    monkeypatch.setattr(fit, "evaluate_pack", counted)
    monkeypatch.setattr(optuna.trial.Trial, "should_prune", lambda trial: trial.number % 2 == 1)
    settings = dataclasses.replace(TINY, pack=3, prune_at=900)
    study = fit.run_fit(tmp_path, 5, settings)
    assert sizes == [3, 2], sizes  # 5 candidates: a pack of 3, then the 2 the fit still needs
    assert all(t.state.name != "RUNNING" for t in study.trials) and len(study.trials) == 5
    for trial in study.trials:
        written = tmp_path / "candidates" / f"{trial.number:04d}.csv"
        if trial.number % 2:
            assert trial.state.name == "PRUNED" and not written.exists(), trial.number
            continue
        _, alone = fit.evaluate(trial.params, settings)
        assert trial.state.name == "COMPLETE" and written.read_text() == alone.to_csv(index=False), trial.number
        assert trial.value == fit.distance(fit._means(alone))
    assert not list((tmp_path / "candidates").glob("pack-*.npz"))  # each pack's checkpoint is gone once it ended
    assert json.loads((tmp_path / fit.SETTINGS_FILE).read_text())["pack"] == 3
