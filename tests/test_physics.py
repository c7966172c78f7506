"""Physics fidelity (issue 10): the runner's physics setting against a 1 ms reference of the same model.

The tolerances (`khepera_emo.arena.fidelity`, with what the 5 × 10 ms setting measured) were calibrated once on the
5 × 10 ms setting and are frozen: never relax them to let a faster setting pass.
`benchmarks/physics_settings.py` tabulates candidate settings against the same numbers (`fidelity.evaluate`).
"""

from __future__ import annotations

import numpy as np
import pytest

from khepera_emo.arena import fidelity
from khepera_emo.arena.fidelity import (
    CURVE_TOLERANCE,
    DEPTH,
    NOMINAL_STEP,
    NOMINAL_TURN,
    RATE_TOLERANCE,
    SERVO_OVERSHOOT,
    SPEED_OVERSHOOT,
    STOPPED,
    STRAIGHT_TOLERANCE,
)

SETTING = fidelity.current_setting()


@pytest.fixture(scope="module")
def reference():
    """The reference's paths and impacts (1 ms steps)."""
    return fidelity.evaluate(fidelity.REFERENCE)["traces"]


def _clean(trace):
    assert trace.warnings == 0 and trace.finite


def test_the_runner_uses_five_substeps_of_10_ms():
    """The suite is calibrated on this setting; a change of it is a change of the model (models/README.md)."""
    assert SETTING.label() == "5 × 10 ms"


def test_full_speed_covers_5_mm_per_control_step():
    trace = fidelity.drive(SETTING, fidelity.OPEN_FLOOR, np.ones((40, 2)))
    _clean(trace)
    assert fidelity.steady_speed(trace) == pytest.approx(NOMINAL_STEP, rel=RATE_TOLERANCE)
    per_step = np.linalg.norm(np.diff(trace.xy, axis=0), axis=1)
    assert per_step.max() / fidelity.steady_speed(trace) - 1 < SPEED_OVERSHOOT


def test_a_spin_in_place_turns_at_the_rate_the_wheel_base_implies():
    trace = fidelity.drive(SETTING, fidelity.OPEN_FLOOR, np.tile([1.0, -1.0], (60, 1)))
    _clean(trace)
    assert fidelity.steady_turn_rate(trace) == pytest.approx(NOMINAL_TURN, rel=RATE_TOLERANCE)
    assert np.linalg.norm(trace.xy[-1] - fidelity.OPEN_FLOOR[:2]) < 1e-3  # in place


@pytest.mark.parametrize(("path", "tolerance"), [("straight", STRAIGHT_TOLERANCE), ("curve", CURVE_TOLERANCE)])
def test_open_floor_paths_follow_the_reference(path, tolerance, reference):
    commands = fidelity.straight_commands() if path == "straight" else fidelity.curve_commands()
    trace = fidelity.drive(SETTING, fidelity.OPEN_FLOOR, commands)
    _clean(trace)
    error = fidelity.path_error(trace, reference["paths"][path])
    assert error <= tolerance, f"{path}: {error * 1000:.2f} mm from the reference (tolerance {tolerance * 1000:.2f})"


@pytest.mark.parametrize("target", sorted(fidelity.IMPACTS))
def test_full_speed_into_an_obstacle_touches_with_the_reference_never_passes_and_stops(target, reference):
    trace, past = fidelity.impact(SETTING, target)
    touched = fidelity.first_contact(reference["impacts"][target][0])
    _clean(trace)
    assert touched > 0
    assert abs(fidelity.first_contact(trace) - touched) <= 1
    assert past < DEPTH, f"{past * 1000:.2f} mm into the {target}"
    assert np.linalg.norm(trace.xy[-1] - trace.xy[-20]) < STOPPED


def test_the_wheel_servos_do_not_oscillate():
    trace = fidelity.drive(SETTING, fidelity.OPEN_FLOOR, fidelity.servo_commands())
    _clean(trace)
    assert fidelity.servo_overshoot(trace) < SERVO_OVERSHOOT


def test_evaluate_passes_the_runner_setting_and_fails_a_coarse_one(reference):
    """`evaluate` (the benchmark's table) agrees with the tests above, and the suite can fail: 2 × 25 ms (2.2×
    faster physics) misses the curve and the depth of an impact (measured: 1.8 mm off the reference's curve, 1.2 mm
    into the wall, against 1.1 and 1.0 mm)."""
    assert all(fidelity.evaluate(SETTING, reference)["passes"].values())
    coarse = fidelity.evaluate(fidelity.PhysicsSetting(0.025), reference)
    failed = {name for name, ok in coarse["passes"].items() if not ok}
    assert {"curve_mm", "depth_mm"} <= failed


@pytest.mark.slow
def test_a_million_robot_steps_of_random_control_stay_clean_and_inside():
    """100 robots × 10,000 steps, commands held for 1–50 steps: no MuJoCo warning or error (the autouse fixture
    fails a test that warns), no NaN, no robot leaves the arena or sinks into an obstacle (the
    robot is planar: it cannot tip over)."""
    from khepera_emo.arena.world import BatchedWorld, obstacle_distance

    n, steps = 100, 10_000
    world = BatchedWorld(n, seed=3)
    world.reset()
    rng = np.random.default_rng(3)
    commands, hold = rng.uniform(-1, 1, (n, 2)), rng.integers(1, 51, n)
    worst_wall, worst_obstacle = 0.0, np.inf
    for step in range(steps):
        hold -= 1
        change = hold <= 0
        commands[change] = rng.uniform(-1, 1, (int(change.sum()), 2))
        hold[change] = rng.integers(1, 51, int(change.sum()))
        observation = world.step(commands)
        if step % 10 == 0:
            qpos = np.asarray(world._qpos)
            assert np.isfinite(qpos).all(), f"NaN in the state at step {step}"
            worst_wall = max(worst_wall, float(np.abs(observation.xy).max()))
            worst_obstacle = min(worst_obstacle, float(obstacle_distance(world.layout, observation.xy).min()))
            errors = [world.physics.error(sim) for sim in range(n)]
            assert not any(errors), f"step {step}: {[e for e in errors if e][:3]}"
    assert worst_wall < 0.5 - world.layout.robot_radius + DEPTH
    assert worst_obstacle > world.layout.robot_radius - DEPTH
