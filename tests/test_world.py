"""Layer 3: the world core with placed robots — readings, collisions, lamps, energy (SPEC §1–3)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from khepera_emo.arena.sensors import IR_PROBE_POINTS_MM, IR_PROBE_VALUES
from khepera_emo.arena.world import BatchedWorld, obstacle_distance
from khepera_emo.config import WorldConfig

LAMP2 = np.array([0.15, -0.46])  # lamp_2, its nest open to the north (+y), its back on the south wall
_LAYOUT = BatchedWorld(1).layout
TOUCH = _LAYOUT.lamp_half + _LAYOUT.robot_radius  # lamp centre to robot centre when they touch, m
NORTH, SOUTH, EAST, WEST = np.pi / 2, -np.pi / 2, 0.0, np.pi


def placed(poses, **overrides) -> BatchedWorld:
    """A world with one robot per pose (x, y, yaw), energy full, lamps lit."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    world = BatchedWorld(len(poses), seed=0, config=dataclasses.replace(WorldConfig(), **overrides))
    world.reset()
    world.place(np.arange(len(poses)), poses)
    world.observe_still()
    return world


def run(world: BatchedWorld, action, steps: int):
    actions = np.broadcast_to(np.asarray(action, dtype=float), (world.n_robots, 2))
    return [world.step(actions) for _ in range(steps)]


def test_full_speed_covers_5_mm_per_step():
    world = placed([0.0, 0.1, EAST])
    observations = run(world, [1, 1], 30)
    per_step = np.linalg.norm(np.diff([o.xy[0] for o in observations[10:]], axis=0), axis=1)
    assert per_step.mean() == pytest.approx(0.005, rel=0.1)
    assert np.all(np.abs(per_step - 0.005) < 0.0005)
    assert abs(observations[-1].xy[0, 1] - 0.1) < 0.005  # straight, within motor noise


def test_opposite_speeds_turn_in_place():
    world = placed([0.0, 0.1, EAST])
    observations = run(world, [-1, 1], 16)
    assert np.linalg.norm(observations[-1].xy[0] - [0.0, 0.1]) < 0.001
    turned = (observations[-1].heading[0] - EAST) % (2 * np.pi)
    assert np.degrees(turned) == pytest.approx(180, abs=20)  # ≈ 16 steps for half a turn (SPEC §2)


def test_driving_into_a_wall_hurts_and_does_not_pass_through():
    world = placed([0.45, -0.25, EAST])
    observations = run(world, [1, 1], 60)
    last = observations[-1]
    assert last.collision[0] and last.sensations[0, 1] == 1.0  # pain
    penetration = last.xy[0, 0] + 0.0275 - 0.5
    assert penetration < 0.001
    assert last.proximity[0, 2] > 0.8 and last.proximity[0, 3] > 0.8  # front sensors see the wall
    assert not observations[0].collision[0]


def test_no_tunnelling_through_a_brick_at_full_speed():
    # Head-on into the east side wall of lamp_2's nest (outer face at x = 0.25) at full speed.
    world = placed([0.36, -0.44, WEST])
    observations = run(world, [1, 1], 80)
    assert any(o.collision[0] for o in observations)
    assert observations[-1].xy[0, 0] > 0.25 + 0.0275 - 0.001


def test_lamp_ahead_is_seen_and_a_bricked_off_lamp_is_not():
    # 120 mm from lamp_2 on its axis; and 210 mm from it beside the nest, facing it through a side wall.
    world = placed([[LAMP2[0], LAMP2[1] + 0.12, SOUTH], [0.36, LAMP2[1] + 0.02, WEST]])
    observation = world.step(np.zeros((2, 2)))
    front = observation.light[:, 2:4].mean(axis=1)
    assert front[0] > 0.4  # 120 mm from a lit lamp straight ahead
    assert front[1] < 0.06  # behind the nest's bricks: only sensor noise
    assert observation.light[0, 2:4].min() > observation.light[0, [0, 5, 6, 7]].max()


def test_exhausted_lamp_is_dark():
    world = placed([LAMP2[0], LAMP2[1] + 0.12, SOUTH])
    world.core.state.recovery_steps_left[0, 2] = 100
    observation = world.step(np.zeros((1, 2)))
    assert observation.light[0].max() < 0.06
    assert not observation.lamp_lit[0, 2]


