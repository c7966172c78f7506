"""The three hand-designed behaviours (SPEC §6): shapes and input checks, then each one driving robots in the arena."""

from __future__ import annotations

import numpy as np
import pytest

from khepera_emo import behaviors
from khepera_emo.behaviors import BEHAVIOURS, act, avoid_obstacles, seek_light, wall_following
from khepera_emo.config import WorldConfig
from khepera_emo.world import LIGHT_DARK, LIGHT_DROP, BatchedWorld, Observation

FUNCTIONS = (avoid_obstacles, seek_light, wall_following)
WALL = 0.5  # the inner faces of the outer walls are at x, y = ±0.5 m
RADIUS = 0.0275  # robot radius, m
NEST_DEPTH = 0.06  # from a lamp's centre to its nest's opening, m


def readings_of(obs: Observation) -> np.ndarray:
    return np.concatenate([obs.proximity, obs.light], axis=1)


def placed(poses) -> BatchedWorld:
    """A world with one robot per pose (x, y, yaw), lamps lit."""
    poses = np.asarray(poses, dtype=float)
    world = BatchedWorld(len(poses), seed=0)
    world.reset()
    world.place(np.arange(len(poses)), poses)
    world.observe_still()
    return world


def drive(world: BatchedWorld, behaviour, steps: int) -> tuple[list[Observation], list[np.ndarray]]:
    """Runs `behaviour` on every robot for `steps` control steps, selected at the first: the observations after each,
    and the commands."""
    observations, commands = [], []
    obs = world.last
    index = np.full(world.n_robots, BEHAVIOURS.index(behaviour.__name__))
    memory = behaviors.BehaviourMemory.fresh(world.n_robots)
    for _ in range(steps):
        command = act(index, readings_of(obs), memory)
        obs = world.step(command)
        observations.append(obs)
        commands.append(command)
    return observations, commands


