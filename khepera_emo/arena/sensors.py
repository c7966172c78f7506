"""The Khepera's eight IR and eight ambient-light readings (SPEC §1), batched over robots, in one compiled kernel.

The readings are Michel's Khepera simulator's: an IR sensor samples three chains of probe points and reads the
value of each chain's first point inside an obstacle; a light sensor's reading drops for every lit lamp it sees
within range and ±60° of its axis. `read` runs two numba kernels: the first places the sensors and finds the
distance and direction to every lamp, the second, after numpy's arctan2 has turned those into angles, does the rest
for every robot: the IR rays
against the obstacle boxes (`raycast.near_boxes`, `raycast.first_hit`), the probe table, each line of sight to a
lamp, and the noise. The kernel does the same floating-point operations in the same order as the numpy code it
replaced (tests/test_sensors.py keeps that code as its reference and compares them bit for bit); `np.arctan2` stays
in numpy, whose SIMD arctan2 rounds differently from the C library's.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numba
import numpy as np

from khepera_emo.arena import model as model_lib
from khepera_emo.arena import raycast
from khepera_emo.config import N_SENSORS, RobotConfigs

# Readings of Michel's Khepera simulator (SPEC §1).
PROXIMITY_MAX = 1023.0  # IR reading when touching
LIGHT_DARK = 500.0  # ambient-light reading in the dark
LIGHT_BRIGHTEST = 50.0  # ambient-light reading at its brightest
LIGHT_DROP = LIGHT_DARK - LIGHT_BRIGHTEST  # the most a lamp can lower a reading
REAR_SENSORS = (6, 7)  # the two rear sensors, through which energy is taken (§3.1)

# Michel's IR probe model (SPEC §1, the 2-D simulator's IRSensorDistanceValue): three chains of five probe points
# in the sensor's frame (forward, lateral; mm), nearest first, and the value each point gives when it is the chain's
# first point inside an obstacle. The reading is the sum of the three chains' values, capped at 1023.
IR_PROBE_POINTS_MM = np.array(
    [
        [(4, 4), (8, 8), (16, 10), (26, 14), (40, 18)],  # left
        [(12, 0), (20, 0), (32, 0), (44, 0), (58, 0)],  # centre
        [(4, -4), (8, -8), (16, -10), (26, -14), (40, -18)],  # right
    ],
    dtype=float,
)
IR_PROBE_VALUES = np.array(
    [[1023, 800, 600, 400, 60], [900, 750, 650, 160, 40], [1023, 800, 600, 400, 60]], dtype=float
)
# A reading below this is noise: replaced by a random integer 0 … IR_NOISE_FLOOR − 1 (SPEC §1).
IR_NOISE_FLOOR = 7
# The kernel sums a sensor's light drops lamp by lamp, as numpy's sum does for fewer than 8 terms (it sums 8 or more
# pairwise).
_MAX_LAMPS = 7


@dataclasses.dataclass(frozen=True)
class IRProbeRays:
    """Michel's probe points as rays from the sensor: one ray per distinct probe direction (SPEC §1).

    A probe point counts as inside an obstacle when the ray towards it hits an obstacle at or before the point's
    distance (in the plane, for convex obstacles, the same as the point lying inside or behind the obstacle's
    near face).

    Attributes:
        angle: (n_rays,) ray directions off the sensor's axis, rad (9 rays: the centre chain's axis and four
            directions on each side).
        ray: (3, 5) the ray of each probe point (index into angle).
        distance: (3, 5) each probe point's distance from the sensor, m.
        reach: the farthest probe point, m: a sensor reads nothing with no obstacle this near.
    """

    angle: np.ndarray
    ray: np.ndarray
    distance: np.ndarray
    reach: float


class SensorParams(NamedTuple):
    """The world's constants the sensors' kernel reads, each an (N,) array of every robot's value: an IR ray's
    length (m), the IR and light noise levels, the light sensors' range (m) and half angle (rad)."""

    ir_reach: np.ndarray
    proximity_noise: np.ndarray
    light_range: np.ndarray
    half_angle: np.ndarray
    light_noise: np.ndarray

    @classmethod
    def of(cls, configs: RobotConfigs, ir_reach: float) -> SensorParams:
        """The record of each robot's world config (`config.RobotConfigs`), with the IR rays' length (m)."""

        def build() -> SensorParams:
            column = configs.column
            reach = np.full(len(configs), float(ir_reach))
            return cls(
                reach,
                column("proximity_noise"),
                column("light_range"),
                np.radians(column("light_half_angle")),
                column("light_noise"),
            )

        return configs.derived(("sensors", float(ir_reach)), build)


def ir_probe_rays() -> IRProbeRays:
    """The rays that sample Michel's probe points (see `IRProbeRays`)."""
    points = IR_PROBE_POINTS_MM / 1000.0
    angles = np.round(np.degrees(np.arctan2(points[..., 1], points[..., 0])), 9)
    unique, ray = np.unique(angles, return_inverse=True)
    distance = np.hypot(points[..., 0], points[..., 1])
    return IRProbeRays(np.radians(unique), ray.reshape(points.shape[:2]), distance, float(distance.max()))


