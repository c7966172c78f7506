"""The compiled readings (`sensors.py`) give what the numpy code they replaced gave, bit for bit.

`reference_read` below is that numpy code (world.py before the kernel), kept here as the oracle: every reading of
many random robots, near walls, bricks and lamps, with random lamp states and noise, must match it to the last bit
(the kernel does the same floating-point operations in the same order).
"""

from __future__ import annotations

import numpy as np
import pytest

from khepera_emo.arena import model as model_lib
from khepera_emo.arena import raycast, sensors
from khepera_emo.arena.sensors import IR_PROBE_VALUES, LIGHT_BRIGHTEST, LIGHT_DARK, LIGHT_DROP, PROXIMITY_MAX
from khepera_emo.arena.world import BatchedWorld, obstacle_distance
from khepera_emo.config import N_SENSORS, RobotConfigs, WorldConfig


def reference_read(world: BatchedWorld, xy, heading, lit, window_open, noise):
    """The numpy readings of SPEC §1 (world.py's `_readings` before the kernel), with `raycast.cast`."""
    cfg, layout, probes, reach = world.config, world.layout, world.core._probes, world.core._ir_reach
    n, n_lamps = len(xy), layout.n_lamps
    cos_h, sin_h = np.cos(heading)[:, None], np.sin(heading)[:, None]
    sx, sy = layout.sensor_xy[:, 0][None], layout.sensor_xy[:, 1][None]
    sensor_xy = np.stack([xy[:, :1] + cos_h * sx - sin_h * sy, xy[:, 1:] + sin_h * sx + cos_h * sy], -1)
    sensor_yaw = heading[:, None] + layout.sensor_yaw[None]
    to_lamp = layout.lamp_xy[None, None] - sensor_xy[:, :, None]
    lamp_dist = np.linalg.norm(to_lamp, axis=3)
    los_dir = to_lamp / lamp_dist[..., None]
    angle = np.arctan2(los_dir[..., 1], los_dir[..., 0]) - sensor_yaw[:, :, None]
    angle = (angle + np.pi) % (2 * np.pi) - np.pi
    candidate = (
        lit[:, None, :] & (lamp_dist < cfg.light_range) & (np.abs(angle) < np.radians(cfg.light_half_angle))
    ).reshape(n, -1)
    ir_yaw = (sensor_yaw[:, :, None] + probes.angle).reshape(n * N_SENSORS, -1)
    ir_dir = np.stack([np.cos(ir_yaw), np.sin(ir_yaw)], axis=2)
    ir_dist = raycast.cast(layout, sensor_xy.reshape(-1, 2), ir_dir, reach)[0]
    pairs = candidate.ravel()
    los_origin = np.repeat(sensor_xy.reshape(-1, 2), n_lamps, axis=0)[pairs]
    los_geom = raycast.cast(layout, los_origin, los_dir.reshape(-1, 1, 2)[pairs])[1][:, 0]

    hit = np.where(ir_dist >= 0, ir_dist, np.inf).reshape(n, N_SENSORS, -1)[..., probes.ray]
    inside = hit <= probes.distance
    value = np.where(inside.any(axis=3), IR_PROBE_VALUES[np.arange(3), inside.argmax(axis=3)], 0.0)
    reading = np.minimum(value.sum(axis=2), PROXIMITY_MAX)
    uniforms = noise[:, :N_SENSORS]
    floor = np.floor(uniforms * sensors.IR_NOISE_FLOOR)
    scaled = np.minimum(reading * (1.0 + cfg.proximity_noise * (2.0 * uniforms - 1.0)), PROXIMITY_MAX)
    noisy = np.where(reading < sensors.IR_NOISE_FLOOR, floor, np.where(reading >= PROXIMITY_MAX, PROXIMITY_MAX, scaled))
    proximity = noisy / PROXIMITY_MAX

    seen = np.zeros((n, N_SENSORS * n_lamps), dtype=bool)
    lamp_of_pair = np.broadcast_to(layout.lamp_geoms, (n, N_SENSORS, n_lamps)).reshape(n, -1)
    seen[candidate] = los_geom == lamp_of_pair[candidate]
    seen = seen.reshape(n, N_SENSORS, n_lamps)
    drop = np.where(seen, LIGHT_DROP * np.cos(1.5 * angle) * (cfg.light_range - lamp_dist) / cfg.light_range, 0.0)
    reading = np.maximum(LIGHT_BRIGHTEST, LIGHT_DARK - drop.sum(axis=2))
    light_noise = 1.0 + cfg.light_noise * (2.0 * noise[:, N_SENSORS:] - 1.0)
    reading = np.clip(reading * light_noise, LIGHT_BRIGHTEST, LIGHT_DARK)
    light = (LIGHT_DARK - reading) / LIGHT_DROP
    window_light = np.minimum(1.0, (drop * window_open[:, None, :]).sum(axis=2) / LIGHT_DROP)
    return proximity, light, window_light