def angle(a) -> np.ndarray:
    """Angles wrapped into [−π, π)."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def random_readings(n: int, seed: int = 0) -> np.ndarray:
    """Readings in [0, 1] with some robots seeing no obstacle and some in the dark."""
    rng = np.random.default_rng(seed)
    readings = rng.uniform(0.0, 1.0, (n, 16)) * (rng.uniform(size=(n, 16)) < 0.5)
    readings[: n // 4, :8] = 0.0
    readings[n // 4 : n // 2, 8:] = rng.uniform(0.0, 0.05, (n // 2 - n // 4, 8))
    return readings


# --- shapes, values and input checks ------------------------------------------------------------------------------


def test_behaviours_are_named_in_index_order():
    assert BEHAVIOURS == ("avoid_obstacles", "seek_light", "wall_following")
    assert tuple(f.__name__ for f in FUNCTIONS) == BEHAVIOURS


@pytest.mark.parametrize("function", FUNCTIONS, ids=BEHAVIOURS)
def test_each_behaviour_gives_two_wheel_commands_in_range(function):
    readings = random_readings(20_000)
    commands = function(readings)
    assert commands.shape == (20_000, 2)
    assert np.all(np.isfinite(commands)) and np.all(np.abs(commands) <= 1.0)
    assert function(readings.tolist()).tolist() == commands.tolist()  # any array-like
    assert function(np.zeros((0, 16))).shape == (0, 2)


@pytest.mark.parametrize("function", FUNCTIONS, ids=BEHAVIOURS)
def test_a_robots_commands_do_not_depend_on_the_robots_beside_it(function):
    # To the last bit (SPEC §2: a robot's trajectory does not depend on which robots share its batch).
    readings = random_readings(160, seed=1)
    alone = np.concatenate([function(readings[i : i + 1]) for i in range(len(readings))])
    for start, n in [(0, 2), (3, 7), (0, 75), (5, 150), (0, 160)]:
        np.testing.assert_array_equal(function(readings[start : start + n]), alone[start : start + n])
    behaviour = np.full(len(readings), BEHAVIOURS.index(function.__name__))
    for start, n in [(0, 1), (3, 7), (0, 75), (5, 150)]:
        chosen = act(behaviour[start : start + n], readings[start : start + n])
        np.testing.assert_array_equal(chosen, alone[start : start + n])


def test_act_gives_each_robot_its_chosen_behaviour():
    readings = random_readings(75, seed=2)
    behaviour = np.random.default_rng(3).integers(0, len(BEHAVIOURS), 75)
    expected = np.stack([f(readings) for f in FUNCTIONS])[behaviour, np.arange(75)]
    np.testing.assert_array_equal(act(behaviour, readings), expected)
    np.testing.assert_array_equal(act(behaviour.astype(np.uint8), readings), expected)
    assert act(np.zeros(0, dtype=int), np.zeros((0, 16))).shape == (0, 2)


@pytest.mark.parametrize("function", FUNCTIONS, ids=BEHAVIOURS)
@pytest.mark.parametrize("shape", [(16,), (3, 15), (3, 17), (3, 2, 8)])
def test_readings_of_the_wrong_shape_are_refused(function, shape):
    with pytest.raises(ValueError, match=r"readings of shape .*expected \(N, 16\)"):
        function(np.zeros(shape))
    with pytest.raises(ValueError, match=r"readings of shape"):
        act(np.zeros(shape[0], dtype=int), np.zeros(shape))


@pytest.mark.parametrize(
    "behaviour",
    [np.zeros(4, dtype=int), np.zeros((3, 1), dtype=int), np.zeros(3), np.array([0, 1, 2.0]), 0],
    ids=["too-long", "2-d", "float", "float-values", "scalar"],
)
def test_behaviour_of_the_wrong_shape_or_type_is_refused(behaviour):
    with pytest.raises(ValueError, match=r"behaviour of shape .*expected \(3,\) integers"):
        act(behaviour, np.zeros((3, 16)))


@pytest.mark.parametrize("bad", [3, -1, 2**40, -(2**62)])
def test_behaviour_out_of_range_is_refused(bad):
    with pytest.raises(ValueError, match=rf"behaviour indices \[{bad}\]: expected 0 … 2"):
        act(np.array([0, bad, 2]), np.zeros((3, 16)))
    with pytest.raises(ValueError, match=r"behaviour indices"):
        act(np.array([255], dtype=np.uint8), np.zeros((1, 16)))


# --- what each does with nothing to see -----------------------------------------------------------------------------


def test_light_threshold_is_above_the_noise_in_the_dark():
    # SPEC §1: 500 in the dark, × U(1 − noise, 1 + noise), clipped at 500: normalised light up to 500 · noise / 450.
    assert LIGHT_DARK * WorldConfig().light_noise / LIGHT_DROP < behaviors.LIGHT_THRESHOLD <= 0.1


def test_with_nothing_in_range_avoid_and_seek_stand_still_and_wall_following_goes_full_speed():
    readings = np.zeros((5, 16))
    readings[:, 8:] = np.random.default_rng(4).uniform(0.0, 0.056, (5, 8))  # the dark's noise
    np.testing.assert_array_equal(avoid_obstacles(readings), 0.0)
    np.testing.assert_array_equal(seek_light(readings), 0.0)
    np.testing.assert_array_equal(wall_following(readings), 1.0)


# --- in the arena ----------------------------------------------------------------------------------------------------


def test_avoid_turns_away_from_a_wall_ahead_and_moves_off():
    # 12.5 mm from the east wall, facing it straight or at ±30°; one with the wall behind it.
    headings = np.radians([0.0, 30.0, -30.0, 180.0])
    world = placed([[WALL - RADIUS - 0.0125, -0.25, h] for h in headings])
    observations, commands = drive(world, avoid_obstacles, 60)
    last = observations[-1]
    assert not any(o.collision.any() for o in observations)
    # It turned away: facing away from the wall (west-ish), the one with the wall behind it kept its heading …
    assert np.all(np.abs(angle(last.heading[:3])) > np.radians(90))
    assert abs(angle(last.heading[3] - np.pi)) < np.radians(10)
    # … moved off, out of the sensors' range, and then stood still.
    assert np.all(WALL - RADIUS - last.xy[:, 0] > 0.03)
    assert np.all(last.proximity <= behaviors.PROXIMITY_THRESHOLD)
    np.testing.assert_array_equal(commands[-1], 0.0)


def test_avoid_stands_still_with_no_obstacle_in_range():
    world = placed([[0.0, 0.1, 0.3], [-0.1, 0.3, -2.0]])
    start = world.last.xy.copy()
    observations, commands = drive(world, avoid_obstacles, 20)
    assert all(np.all(o.proximity <= behaviors.PROXIMITY_THRESHOLD) for o in observations)
    np.testing.assert_array_equal(np.array(commands), 0.0)
    np.testing.assert_allclose(observations[-1].xy, start, atol=1e-4)


def test_seek_light_turns_towards_a_lit_lamp_it_sees_and_reaches_it():
    layout = BatchedWorld(1, seed=0).layout
    poses, lamps = [], []
    for lamp in range(layout.n_lamps):
        centre, axis = layout.lamp_xy[lamp], layout.lamp_axis[lamp]
        towards = np.arctan2(-axis[1], -axis[0])
        # 0.15 m outside the nest's opening, facing the lamp within ±40°; and inside the nest, its back to the lamp.
        poses += [[*(centre + (NEST_DEPTH + 0.15) * axis), towards + np.radians(o)] for o in (-40.0, 0.0, 40.0)]
        poses += [[*(centre + 0.09 * axis), towards + np.pi]]
        lamps += [lamp] * 4
    world = placed(poses)
    assert np.all(world.last.light.max(axis=1) > behaviors.LIGHT_THRESHOLD)  # each sees its lamp
    observations, _ = drive(world, seek_light, 150)
    bumped = np.array([o.bumped for o in observations])  # (steps, N, lamps)
    robots = np.arange(len(poses))
    assert np.all(bumped[:, robots, lamps].any(axis=0)), "every robot bumps its lamp"
    assert bumped.sum(axis=(0, 2)).tolist() == bumped[:, robots, lamps].sum(axis=0).tolist(), "and no other"


def test_seek_light_stands_still_in_the_dark():
    # Far from every lamp; and beside lamp_2's nest facing the lamp, whose side bricks hide it.
    world = placed([[0.0, 0.1, 0.5], [0.36, -0.44, np.pi], [-0.3, -0.3, 2.0]])
    start = world.last.xy.copy()
    observations, commands = drive(world, seek_light, 20)
    assert all(np.all(o.light < behaviors.LIGHT_THRESHOLD) for o in observations)
    np.testing.assert_array_equal(np.array(commands), 0.0)
    np.testing.assert_allclose(observations[-1].xy, start, atol=1e-4)


def test_wall_following_goes_full_speed_on_open_floor():
    world = placed([[-0.1, 0.1, 0.0], [0.1, 0.0, -np.pi / 2]])
    start = world.last.xy.copy()
    observations, commands = drive(world, wall_following, 20)
    np.testing.assert_array_equal(np.array(commands), 1.0)
    travelled = np.linalg.norm(observations[-1].xy - start, axis=1)
    np.testing.assert_allclose(travelled, 20 * 0.005, rtol=0.1)


def test_wall_following_keeps_along_a_wall():
    # Along the north wall between lamp_0's nest and the east wall, 20 mm from it, with the wall on the left
    # (heading east) and on the right (west); and one coming at it at 30°, 20 mm off.
    north = WALL - RADIUS - 0.02
    world = placed([[-0.1, north, 0.0], [0.4, north, np.pi], [-0.05, north, np.radians(30.0)]])
    start = world.last.xy.copy()
    observations, _ = drive(world, wall_following, 100)
    gap = WALL - RADIUS - np.array([o.xy[:, 1] for o in observations])  # body to wall, m, (steps, N)
    along = np.array([o.xy[:, 0] for o in observations]) - start[:, 0]
    assert not any(o.collision.any() for o in observations)
    assert np.all((gap > 0.005) & (gap < 0.045)), "in the side sensors' range all along"
    assert along[-1, 0] > 0.35 and along[-1, 1] < -0.35 and along[-1, 2] > 0.3, "most of full speed, along the wall"
    assert np.all(np.abs(np.sin(observations[-1].heading)) < np.sin(np.radians(15))), "parallel to it"