def _bump_and_soak(world: BatchedWorld):
    """Drive at lamp_2 until a window opens; spin round; stand with the back to the lamp. Returns observations."""
    observations = []
    for _ in range(40):
        observations.append(world.step(np.array([[0.5, 0.5]])))
        if observations[-1].window_open[0, 2]:
            break
    for _ in range(60):
        observations.append(world.step(np.array([[-1.0, 1.0]])))
        if abs(np.cos(observations[-1].heading[0] - NORTH)) > 0.99 and np.sin(observations[-1].heading[0]) > 0:
            break
    while observations[-1].window_open[0, 2]:
        observations.append(world.step(np.zeros((1, 2))))
    return observations


def test_bumping_a_lit_lamp_opens_a_window_and_backing_to_it_feeds():
    world = placed([LAMP2[0], LAMP2[1] + TOUCH + 0.01, SOUTH])
    world.core.state.energy[:] = 0.5  # hungry: a full battery cannot take more
    observations = _bump_and_soak(world)
    opened = next(i for i, o in enumerate(observations) if o.window_open[0, 2])
    assert observations[opened].bumped[0, 2]
    assert observations[opened].sensations[0, 5] == 1.0  # smell while the window is open
    windowed = [o for o in observations if o.window_open[0, 2]]
    assert len(windowed) == WorldConfig().window_steps
    fed = [o for o in windowed if o.gained[0] > 0]
    assert fed and all(o.sensations[0, 4] > 0 for o in fed)  # eating
    # Facing away, the rear sensors are near the lamp: energy rises during the window.
    tail = [o.energy[0] for o in windowed[-10:]]
    assert tail[-1] > tail[0]
    assert observations[-1].sensations[0, 5] == 0.0  # no smell once the window closed


def test_after_k_windows_the_lamp_is_dark_until_it_recovers():
    world = placed([LAMP2[0], LAMP2[1] + TOUCH + 0.01, SOUTH], recovery_steps=200, windows_per_lamp=3)
    world.core.state.energy[:] = 0.2  # hungry: nothing is lost to the full battery
    for window in range(3):
        _bump_and_soak(world)
        run(world, [1.0, -1.0], 16)  # face the lamp again
        assert world.core.state.windows_left[0, 2] == 2 - window
    observation = world.step(np.zeros((1, 2)))
    assert not observation.lamp_lit[0, 2]
    assert observation.light[0].max() < 0.06
    # Bumping a dark lamp opens nothing.
    assert not any(o.window_open[0, 2] for o in run(world, [0.5, 0.5], 20))
    observations = run(world, [0.0, 0.0], 200)
    lit_again = next(i for i, o in enumerate(observations) if o.lamp_lit[0, 2])
    assert 150 <= lit_again < 200
    assert world.core.state.windows_left[0, 2] == 3


def test_energy_falls_faster_at_full_speed_than_standing_still():
    world = placed([[0.0, 0.1, EAST], [0.0, 0.2, EAST]])
    observations = run(world, np.array([[0.0, 0.0], [1.0, 1.0]]), 20)
    spent = 1.0 - observations[-1].energy
    config = WorldConfig()
    assert spent[0] == pytest.approx(20 * config.c_idle)
    assert spent[1] == pytest.approx(20 * (config.c_idle + config.c_motor))


def test_restlessness_rises_still_falls_moving_and_resets_on_selection():
    world = placed([[0.0, 0.1, EAST], [0.0, 0.2, EAST]])
    observations = run(world, np.array([[0.0, 0.0], [-1.0, 1.0]]), 10)
    # Turning in place counts as staying (SPEC §3).
    np.testing.assert_allclose(observations[-1].sensations[:, 2], 10 * WorldConfig().restlessness_up)
    world.behaviour_selected(np.array([True, False]))
    observation = world.step(np.zeros((2, 2)))
    assert observation.sensations[0, 2] == pytest.approx(WorldConfig().restlessness_up)
    assert observation.sensations[1, 2] == pytest.approx(11 * WorldConfig().restlessness_up)


