"""A batch may hold robots of different settings (issue 50): each robot's trial is bit for bit what it is in a batch
of its own setting, whatever the settings beside it, and a mixed batch checkpoints and resumes like any other."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from khepera_emo.config import RobotConfigs, WorldConfig
from khepera_emo.run_setup import RobotSetups, Setup
from khepera_emo.runs import checkpoint
from khepera_emo.runs.trial import TrialBatch

STEPS, PERIOD, SEED = 2_000, 500, 5
CONTROLLERS = ("emotional", "nonemotional-reinforcement", "random")
# Three settings that differ in values of the world (each kernel's record, the sensors' and the Python side's), the
# emotion model and the behaviours; the second starves its robots, so that deaths and respawns happen.
SETTINGS = {
    "default": (),
    "starved": (
        ("world.c_motor", 2e-3),
        ("world.energy_gain", 0.03),
        ("world.window_steps", 25),
        ("world.recovery_steps", 300),
        ("world.light_range", 0.35),
        ("world.light_half_angle", 50.0),
        ("world.motor_noise", 0.1),
        ("world.v_max", 0.08),
        ("world.odour_radius", 0.3),
        ("world.lamp_spent_by", "energy-taken"),
        ("world.lamp_energy_per_window", 0.01),  # its lamps run out and are relit within the trial
        ("world.window_reopens", "after-leaving"),
        ("world.start_clearance", 0.1),
        ("emotion.c_h", 0.5),
        ("emotion.ith_s", 0.4),
        ("behaviour.light_threshold", 0.1),
        ("behaviour.wall_speed", 0.7),
    ),
    "eaten": (
        ("world.lamp_spent_by", "eaten-windows"),
        ("world.windows_per_lamp", 3),
        ("world.recovery_steps", 400),
        ("world.odour_radius", 0.04),
        ("world.proximity_noise", 0.2),
        ("world.c_idle", 2e-4),
        ("world.light_noise", 0.1),
        ("world.restlessness_up", 0.01),
        ("world.temperature_gain", 1.5),
        ("emotion.hunger_shape", "squared"),
        ("emotion.eta_up", 0.5),
        ("behaviour.seek_avoid", 0.5),
    ),
}


def _members(name: str) -> tuple[list[str], list[int], list[int]]:
    """A setting's robots: each controller twice, with the robot ids the experiment gives them."""
    controllers = [c for c in CONTROLLERS for _ in range(2)]
    trials = [k for _ in CONTROLLERS for k in range(2)]
    robots = [100 * CONTROLLERS.index(c) + k for c, k in zip(controllers, trials, strict=True)]
    return controllers, trials, robots


def _run(batch: TrialBatch) -> TrialBatch:
    """Runs a batch to its end, keeping every step's sensations and wheel commands (`batch.trace`, (steps, N, 10))."""
    trace = []
    batch.run(on_step=lambda step, obs, decision, actions: trace.append(np.hstack([obs.sensations, actions])))
    batch.trace = np.stack(trace)
    return batch


def _alone(name: str) -> TrialBatch:
    controllers, trials, robots = _members(name)
    return _run(TrialBatch(controllers, STEPS, PERIOD, SEED, robots, trials, Setup.resolve(SETTINGS[name])))


def _mixed(order: list[tuple[str, int]]) -> TrialBatch:
    """One batch of every setting's robots, in `order` ((setting, its row) pairs)."""
    controllers, trials, robots, setups = [], [], [], []
    for name, row in order:
        c, t, r = _members(name)
        controllers.append(c[row])
        trials.append(t[row])
        robots.append(r[row])
        setups.append(Setup.resolve(SETTINGS[name]))
    return TrialBatch(controllers, STEPS, PERIOD, SEED, robots, trials, setups)


def _interleaved() -> list[tuple[str, int]]:
    """The settings' robots interleaved, so that no setting's robots are contiguous."""
    n = len(_members("default")[0])
    return [(name, row) for row in range(n) for name in SETTINGS]


