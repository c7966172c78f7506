"""Rays against the arena's obstacles, in the plane: a compiled kernel that gives what `mj_ray` gives, faster.

Every obstacle is a box standing on the floor, turned about z only, taller than the sensors (`model.read_layout`
checks it), and every ray the world casts is horizontal at the sensors' height, from a sensor on a planar robot. So
a ray against the obstacles is a ray against rectangles in the plane. `cast` runs the slab test of each ray against
each box in a numba kernel and takes the nearest hit, as MuJoCo does; it skips the boxes farther from a fan's origin
than its rays' length (an IR sensor's rays need no hit beyond its farthest probe point, so most sensors test no box
at all) and, per ray, the boxes whose bounding circle the ray misses. On rays from outside the boxes it returns the
same distances and geoms as `mujoco.batch.Batch.ray` bit for bit (tests/test_raycast.py compares them on random
rays). `obstacle_distance` uses the same point-to-box distance for the start poses' clearance.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from khepera_emo.arena import model as model_lib


@numba.njit(cache=True, nogil=True, inline="always")
def _box_distance_sq(px, py, b, center, rot, half):  # pragma: no cover - compiled
    """The squared distance from (px, py) to box b in the plane, m² (0 inside it)."""
    ox, oy = px - center[b, 0], py - center[b, 1]
    out_a = max(abs(ox * rot[b, 0, 0] + oy * rot[b, 1, 0]) - half[b, 0], 0.0)
    out_c = max(abs(ox * rot[b, 0, 1] + oy * rot[b, 1, 1]) - half[b, 1], 0.0)
    return out_a * out_a + out_c * out_c


@numba.njit(cache=True, nogil=True, inline="always")
def near_boxes(px, py, length, among, n_among, center, rot, half, near):  # pragma: no cover - compiled
    """Writes into `near` the boxes of `among[:n_among]` within `length` of (px, py) (the distance to the box itself,
    not to its bounding circle: long walls' circles would reach almost everywhere), in their order; returns how many
    there are."""
    n_near = 0
    for k in range(n_among):
        if _box_distance_sq(px, py, among[k], center, rot, half) <= length * length:
            near[n_near] = among[k]
            n_near += 1
    return n_near


@numba.njit(cache=True, nogil=True)
def _nearest_box_distance(points, center, rot, half, out):  # pragma: no cover - compiled
    for i in range(points.shape[0]):
        nearest = np.inf
        for b in range(center.shape[0]):
            nearest = min(nearest, _box_distance_sq(points[i, 0], points[i, 1], b, center, rot, half))
        out[i] = math.sqrt(nearest)


def obstacle_distance(layout: model_lib.Layout, xy: np.ndarray) -> np.ndarray:
    """(M, 2) points → (M,) distance to the nearest obstacle box in the plane, m (0 inside one)."""
    out = np.empty(len(xy))
    _nearest_box_distance(
        np.ascontiguousarray(xy, dtype=float), layout.obstacle_center, layout.obstacle_rot, layout.obstacle_half, out
    )
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def first_hit(px, py, dx, dy, near, n_near, center, rot, half, bound, geoms):  # pragma: no cover - compiled
    """The nearest of the listed boxes that the ray from (px, py) along unit (dx, dy) hits: (distance m, geom id),
    or (−1, −1) for a miss; of two hits at the same distance, the first listed."""
    best, best_geom = np.inf, -1
    for k in range(n_near):
        b = near[k]
        ox, oy = px - center[b, 0], py - center[b, 1]
        # The bounding circle first: behind the ray, or beside it.
        closest = -(ox * dx + oy * dy)
        ax, ay = ox + closest * dx, oy + closest * dy
        if closest < -bound[b] or ax * ax + ay * ay > bound[b] * bound[b]:
            continue
        # The slab test along the box's two axes.
        enter, leave, miss = -np.inf, np.inf, False
        for axis in range(2):
            offset = ox * rot[b, 0, axis] + oy * rot[b, 1, axis]
            slope = dx * rot[b, 0, axis] + dy * rot[b, 1, axis]
            if slope == 0.0:
                miss = miss or abs(offset) > half[b, axis]
            else:
                t1, t2 = (-half[b, axis] - offset) / slope, (half[b, axis] - offset) / slope
                enter, leave = max(enter, min(t1, t2)), min(leave, max(t1, t2))
        if not miss and enter <= leave and 0.0 <= enter < best:
            best, best_geom = enter, geoms[b]
    return (best, best_geom) if best_geom >= 0 else (-1.0, -1)


@numba.njit(cache=True, nogil=True)
def _cast(origin, direction, length, center, rot, half, bound, geoms, dist, geom):  # pragma: no cover - compiled
    every_box = np.arange(center.shape[0])
    near = np.empty(center.shape[0], dtype=np.int64)
    for s in range(origin.shape[0]):
        px, py = origin[s, 0], origin[s, 1]
        n_near = near_boxes(px, py, length, every_box, len(every_box), center, rot, half, near)  # IR: usually none
        for r in range(direction.shape[1]):
            dist[s, r], geom[s, r] = first_hit(
                px, py, direction[s, r, 0], direction[s, r, 1], near, n_near, center, rot, half, bound, geoms
            )


def cast(
    layout: model_lib.Layout, origin: np.ndarray, direction: np.ndarray, length: float = np.inf
) -> tuple[np.ndarray, np.ndarray]:
    """Casts fans of rays in the plane against the obstacle boxes: K rays from each of S origins.

    Args:
        layout: the model's layout (its obstacle boxes).
        origin: (S, 2) origins, m, outside every box.
        direction: (S, K, 2) unit directions of each origin's rays.
        length: the rays' length, m: a box farther from an origin is skipped (its hit not reported).

    Returns:
        dist (S, K): the distance to the first box hit, m, −1 for a miss; geom (S, K): that box's geom id, −1 for
        a miss (of two boxes hit at the same distance, the first in the model).
    """
    n, k = direction.shape[:2]
    dist, geom = np.empty((n, k)), np.empty((n, k), dtype=np.int32)
    _cast(
        np.ascontiguousarray(origin, dtype=float),
        np.ascontiguousarray(direction, dtype=float),
        float(length),
        layout.obstacle_center,
        layout.obstacle_rot,
        layout.obstacle_half,
        layout.obstacle_bound,
        layout.obstacle_geoms,
        dist,
        geom,
    )
    return dist, geom