def test_sensations_are_in_range_and_in_order():
    world = BatchedWorld(4, seed=3)
    world.reset()
    rng = np.random.default_rng(0)
    for _ in range(100):
        observation = world.step(rng.uniform(-1, 1, (4, 2)))
        s = observation.sensations
        assert s.shape == (4, 8) and np.all((s >= 0) & (s <= 1))
        np.testing.assert_allclose(s[:, 0], 1 - observation.energy)
        np.testing.assert_allclose(s[:, 6], observation.light.max(axis=1))
        np.testing.assert_allclose(s[:, 7], observation.proximity.max(axis=1))


def test_start_poses_are_free_and_random_per_robot():
    world = BatchedWorld(20, seed=1)
    observation = world.reset()
    assert np.all(obstacle_distance(world.layout, observation.xy) >= WorldConfig().start_clearance)
    assert len({tuple(np.round(xy, 6)) for xy in observation.xy}) == 20


def test_a_robots_trajectory_does_not_depend_on_its_batch():
    actions = np.random.default_rng(5).uniform(-1, 1, (50, 2))
    alone = BatchedWorld(1, seed=7, robots=[4])
    crowd = BatchedWorld(3, seed=7, robots=[9, 4, 0])
    first = alone.reset(), crowd.reset()
    np.testing.assert_array_equal(first[0].xy[0], first[1].xy[1])
    for action in actions:
        a = alone.step(action[None])
        c = crowd.step(np.stack([-action, action, action]))
        np.testing.assert_array_equal(a.xy[0], c.xy[1])
        np.testing.assert_array_equal(a.sensations[0], c.sensations[1])


def test_same_seed_same_trajectory_other_seed_another():
    def trajectory(seed):
        world = BatchedWorld(1, seed=seed)
        world.reset()
        return np.array([world.step(np.array([[1.0, 0.6]])).xy[0] for _ in range(20)])

    np.testing.assert_array_equal(trajectory(1), trajectory(1))
    assert not np.array_equal(trajectory(1), trajectory(2))


@pytest.mark.parametrize(
    "actions, match",
    [
        (np.zeros((2, 3)), r"actions of shape \(2, 3\): expected \(2, 2\)"),
        (np.zeros(2), r"actions of shape \(2,\)"),
        (np.array([[np.nan, 0.0], [0.0, 0.0]]), "expected finite numbers"),
        (np.array([[np.inf, 0.0], [0.0, 0.0]]), "expected finite numbers"),
    ],
)
def test_bad_actions_are_clear_errors(actions, match):
    world = BatchedWorld(2, seed=0)
    world.reset()
    with pytest.raises(ValueError, match=match):
        world.step(actions)


@pytest.mark.parametrize(
    "overrides, match",
    [
        ({"window_steps": -5}, "window_steps=-5: expected an integer >= 1"),
        ({"recovery_steps": 2.5}, "recovery_steps=2.5"),
        ({"c_idle": float("nan")}, "c_idle=nan"),
        ({"motor_noise": 1.5}, r"motor_noise=1.5: expected a number in \[0, 1\]"),
        ({"control_dt": 0.0}, "control_dt=0.0"),
    ],
)
def test_out_of_range_parameters_are_clear_errors(overrides, match):
    with pytest.raises(ValueError, match=match):
        dataclasses.replace(WorldConfig(), **overrides)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"n_robots": 0}, "n_robots=0"),
        ({"n_robots": 2, "robots": [1]}, "robots has 1 indices"),
        ({"n_robots": 1, "seed": -1}, "seed=-1"),
    ],
)
def test_bad_world_arguments_are_clear_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        BatchedWorld(**kwargs)


# --- Michel's IR probe model (SPEC §1) -------------------------------------------------------------------------------


