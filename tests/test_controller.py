"""Layer 5: the coordinator, the five controllers and a learning trial through the real code path."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from khepera_emo.agent import ControllerAgent
from khepera_emo.arena.world import BatchedWorld
from khepera_emo.cli import app
from khepera_emo.compared_controllers import CONTROLLERS, PAPER_CONTROLLERS
from khepera_emo.config import EmotionConfig
from khepera_emo.controller import Coordinator
from khepera_emo.run_setup import Setup
from khepera_emo.runs.trial import control_step, run_batch
from khepera_emo.task import make_env
from khepera_emo.triggering import TriggerCause


def test_the_five_controllers_are_table_3():
    assert PAPER_CONTROLLERS == (
        "emotional",
        "nonemotional-perception",
        "nonemotional-reinforcement",
        "nonemotional-triggering",
        "nonemotional",
    )
    table3 = {
        "emotional": ("emotion", "feelings", "event"),
        "nonemotional-perception": ("emotion", "sensations", "event"),
        "nonemotional-reinforcement": ("sensation", "feelings", "event"),
        "nonemotional-triggering": ("emotion", "feelings", "interval"),
        "nonemotional": ("sensation", "sensations", "interval"),
    }
    for name, (reinforcement, perception, triggering) in table3.items():
        spec = CONTROLLERS[name]
        assert (spec.reinforcement, spec.perception, spec.triggering) == (reinforcement, perception, triggering)


def test_unknown_controller_lists_the_valid_names():
    with pytest.raises(ValueError, match="unknown controller 'emotionl': expected one of emotional, "):
        Coordinator(["emotionl"])


def test_an_emotion_model_the_robot_cannot_run_is_refused():
    # Fig. 2's one-emotion model is a valid EmotionModel, not a robot's (4 emotions × 8 feelings).
    one_emotion = EmotionConfig(dependencies=((0.8,),), bias=(0.0,), valence=(1,))
    with pytest.raises(ValueError, match=r"emotion.dependencies=\(\(0.8,\),\): expected a 4 × 8 matrix .* not 1 × 1"):
        Coordinator(["emotional"], setup=Setup(emotion=one_emotion))


def test_interval_controllers_trigger_on_exactly_one_step_in_35():
    coordinator = Coordinator(["nonemotional", "nonemotional-triggering"], seed=0)
    sensations = np.random.default_rng(0).uniform(0, 1, (3500, 2, 8))
    triggered = np.array([coordinator.decide(s).triggered for s in sensations])
    assert triggered.sum(axis=0).tolist() == [100, 100]
    np.testing.assert_array_equal(np.flatnonzero(triggered[:, 0]), np.arange(0, 3500, 35))


def test_event_controllers_trigger_on_a_dominant_change():
    coordinator = Coordinator(["emotional"], seed=0)
    calm = np.zeros((1, 8))
    hurt = calm.copy()
    hurt[0, 1] = 1.0  # pain: fear becomes dominant
    first = coordinator.decide(calm)
    assert first.triggered[0] and first.cause[0] == TriggerCause.START
    for _ in range(50):
        assert not coordinator.decide(calm).triggered[0]  # steady: no trigger
    decision = coordinator.decide(hurt)
    assert decision.triggered[0] and decision.cause[0] == TriggerCause.DOMINANT
    assert decision.dominant[0] == 2  # fear


def test_restlessness_restarts_after_every_selection():
    world = BatchedWorld(3, seed=2)
    coordinator = Coordinator(["emotional", "nonemotional", "nonemotional-triggering"], seed=2)
    observation = world.reset()
    selections = 0
    for _ in range(400):
        observation, decision, _ = control_step(coordinator, world, observation)
        restlessness = observation.sensations[decision.triggered, 2]
        assert np.all(restlessness <= world.config.restlessness_up + 1e-12)
        selections += decision.triggered.sum()
    assert selections > 20


def test_same_controller_through_both_doors_gives_the_same_trajectory():
    seed = 5
    env = make_env(seed=seed)
    agent = ControllerAgent(env, "emotional", seed=seed)
    timestep = env.reset()
    world = BatchedWorld(1, seed=seed)
    coordinator = Coordinator(["emotional"], seed=seed)
    observation = world.reset()
    for _ in range(300):
        action = agent.step(timestep)
        timestep = env.step(action)
        observation, decision, _ = control_step(coordinator, world, observation)
        assert agent.last.behaviour[0] == decision.behaviour[0]
        np.testing.assert_array_equal(timestep.observation["khepera/position"], observation.xy[0])
        np.testing.assert_array_equal(timestep.observation["sensations"], observation.sensations[0])


def test_a_trial_batch_is_the_same_robot_by_robot():
    """A robot's statistics do not depend on which robots share its batch (SPEC §2)."""
    together = run_batch(["emotional", "nonemotional"], steps=600, period=300, seed=4, robots=[0, 7])
    alone = run_batch(["nonemotional"], steps=600, period=300, seed=4, robots=[7])
    columns = ["emotion", "events_pct", "energy", "collisions_pct", "distance", "deaths"]
    np.testing.assert_array_equal(
        together.periods[together.periods.robot == 7][columns].to_numpy(), alone.periods[columns].to_numpy()
    )
    np.testing.assert_array_equal(together.weights["output"][1], alone.weights["output"][0])


def test_trial_statistics_are_sane():
    result = run_batch(list(PAPER_CONTROLLERS), steps=1000, period=500, seed=3)
    periods = result.periods
    assert len(periods) == 10 and set(periods.period) == {1, 2}
    assert periods.energy.between(0, 1).all() and periods.emotion.between(-1, 1).all()
    interval = periods[periods.controller.isin(["nonemotional", "nonemotional-triggering"])]
    assert interval.events_pct.between(2.8, 3.0).all()  # 1 in 35 = 2.86 %
    shares = periods[[c for c in periods if c.startswith("dominant_")]].sum(axis=1)
    np.testing.assert_allclose(shares, 100.0)
    assert result.weights["hidden"].shape == (5, 3, 10, 9)


def test_trial_command_writes_its_files(tmp_path):
    out = tmp_path / "run"
    result = CliRunner().invoke(
        app, ["trial", "--controller", "emotional", "--steps", "400", "--period", "200", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert {p.name for p in out.iterdir()} == {"periods.csv", "networks.npz", "manifest.json"}
    assert "emotional" in result.output
    report = CliRunner().invoke(app, ["report", str(out)])
    assert report.exit_code == 0, report.output
    assert "Unfinished" not in (out / "table4.md").read_text()  # a trial directory is written whole
    resumed = CliRunner().invoke(app, ["experiment", "--resume", str(out)])
    assert resumed.exit_code == 2 and "expected a run, found a trial directory" in resumed.output


@pytest.mark.parametrize(
    "arguments, message",
    [
        (["--controller", "bogus"], "unknown controller 'bogus': expected one of emotional"),
        (["--steps", "0"], "--steps=0: expected a positive multiple of 100"),
        (["--trials", "0"], "--trials=0"),
        (["--steps", "1000", "--period", "150"], "--period=150"),
        (["--seed", "-1"], "--seed=-1: expected a non-negative integer"),
    ],
)
def test_trial_command_bad_input_exits_2(tmp_path, arguments, message):
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["trial", *arguments, "--out", str(out)])
    assert result.exit_code == 2
    assert message in result.output
    assert not out.exists()


def test_trial_command_unwritable_out_exits_2(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    result = CliRunner().invoke(app, ["trial", "--steps", "200", "--period", "100", "--out", str(blocker / "run")])
    assert result.exit_code == 2
    assert "not writable" in result.output
