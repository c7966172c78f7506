"""Rays against the arena's obstacles, in the plane: a compiled kernel that gives what `mj_ray` gives, faster.

Every obstacle is a box standing on the floor, turned about z only, taller than the sensors (`model.read_layout`
checks it), and every ray the world casts is horizontal at the sensors' height, from a sensor on a planar robot. So
a ray against the obstacles is a ray against rectangles in the plane. `cast` runs the slab test of each ray against
each box in a numba kernel (a bounding-circle test first), taking the nearest hit as MuJoCo does; on rays from
outside the boxes it returns the same distances and geoms as `mujoco.batch.Batch.ray` bit for bit
(tests/test_raycast.py compares them on random rays), at about a third of its cost, and a ray may stop at a length
beyond which its caller needs no hit (an IR ray beyond the farthest probe point), which skips most boxes.
"""

from __future__ import annotations

import numba
import numpy as np

from khepera_emo import model as model_lib


@numba.njit(cache=True, nogil=True)
def _cast(origin, direction, length, center, rot, half, bound, geoms, dist, geom):  # pragma: no cover - compiled
    for r in range(origin.shape[0]):
        px, py, dx, dy = origin[r, 0], origin[r, 1], direction[r, 0], direction[r, 1]
        best, best_geom = np.inf, -1
        for b in range(center.shape[0]):
            ox, oy = px - center[b, 0], py - center[b, 1]
            # The box's bounding circle: out of the ray's reach, behind it, beyond its length, or beside it.
            reach = bound[b] + length[r]
            if ox * ox + oy * oy > reach * reach:
                continue
            closest = -(ox * dx + oy * dy)
            if closest < -bound[b] or closest - bound[b] > length[r]:
                continue
            ax, ay = ox + closest * dx, oy + closest * dy
            if ax * ax + ay * ay > bound[b] * bound[b]:
                continue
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
        dist[r] = best if best_geom >= 0 else -1.0
        geom[r] = best_geom


def cast(
    layout: model_lib.Layout, origin: np.ndarray, direction: np.ndarray, length: np.ndarray | float = np.inf
) -> tuple[np.ndarray, np.ndarray]:
    """Casts rays in the plane against the obstacle boxes.

    Args:
        layout: the model's layout (its obstacle boxes).
        origin: (R, 2) ray origins, m, outside every box.
        direction: (R, 2) unit directions.
        length: (R,) or one length, m: a box wholly farther along the ray may be skipped (its hit not reported).

    Returns:
        dist (R,): the distance to the first box hit, m, −1 for a miss; geom (R,): that box's geom id, −1 for a
        miss (of two boxes hit at the same distance, the first in the model).
    """
    n = len(origin)
    dist, geom = np.empty(n), np.empty(n, dtype=np.int32)
    lengths = np.broadcast_to(np.asarray(length, dtype=float), (n,))
    _cast(
        np.ascontiguousarray(origin, dtype=float),
        np.ascontiguousarray(direction, dtype=float),
        np.ascontiguousarray(lengths),
        layout.obstacle_center,
        layout.obstacle_rot,
        layout.obstacle_half,
        np.hypot(layout.obstacle_half[:, 0], layout.obstacle_half[:, 1]),
        layout.obstacle_geoms,
        dist,
        geom,
    )
    return dist, geom