def probe_table_reading(world: BatchedWorld, xy: np.ndarray, heading: float, sensor: int) -> float:
    """A sensor's noise-free reading by the 2-D simulator's rule, from the layout's obstacle boxes: each chain gives
    the value of its first probe point that lies inside an obstacle, or behind one as seen from the sensor (ours,
    SPEC §1: the sensor's light does not pass through a brick's corner); the sum, capped at 1023."""
    layout = world.layout
    yaw = heading + layout.sensor_yaw[sensor]
    c, s = np.cos(heading), np.sin(heading)
    origin = xy + [c * layout.sensor_xy[sensor, 0] - s * layout.sensor_xy[sensor, 1],
                   s * layout.sensor_xy[sensor, 0] + c * layout.sensor_xy[sensor, 1]]  # fmt: skip
    forward, lateral = IR_PROBE_POINTS_MM[..., 0] / 1000, IR_PROBE_POINTS_MM[..., 1] / 1000
    points = origin + np.stack([np.cos(yaw) * forward - np.sin(yaw) * lateral,
                                np.sin(yaw) * forward + np.cos(yaw) * lateral], axis=-1)  # fmt: skip
    along = np.linspace(0.0, 1.0, 400)[:, None, None, None]  # the sight line from the sensor to each point
    sight = origin + along * (points - origin)
    inside = (obstacle_distance(layout, sight.reshape(-1, 2)).reshape(400, 3, 5) == 0).any(axis=0)
    first = [IR_PROBE_VALUES[chain][np.argmax(inside[chain])] if inside[chain].any() else 0.0 for chain in range(3)]
    return min(sum(first), 1023.0)


def assert_reads_the_probe_table(world: BatchedWorld, poses: np.ndarray, repeats: int = 4) -> list[float]:
    """Every sensor of every robot reads the probe table's value within Michel's noise, over a few looks."""
    expected = np.array([[probe_table_reading(world, p[:2], p[2], i) for i in range(8)] for p in poses])
    for _ in range(repeats):
        reading = world.observe_still().proximity * 1023
        low = np.where(expected < 7, 0, np.where(expected >= 1023, 1023, np.floor(expected * 0.9)))
        high = np.where(expected < 7, 6, np.minimum(np.ceil(expected * 1.1), 1023))
        bad = (reading < low - 1e-9) | (reading > high + 1e-9)
        assert not bad.any(), f"readings {reading[bad]} where the probe table gives {expected[bad]}"
    return expected


def test_a_flat_wall_ahead_reads_the_probe_table():
    # The front sensors s2, s3 (24.5 mm ahead of the centre) facing the east wall at known distances.
    distances = np.array([0.002, 0.006, 0.010, 0.018, 0.029, 0.036, 0.043, 0.050, 0.057, 0.065])
    poses = np.array([[0.5 - 0.0245 - d, -0.3, EAST] for d in distances])
    world = placed(poses)
    expected = assert_reads_the_probe_table(world, poses)
    # SPEC §1's worked values: a flat wall 29 mm ahead reads ≈ 770, 36 mm ≈ 280, 50 mm ≈ 40; beyond 58 mm nothing.
    assert expected[[4, 5, 7, 9], 2].tolist() == [770.0, 280.0, 40.0, 0.0]
    assert expected[0, 2] == 1023.0


def test_a_corner_a_lamp_and_bricks_read_the_probe_table():
    rng = np.random.default_rng(3)
    corner = [[0.5 - rng.uniform(0.03, 0.07), 0.5 - rng.uniform(0.03, 0.07), rng.uniform(0, np.pi / 2)]
              for _ in range(6)]  # fmt: skip
    # Facing lamp_2 from its nest's opening, straight and oblique, and beside its nest's outer side wall.
    lamp = [[LAMP2[0] + dx, LAMP2[1] + 0.0445 + gap, SOUTH + turn]
            for dx, gap, turn in [(0, 0.002, 0), (0, 0.02, 0), (0.01, 0.01, 0.4), (-0.015, 0.005, -0.6)]]  # fmt: skip
    bricks = [[0.25 + 0.0275 + 0.01, LAMP2[1] + 0.03, WEST + 0.3]]
    poses = np.array(corner + lamp + bricks)
    world = placed(poses)
    expected = assert_reads_the_probe_table(world, poses)
    assert (expected > 0).sum(axis=1).min() >= 2  # every pose sees its obstacle on two sensors or more


def test_with_nothing_in_range_every_sensor_reads_noise_below_7():
    world = placed([[0.0, 0.1, 0.3], [-0.1, 0.3, -2.0]])
    readings = np.array([world.step(np.zeros((2, 2))).proximity * 1023 for _ in range(200)])
    assert set(np.unique(readings)) == set(range(7))  # a random integer 0 … 6


# --- the wheel servos ------------------------------------------------------------------------------------------------


