"""The plane ray caster (`khepera_emo.arena.raycast`) against MuJoCo's own rays on the runner's model."""

from __future__ import annotations

import mujoco
import mujoco.batch
import numpy as np
import pytest

from khepera_emo.arena import model as model_lib
from khepera_emo.arena import raycast
from khepera_emo.arena.raycast import obstacle_distance
from khepera_emo.arena.world import BatchedWorld

MODEL = model_lib.compile_mjcf(model_lib.build_world_mjcf(0.05))
LAYOUT = model_lib.read_layout(MODEL, 5)


def _mujoco_rays(origin: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo's rays at the sensors' height, seeing the obstacle group only (as the world's rays did)."""
    n = len(origin)
    group = np.zeros(mujoco.mjNGROUP, dtype=np.uint8)
    group[model_lib.OBSTACLE_GROUP] = 1
    pnt = np.c_[origin, np.full(n, LAYOUT.sensor_z)][None]
    vec = np.c_[direction, np.zeros(n)][None]
    dist, geom = mujoco.batch.Batch(MODEL, 1, nthread=1).ray(pnt, vec, geomgroup=group)
    return dist[0], geom[0]


def _random_rays(n: int, seed: int, axis_aligned: bool = False) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    origin = rng.uniform(-0.6, 0.6, (4 * n, 2))  # some outside the arena, to miss it
    origin = origin[obstacle_distance(LAYOUT, origin) > 1e-4][:n]  # outside every box
    angle = rng.integers(0, 4, len(origin)) * (np.pi / 2) if axis_aligned else rng.uniform(-np.pi, np.pi, len(origin))
    direction = np.c_[np.cos(angle), np.sin(angle)]
    if axis_aligned:
        direction = np.round(direction)  # exactly parallel to the boxes' faces
    return origin, direction


@pytest.mark.parametrize("axis_aligned", [False, True])
def test_rays_hit_what_mujoco_hits_bit_for_bit(axis_aligned):
    origin, direction = _random_rays(5_000, seed=1, axis_aligned=axis_aligned)
    dist, geom = (a[:, 0] for a in raycast.cast(LAYOUT, origin, direction[:, None]))
    expected_dist, expected_geom = _mujoco_rays(origin, direction)
    assert (geom >= 0).mean() > 0.7 and (geom < 0).any()  # mostly hits, and misses from outside the arena
    np.testing.assert_array_equal(geom, expected_geom)
    np.testing.assert_array_equal(dist, expected_dist)


def test_a_short_ray_reports_every_hit_within_its_length():
    origin, direction = _random_rays(5_000, seed=2)
    fans = np.stack([direction, -direction], axis=1)  # two rays from each origin
    full, full_geom = raycast.cast(LAYOUT, origin, fans)
    dist, geom = raycast.cast(LAYOUT, origin, fans, 0.06)
    within = (full >= 0) & (full <= 0.06)
    assert within.any() and not within.all()
    np.testing.assert_array_equal(dist[within], full[within])
    np.testing.assert_array_equal(geom[within], full_geom[within])
    assert np.all((dist[~within] < 0) | (dist[~within] > 0.06))  # nothing nearer is invented


def test_the_lamps_are_obstacles_and_no_ray_is_an_empty_answer():
    assert set(LAYOUT.lamp_geoms) <= set(LAYOUT.obstacle_geoms)
    dist, geom = raycast.cast(LAYOUT, np.zeros((0, 2)), np.zeros((0, 1, 2)))
    assert dist.shape == geom.shape == (0, 1)


def test_an_obstacle_the_plane_caster_cannot_see_is_refused():
    arena = model_lib.build_world_mjcf(0.05)
    arena.find("geom", "wall_north").euler = [20, 0, 0]  # tilted about x: not a rectangle in the plane
    with pytest.raises(ValueError, match="turned about z only"):
        model_lib.read_layout(model_lib.compile_mjcf(arena), 5)


def test_obstacle_distance_is_the_numpy_formula_bit_for_bit():
    """The compiled point-to-box distance gives what world.py's numpy version (before the kernel) gave."""
    layout = BatchedWorld(1, seed=0).layout
    xy = np.random.default_rng(0).uniform(-0.7, 0.7, (20_000, 2))
    d = xy[:, None, :] - layout.obstacle_center[None]
    rot = layout.obstacle_rot
    along = np.maximum(np.abs(d[..., 0] * rot[:, 0, 0] + d[..., 1] * rot[:, 1, 0]) - layout.obstacle_half[:, 0], 0.0)
    across = np.maximum(np.abs(d[..., 0] * rot[:, 0, 1] + d[..., 1] * rot[:, 1, 1]) - layout.obstacle_half[:, 1], 0.0)
    expected = np.sqrt(along * along + across * across).min(axis=1)
    got = obstacle_distance(layout, xy)
    np.testing.assert_array_equal(got, expected)
    assert (got == 0).any() and (got > 0.1).any()  # inside boxes and far from them
