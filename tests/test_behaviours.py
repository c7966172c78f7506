"""The three hand-designed behaviours (SPEC §6): shapes and input checks, then each one driving robots in the arena."""

from __future__ import annotations

import numpy as np
import pytest

from khepera_emo import behaviours
from khepera_emo.arena.sensors import LIGHT_DARK, LIGHT_DROP
from khepera_emo.arena.world import BatchedWorld, Observation, obstacle_distance
from khepera_emo.behaviours import BEHAVIOURS, act, avoid_obstacles, seek_light, wall_following
from khepera_emo.config import WorldConfig

FUNCTIONS = (avoid_obstacles, seek_light, wall_following)
WALL = 0.5  # the inner faces of the outer walls are at x, y = ±0.5 m
RADIUS = BatchedWorld(1).layout.robot_radius  # m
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
    memory = behaviours.BehaviourMemory.fresh(world.n_robots)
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
    assert LIGHT_DARK * WorldConfig().light_noise / LIGHT_DROP < behaviours.LIGHT_THRESHOLD <= 0.1


def test_with_nothing_in_range_avoid_and_seek_stand_still_and_wall_following_goes_full_speed():
    readings = np.zeros((5, 16))
    rng = np.random.default_rng(4)
    readings[:, :8] = rng.integers(0, 7, (5, 8)) / 1023  # Michel's IR noise with nothing in range
    readings[:, 8:] = rng.uniform(0.0, 0.056, (5, 8))  # the dark's noise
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
    assert np.all(last.proximity <= behaviours.DEFAULT_TUNING.proximity_threshold)
    np.testing.assert_array_equal(commands[-1], 0.0)


def test_avoid_stands_still_with_no_obstacle_in_range():
    world = placed([[0.0, 0.1, 0.3], [-0.1, 0.3, -2.0]])
    start = world.last.xy.copy()
    observations, commands = drive(world, avoid_obstacles, 20)
    assert all(np.all(o.proximity <= behaviours.DEFAULT_TUNING.proximity_threshold) for o in observations)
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
    assert np.all(world.last.light.max(axis=1) > behaviours.LIGHT_THRESHOLD)  # each sees its lamp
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
    assert all(np.all(o.light < behaviours.LIGHT_THRESHOLD) for o in observations)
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


# --- avoid obstacles' memory ------------------------------------------------------------------------------------------


def test_avoid_commits_to_a_spin_and_a_selection_resets_it():
    memory = behaviours.BehaviourMemory.fresh(2)
    ahead = np.zeros((2, 16))
    ahead[:, 2:4] = 0.9  # an obstacle dead ahead: spin left, half a turn
    first = act(np.zeros(2, dtype=int), ahead, memory)
    np.testing.assert_array_equal(first, [[-1.0, 1.0], [-1.0, 1.0]])
    steps = int(memory.spin_steps[0]) + 1
    tuning = behaviours.DEFAULT_TUNING
    assert steps == round((np.pi + tuning.spin_lag) / tuning.spin_rate)
    nothing = np.zeros((2, 16))
    for _ in range(steps - 1):  # the spin goes on whatever it sees now
        np.testing.assert_array_equal(act(np.zeros(2, dtype=int), nothing, memory), [[-1.0, 1.0], [-1.0, 1.0]])
    # Spin done, nothing in range: the flee ends at once and it stands still …
    np.testing.assert_array_equal(act(np.zeros(2, dtype=int), nothing, memory), 0.0)
    np.testing.assert_array_equal(act(np.zeros(2, dtype=int), ahead, memory), 0.0)  # … until a selection
    right = np.zeros((2, 16))
    right[:, 4:6] = 0.9  # an obstacle on the right: spin left, a little less than half a turn
    wheels = act(np.zeros(2, dtype=int), right, memory, selected=np.array([True, False]))
    np.testing.assert_array_equal(wheels, [[-1.0, 1.0], [0.0, 0.0]])


def test_avoid_with_memory_does_not_depend_on_the_robots_beside_it():
    rng = np.random.default_rng(7)
    sequence = [random_readings(40, seed=s) for s in range(30)]
    selected = rng.uniform(size=(30, 40)) < 0.1
    behaviour = rng.integers(0, 3, 40)

    def run(rows):
        memory = behaviours.BehaviourMemory.fresh(len(rows))
        return np.array(
            [act(behaviour[rows], r[rows], memory, sel[rows]) for r, sel in zip(sequence, selected, strict=True)]
        )

    together = run(np.arange(40))
    for start, n in [(0, 1), (5, 7), (13, 27)]:
        np.testing.assert_array_equal(run(np.arange(start, start + n)), together[:, start : start + n])


def test_memory_of_the_wrong_length_is_refused():
    with pytest.raises(ValueError, match=r"a behaviour memory of 3 robots: expected one row per robot \(2\)"):
        act(np.zeros(2, dtype=int), np.zeros((2, 16)), behaviours.BehaviourMemory.fresh(3))
    with pytest.raises(ValueError, match=r"selected of shape \(3,\): expected \(2,\) booleans"):
        act(np.zeros(2, dtype=int), np.zeros((2, 16)), selected=np.zeros(3, dtype=bool))