def random_poses(layout: model_lib.Layout, rng: np.random.Generator, n: int) -> np.ndarray:
    """Free poses, half of them near lamps (where the light and its lines of sight matter)."""
    poses = []
    while len(poses) < n:
        if len(poses) % 2:
            xy = layout.lamp_xy[rng.integers(layout.n_lamps)] + rng.uniform(-0.12, 0.12, 2)
        else:
            xy = rng.uniform(layout.obstacle_center.min(axis=0), layout.obstacle_center.max(axis=0))
        if obstacle_distance(layout, xy[None])[0] > layout.robot_radius:
            poses.append((*xy, rng.uniform(-np.pi, np.pi)))
    return np.array(poses)


@pytest.mark.parametrize("config", [WorldConfig(), WorldConfig(light_range=0.6, light_half_angle=45.0)])
def test_the_kernel_reads_what_the_numpy_code_read(config):
    world = BatchedWorld(1, seed=0, config=config)
    rng = np.random.default_rng(7)
    n, n_lamps = 4000, world.layout.n_lamps
    poses = random_poses(world.layout, rng, n)
    lit = rng.random((n, n_lamps)) < 0.8
    window_open = rng.random((n, n_lamps)) < 0.5
    noise = rng.random((n, 2 * N_SENSORS))
    noise[::5, :N_SENSORS] = 0.0  # the ends of the noise draws' range
    noise[1::5] = np.nextafter(1.0, 0.0)
    xy, heading = poses[:, :2], poses[:, 2]
    params = sensors.SensorParams.of(RobotConfigs.of(config, n), world.core._ir_reach)  # one setting, n robots
    got = sensors.read(world.layout, params, world.core._probes, xy, heading, lit, window_open, noise)
    expected = reference_read(world, xy, heading, lit, window_open, noise)
    for name, a, b in zip(("proximity", "light", "window light"), got, expected, strict=True):
        np.testing.assert_array_equal(a, b, err_msg=name)
    # The poses were varied enough to test every branch: near and far obstacles, seen and hidden lamps.
    proximity, light, window_light = got
    assert (proximity == 1.0).any() and (proximity < IR_PROBE_VALUES.min() / PROXIMITY_MAX).any()
    assert ((proximity > 0.1) & (proximity < 1.0)).any()
    assert (light > 0.5).any() and (window_light > 0).any() and (window_light < light).any()


def test_a_noise_draw_per_reading_is_taken_from_its_column():
    """Each sensor's noise comes from its own column: changing one draw changes one reading."""
    world = BatchedWorld(1, seed=0)
    layout = world.layout
    xy = layout.lamp_xy[:1] + 0.3 * layout.lamp_axis[:1]
    heading = np.arctan2(-layout.lamp_axis[:1, 1], -layout.lamp_axis[:1, 0]) + np.pi  # rear towards the lamp
    lit, window_open = np.ones((1, layout.n_lamps), bool), np.ones((1, layout.n_lamps), bool)
    noise = np.full((1, 2 * N_SENSORS), 0.5)
    base = world.core._read(xy, heading, lit, window_open, noise)
    moved_columns = []
    for column in range(2 * N_SENSORS):
        changed = noise.copy()
        changed[0, column] = 0.99
        proximity, light, _ = world.core._read(xy, heading, lit, window_open, changed)
        moved = np.concatenate([proximity != base[0], light != base[1]], axis=1)[0]
        assert set(np.flatnonzero(moved)) <= {column}, f"noise column {column} moved readings {np.flatnonzero(moved)}"
        moved_columns += list(np.flatnonzero(moved))
    assert len(moved_columns) >= N_SENSORS, f"only the noise columns {moved_columns} changed a reading"


def test_too_many_lamps_for_the_kernel_are_refused():
    world = BatchedWorld(1, seed=0)
    layout = world.layout
    many = type(layout)(**{**layout.__dict__, "lamp_geoms": np.arange(8)})
    one = np.zeros((1, 8), dtype=bool)
    with pytest.raises(ValueError, match="8 lamps: expected at most 7"):
        params = sensors.SensorParams.of(RobotConfigs.of(WorldConfig(), 1), 0.06)
        sensors.read(many, params, world.core._probes, np.zeros((1, 2)), np.zeros(1), one, one, np.zeros((1, 16)))