def test_a_stop_from_full_speed_does_not_spring_back():
    world = placed([[0.0, 0.1, EAST], [-0.2, 0.3, NORTH]])
    run(world, [1, 1], 30)
    xy = np.array([o.xy for o in run(world, [0, 0], 10)])  # (10, N, 2)
    heading = np.array([EAST, NORTH])
    along = xy @ np.array([np.cos(heading), np.sin(heading)])  # (10, N, N): each robot along each heading
    along = along[:, np.arange(2), np.arange(2)]
    back = along.max(axis=0) - along[-1]
    assert np.all(back < 0.001), f"moved back {back * 1000} mm after stopping"
    assert np.all(np.abs(np.diff(along[-3:], axis=0)) < 1e-4), "and is at rest"


# --- readings of the lamps' rules (WorldConfig.lamp_spent_by, window_reopens; docs/departures.md) ---------------


def _push_at_lamp(steps: int, **overrides) -> list:
    """A robot at lamp_2's face, driving into it with its front (its rear sensors see nothing: it eats nothing)."""
    world = placed([LAMP2[0], LAMP2[1] + TOUCH + 0.005, SOUTH], **overrides)
    world.core.state.energy[:] = 0.5
    return world, run(world, [0.3, 0.3], steps)


def test_pushing_on_opens_window_after_window_until_a_new_hit_is_needed():
    _, pushed = _push_at_lamp(3 * WorldConfig().window_steps)
    _, leaving = _push_at_lamp(3 * WorldConfig().window_steps, window_reopens="after-leaving")
    assert sum(o.opened[0, 2] for o in pushed) == 3  # back to back, while the robot keeps pushing
    assert sum(o.opened[0, 2] for o in leaving) == 1  # contact never broke: one window
    # Nothing but the windows differs: the same poses, readings of the obstacles and energy (none was eaten).
    for a, b in zip(pushed, leaving, strict=True):
        np.testing.assert_array_equal(a.xy, b.xy)
        np.testing.assert_array_equal(a.energy, b.energy)


def test_a_window_not_eaten_from_is_not_spent():
    world, pushed = _push_at_lamp(3 * WorldConfig().window_steps)
    assert sum(o.gained[0] for o in pushed) == 0  # facing the lamp: nothing eaten
    assert world.core.state.windows_left[0, 2] == WorldConfig().windows_per_lamp - 3
    world, pushed = _push_at_lamp(3 * WorldConfig().window_steps, lamp_spent_by="eaten-windows")
    assert sum(o.opened[0, 2] for o in pushed) == 3
    assert world.core.state.windows_left[0, 2] == WorldConfig().windows_per_lamp
    # An eaten window is spent as it closes.
    world = placed([LAMP2[0], LAMP2[1] + TOUCH + 0.01, SOUTH], lamp_spent_by="eaten-windows")
    world.core.state.energy[:] = 0.5
    observations = _bump_and_soak(world)
    assert sum(o.gained[0] for o in observations) > 0
    assert world.core.state.windows_left[0, 2] == WorldConfig().windows_per_lamp - 1


def test_a_lamp_holding_energy_is_spent_by_what_is_taken_and_goes_dark_when_empty():
    config = WorldConfig(lamp_spent_by="energy-taken", lamp_energy_per_window=0.02, windows_per_lamp=5)
    world = placed([LAMP2[0], LAMP2[1] + TOUCH + 0.01, SOUTH], **dataclasses.asdict(config))
    world.core.state.energy[:] = 0.2
    assert world.core.state.lamp_store[0, 2] == pytest.approx(0.1)  # K × 0.02
    taken = 0.0
    for _ in range(20):
        observations = _bump_and_soak(world)
        taken += sum(o.gained[0] for o in observations)
        if not observations[-1].lamp_lit[0, 2]:
            break
        run(world, [1.0, -1.0], 16)  # face the lamp again
    assert taken == pytest.approx(0.1)  # all it held, and not more
    assert world.core.state.recovery_steps_left[0, 2] > 0  # dark until it recovers
    assert world.core.state.windows_left[0, 2] == 5  # windows count nothing in this reading


def test_the_readings_are_checked():
    for field, value in (("lamp_spent_by", "opened"), ("window_reopens", "leave"), ("lamp_energy_per_window", 0)):
        with pytest.raises(ValueError, match=field):
            WorldConfig(**{field: value})