def test_avoid_next_to_a_wall_ends_facing_away_out_of_range_and_still():
    # 10 mm from the east wall at bearings all round; the committed spin lands within 35° of facing away (the bearing
    # of a flat wall from the sensors that see it most is off by up to about 30°).
    headings = np.radians(np.arange(-180.0, 180.0, 30.0))
    world = placed([[WALL - RADIUS - 0.01, -0.3, h] for h in headings])
    observations, commands = drive(world, avoid_obstacles, 50)
    last = observations[-1]
    assert np.all(np.abs(angle(last.heading - np.pi)) < np.radians(35))
    assert np.all(last.proximity <= behaviours.DEFAULT_TUNING.proximity_threshold)
    np.testing.assert_array_equal(commands[-1], 0.0)
    assert sum(o.collision.sum() for o in observations) == 0


def nest_bumps(n: int, seed: int):
    """Robots driven straight at a lamp from its nest's opening (head-on and oblique, ±35°) until they bump it, then
    avoid obstacles alone, selected at the step after the bump. Returns, for the robots that bumped their lamp first
    (and no brick), (steps since the bump, robot) arrays of the rear light fed on and of contact, over 60 steps."""
    rng = np.random.default_rng(seed)
    world = BatchedWorld(n, seed=seed)
    world.reset()
    layout = world.layout
    lamp = rng.integers(0, layout.n_lamps, n)
    centre, axis = layout.lamp_xy[lamp], layout.lamp_axis[lamp]
    across = np.stack([-axis[:, 1], axis[:, 0]], axis=1)
    xy = centre + rng.uniform(0.07, 0.11, (n, 1)) * axis + rng.uniform(-0.03, 0.03, (n, 1)) * across
    to_lamp = centre - xy
    heading = np.arctan2(to_lamp[:, 1], to_lamp[:, 0]) + np.radians(rng.uniform(-35, 35, n))
    world.place(np.arange(n), np.c_[xy, heading])
    obs = world.observe_still()
    memory = behaviours.BehaviourMemory.fresh(n)
    bumped_at = np.full(n, -1)
    wrong = np.zeros(n, dtype=bool)
    rear, contact = np.zeros((60, n)), np.zeros((60, n), dtype=bool)
    for step in range(160):
        avoiding = bumped_at >= 0
        commands = act(np.where(avoiding, 0, 2), readings_of(obs), memory, selected=bumped_at == step - 1)
        commands[~avoiding] = 1.0  # straight ahead until the bump
        obs = world.step(commands)
        new = (bumped_at < 0) & obs.bumped.any(axis=1)
        wrong |= new & ~obs.bumped[np.arange(n), lamp]
        bumped_at[new] = step
        since = step - bumped_at
        rows = np.flatnonzero(avoiding & (since < 60))
        rear[since[rows], rows] = obs.gained[rows] / world.config.energy_gain  # the bumped lamp's rear light
        contact[since[rows], rows] = obs.collision[rows]
    good = (bumped_at >= 0) & (bumped_at < 100) & ~wrong
    return rear[:, good], contact[:, good], world.config.window_steps


def test_avoid_from_a_bump_on_a_lamp_in_its_nest_turns_its_back_and_feeds():
    rear, contact, window = nest_bumps(90, seed=5)
    assert rear.shape[1] >= 50, "at least 50 bumps on a lamp"
    # The rear light (mean of light_6 and light_7 from the bumped lamp) from step 20 until the window closes.
    held = (rear[20 : window - 1] >= 0.5).all(axis=0)
    assert held.mean() >= 0.9, f"rear light held >= 0.5 in {held.mean():.0%} of bumps"
    energy_gain = WorldConfig().energy_gain
    assert (rear[:window].sum(axis=0) * energy_gain).mean() >= 0.22, "mean yield per window"
    assert contact[:window].mean() < 0.05, "in contact on under 5 % of its steps"


# --- seek light does not pin ------------------------------------------------------------------------------------------


def test_seek_light_from_random_poses_bumps_the_lamp_and_is_never_pinned_against_a_brick():
    rng = np.random.default_rng(11)
    m = 400
    world = BatchedWorld(m, seed=4)
    world.reset()
    layout = world.layout
    lamp = rng.integers(0, layout.n_lamps, m)
    bearing, distance = rng.uniform(-np.pi, np.pi, m), rng.uniform(0.06, 0.24, m)
    xy = layout.lamp_xy[lamp] + distance[:, None] * np.c_[np.cos(bearing), np.sin(bearing)]
    free = (obstacle_distance(layout, xy) > 0.035) & (np.abs(xy) < 0.47).all(axis=1)
    world.place(np.arange(m), np.c_[xy, rng.uniform(-np.pi, np.pi, m)])
    obs = world.observe_still()
    in_view = free & (obs.light.max(axis=1) > behaviours.LIGHT_THRESHOLD)
    assert in_view.sum() >= 50, "at least 50 random poses with a lit lamp in view"
    bumped = np.zeros(m, dtype=bool)
    run_length = np.zeros(m, dtype=int)
    longest = np.zeros(m, dtype=int)
    for _ in range(300):
        obs = world.step(seek_light(readings_of(obs)))
        bumped |= obs.bumped.any(axis=1)
        on_brick = obs.collision & ~obs.bumped.any(axis=1)
        run_length = np.where(on_brick, run_length + 1, 0)
        longest = np.maximum(longest, run_length)
    assert bumped[in_view].mean() >= 0.8, f"bumped a lamp within 300 steps from {bumped[in_view].mean():.0%}"
    assert longest[in_view].max() <= 50, f"in contact with a brick for {longest[in_view].max()} steps in a row"