def _rows(batch: TrialBatch, positions: list[int]) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
    """The periods and networks of some of a batch's robots, by their position in it, in that order."""
    n = len(batch.controllers)
    result = batch.result()
    periods = result.periods.assign(position=np.tile(np.arange(n), len(result.periods) // n))
    picked = pd.concat([periods[periods.position == p] for p in positions]).sort_values(["period"], kind="stable")
    picked = picked.drop(columns="position").reset_index(drop=True)
    return picked, {key: value[positions] for key, value in result.weights.items()}


@pytest.fixture(scope="module")
def alone() -> dict[str, TrialBatch]:
    return {name: _alone(name) for name in SETTINGS}


@pytest.fixture(scope="module")
def mixed() -> TrialBatch:
    return _run(_mixed(_interleaved()))


def test_the_settings_differ_in_what_their_robots_live(alone):
    """The three settings are different trials (else the test below could pass with the settings ignored)."""
    energy = {name: batch.result().periods["energy"].mean() for name, batch in alone.items()}
    assert len({round(value, 6) for value in energy.values()}) == 3, energy
    deaths = alone["starved"].result().periods["deaths"].sum()
    assert deaths > 0, "the starved setting's robots never died: its respawns are not tested"
    for name in ("starved", "eaten"):  # their lamps were exhausted and relit: the recovery's values are tested
        assert alone[name].world.core.state.recovery_steps_left.any() or alone[name].world.core.state.lamp_store.any()


def test_each_robot_of_a_mixed_batch_lives_bit_for_bit_as_in_a_batch_of_its_own_setting(alone, mixed):
    order = _interleaved()
    for name, batch in alone.items():
        positions = [k for k, (setting, _) in enumerate(order) if setting == name]
        periods, weights = _rows(mixed, positions)
        expected = batch.result()
        np.testing.assert_array_equal(mixed.trace[:, positions], batch.trace, err_msg=f"{name}: sensations, wheels")
        pd.testing.assert_frame_equal(periods, expected.periods, check_exact=True, obj=name)
        for key, value in expected.weights.items():
            np.testing.assert_array_equal(weights[key], value, err_msg=f"{name}: {key}")
        state = mixed.world.core.state
        np.testing.assert_array_equal(state.energy[positions], batch.world.core.state.energy, err_msg=name)
        np.testing.assert_array_equal(state.lamp_store[positions], batch.world.core.state.lamp_store, err_msg=name)


def test_a_mixed_batch_resumes_from_its_checkpoint_bit_for_bit(mixed, tmp_path):
    half = _mixed(_interleaved())
    half.run(until=STEPS // 2)
    checkpoint.save(half, tmp_path / "mixed.npz")
    resumed = _mixed(_interleaved())
    checkpoint.restore(tmp_path / "mixed.npz", resumed)
    resumed.run()
    pd.testing.assert_frame_equal(resumed.result().periods, mixed.result().periods, check_exact=True)
    for key, value in mixed.result().weights.items():
        np.testing.assert_array_equal(resumed.result().weights[key], value)


def test_a_batch_refuses_robots_that_must_not_share_it():
    """The learner's config and the fields that shape the whole batch split batches; the message names them."""
    with pytest.raises(ValueError, match="2 controller configs in one batch"):
        RobotSetups.of([Setup.resolve(()), Setup.resolve((("controller.temperature", 0.5),))], 2)
    with pytest.raises(ValueError, match=r"WorldConfig.control_dt of \[0.05, 0.1\]: expected one value in a batch"):
        RobotConfigs.of([WorldConfig(), WorldConfig(control_dt=0.1)], 2)
    with pytest.raises(ValueError, match="3 setups: expected one per robot"):
        TrialBatch(["random"] * 2, 100, 100, 0, setup=[Setup()] * 3)