def read(
    layout: model_lib.Layout,
    params: SensorParams,
    probes: IRProbeRays,
    xy: np.ndarray,
    heading: np.ndarray,
    lit: np.ndarray,
    window_open: np.ndarray,
    noise: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """IR and light readings of SPEC §1 for n robots.

    Args:
        layout: the model's layout (sensor poses, lamps, obstacle boxes).
        params: the n robots' constants (`SensorParams`: IR rays' length, light range and angle, noise levels); an
            IR ray's length is at least `probes.reach` (a hit beyond it reads nothing).
        probes: the IR probe rays (`ir_probe_rays`).
        xy: (n, 2) robot centres, m.
        heading: (n,) yaws, rad.
        lit: (n, n_lamps) the lamp is lit.
        window_open: (n, n_lamps) the lamp's release window is open.
        noise: (n, 16) U(0, 1) draws: 8 for the IR readings, then 8 for the light readings.

    Returns:
        proximity (n, 8) and light (n, 8), normalised and noisy; and (n, 8) the noise-free normalised
        light of the lamps whose window is open (what the rear sensors feed on).

    Raises:
        ValueError: the model has more lamps than the kernel sums in numpy's order (7), or params of another number
            of robots than xy.
    """
    if layout.n_lamps > _MAX_LAMPS:
        raise ValueError(f"the model has {layout.n_lamps} lamps: expected at most {_MAX_LAMPS}")
    if any(len(values) != len(xy) for values in params):
        raise ValueError(f"params of {len(params.light_range)} robots: expected one value per robot ({len(xy)})")
    n, n_lamps = len(xy), layout.n_lamps
    sensor_xy, sensor_yaw = np.empty((n, N_SENSORS, 2)), np.empty((n, N_SENSORS))
    lamp_dist, los_x, los_y = (np.empty((n, N_SENSORS, n_lamps)) for _ in range(3))
    _geometry(
        np.ascontiguousarray(xy, dtype=float),
        np.ascontiguousarray(heading, dtype=float),
        layout.sensor_xy,
        layout.sensor_yaw,
        layout.lamp_xy,
        sensor_xy,
        sensor_yaw,
        lamp_dist,
        los_x,
        los_y,
    )
    # The angle off each sensor's axis to each lamp (wrapped into [−π, π) by the kernel): numpy's arctan2.
    angle = np.arctan2(los_y, los_x) - sensor_yaw[:, :, None]

    proximity, light, window_light = np.empty((n, N_SENSORS)), np.empty((n, N_SENSORS)), np.empty((n, N_SENSORS))
    # The farthest each robot's sensors can see an obstacle or a lamp from its centre, m (1 mm spare against
    # rounding).
    robot_reach = float(np.hypot(*layout.sensor_xy.T).max()) + np.maximum(params.ir_reach, params.light_range) + 0.001
    _read(
        np.ascontiguousarray(xy, dtype=float),
        robot_reach,
        sensor_xy,
        sensor_yaw,
        lamp_dist,
        angle,
        los_x,
        los_y,
        np.ascontiguousarray(lit),
        np.ascontiguousarray(window_open),
        np.ascontiguousarray(noise, dtype=float),
        probes.angle,
        probes.ray,
        probes.distance,
        IR_PROBE_VALUES,
        params,
        layout.obstacle_center,
        layout.obstacle_rot,
        layout.obstacle_half,
        layout.obstacle_bound,
        layout.obstacle_geoms,
        layout.lamp_geoms,
        proximity,
        light,
        window_light,
    )
    return proximity, light, window_light


@numba.njit(cache=True, nogil=True)
def _geometry(  # pragma: no cover - compiled
    xy, heading, robot_sensor_xy, robot_sensor_yaw, lamp_xy, sensor_xy, sensor_yaw, lamp_dist, los_x, los_y
):
    """Each sensor's position (n, 8, 2) and axis (n, 8) in the world, and the distance (n, 8, L) and unit direction
    (los_x, los_y) from each sensor to each lamp's centre."""
    for r in range(xy.shape[0]):
        cos_h, sin_h = math.cos(heading[r]), math.sin(heading[r])
        for i in range(robot_sensor_xy.shape[0]):
            sx, sy = robot_sensor_xy[i, 0], robot_sensor_xy[i, 1]
            px = xy[r, 0] + cos_h * sx - sin_h * sy
            py = xy[r, 1] + sin_h * sx + cos_h * sy
            sensor_xy[r, i, 0], sensor_xy[r, i, 1] = px, py
            sensor_yaw[r, i] = heading[r] + robot_sensor_yaw[i]
            for lamp in range(lamp_xy.shape[0]):
                tx, ty = lamp_xy[lamp, 0] - px, lamp_xy[lamp, 1] - py
                dist = math.sqrt(tx * tx + ty * ty)
                lamp_dist[r, i, lamp] = dist
                los_x[r, i, lamp], los_y[r, i, lamp] = tx / dist, ty / dist


@numba.njit(cache=True, nogil=True)
def _read(  # pragma: no cover - compiled
    xy,
    robot_reach,
    sensor_xy,
    sensor_yaw,
    lamp_dist,
    angle,
    los_x,
    los_y,
    lit,
    window_open,
    noise,
    probe_angle,
    probe_ray,
    probe_distance,
    probe_values,
    params,
    center,
    rot,
    half,
    bound,
    geoms,
    lamp_geoms,
    proximity,
    light,
    window_light,
):
    n_boxes, n_rays, n_lamps = center.shape[0], probe_angle.shape[0], lamp_geoms.shape[0]
    near = np.empty(n_boxes, dtype=np.int64)
    every_box = np.arange(n_boxes)
    robot_near = np.empty(n_boxes, dtype=np.int64)
    ray_dist = np.empty(n_rays)
    for r in range(sensor_xy.shape[0]):
        ir_reach, proximity_noise, light_range = params.ir_reach[r], params.proximity_noise[r], params.light_range[r]
        half_angle, light_noise = params.half_angle[r], params.light_noise[r]
        # The boxes within `robot_reach` of the robot's centre: every box an IR ray or a line of sight to a lamp in
        # range can hit first (a box farther from every sensor than the lamp cannot be hit before it), in model
        # order, so that the sensors below test only these and find what testing every box would find.
        n_robot = raycast.near_boxes(
            xy[r, 0], xy[r, 1], robot_reach[r], every_box, n_boxes, center, rot, half, robot_near
        )
        for s in range(sensor_xy.shape[1]):
            px, py = sensor_xy[r, s, 0], sensor_xy[r, s, 1]

            # IR (SPEC §1): each chain's first probe point at or beyond its ray's hit gives the chain's value.
            n_near = raycast.near_boxes(px, py, ir_reach, robot_near, n_robot, center, rot, half, near)
            for k in range(n_rays):
                if n_near == 0:  # most sensors: nothing within an IR ray's length
                    ray_dist[k] = np.inf
                    continue
                yaw = sensor_yaw[r, s] + probe_angle[k]
                hit = raycast.first_hit(
                    px, py, math.cos(yaw), math.sin(yaw), near, n_near, center, rot, half, bound, geoms
                )[0]
                ray_dist[k] = hit if hit >= 0 else np.inf
            reading = 0.0
            for chain in range(probe_ray.shape[0]):
                for point in range(probe_ray.shape[1]):
                    if ray_dist[probe_ray[chain, point]] <= probe_distance[chain, point]:
                        reading += probe_values[chain, point]
                        break
            reading = min(reading, PROXIMITY_MAX)
            # Michel's noise: below 7 a random integer 0 … 6, 1023 stays, else × U(1 − x, 1 + x), capped.
            u = noise[r, s]
            if reading < IR_NOISE_FLOOR:
                reading = math.floor(u * IR_NOISE_FLOOR)
            elif reading < PROXIMITY_MAX:
                reading = min(reading * (1.0 + proximity_noise * (2.0 * u - 1.0)), PROXIMITY_MAX)
            proximity[r, s] = reading / PROXIMITY_MAX

            # Light (SPEC §1): a lit lamp within range and ±60° whose line of sight first hits the lamp itself
            # lowers the reading by 450 · cos(1.5 · angle) · (range − dist) / range.
            total, fed = 0.0, 0.0
            for lamp in range(n_lamps):
                dist = lamp_dist[r, s, lamp]
                off_axis = (angle[r, s, lamp] + np.pi) % (2 * np.pi) - np.pi
                drop = 0.0
                if lit[r, lamp] and dist < light_range and abs(off_axis) < half_angle:
                    seen = raycast.first_hit(
                        px,
                        py,
                        los_x[r, s, lamp],
                        los_y[r, s, lamp],
                        robot_near,
                        n_robot,
                        center,
                        rot,
                        half,
                        bound,
                        geoms,
                    )[1]
                    if seen == lamp_geoms[lamp]:
                        drop = LIGHT_DROP * math.cos(1.5 * off_axis) * (light_range - dist) / light_range
                total += drop
                fed += drop * (1.0 if window_open[r, lamp] else 0.0)
            reading = max(LIGHT_BRIGHTEST, LIGHT_DARK - total)
            reading = min(
                max(reading * (1.0 + light_noise * (2.0 * noise[r, N_SENSORS + s] - 1.0)), LIGHT_BRIGHTEST), LIGHT_DARK
            )
            light[r, s] = (LIGHT_DARK - reading) / LIGHT_DROP
            window_light[r, s] = min(1.0, fed / LIGHT_DROP)
