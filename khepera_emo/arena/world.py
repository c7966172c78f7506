"""The world core: readings, lamps, energy, collisions and the eight sensations, batched over robots.

One robot lives in each MjData (its own arena and lamps); every array here has a leading robot axis, so one
robot and 150 robots run the same lines. Two doors open onto this code:

- `BatchedWorld` steps N robots together with `mujoco.batch.Batch` (physics substeps in C) — the experiment's
  door;
- `task.SurvivalTask` (dm_control composer) runs a `WorldCore` with a batch of one on composer's physics.

Both call `WorldCore.command` before the physics substeps and `WorldCore.observe` after them, so the logic of
SPEC §1–3 exists once. The world knows no minds: the agent only tells it, per robot, when a behaviour was
selected (the restlessness reset, SPEC §3).

Order of a control step (SPEC §1–3), for every robot:
    1. command: clip the normalised wheel commands to [−1, 1]; motor usage u from them; wheel speeds × motor
       noise become the servo targets.
    2. physics: n_substeps substeps (10 ms each), contacts recorded on every substep.
    3. observe: pose; collision (chassis contact on any substep); bumps (contact with a lamp on any substep);
       a bump on a lit lamp with no open window opens one (W steps) and spends one of its K windows;
       IR and light readings (rays, with the lamps' lit state after the bump); energy gain through the two
       rear light sensors from lamps with an open window; window countdown, a lamp whose K-th window closes
       goes dark for R steps; energy spent; the eight sensations.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import NamedTuple

import mujoco
import mujoco.batch
import numpy as np

from khepera_emo.arena import model as model_lib
from khepera_emo.arena import sensors as sensors_lib
from khepera_emo.arena import world_step
from khepera_emo.arena.raycast import obstacle_distance
from khepera_emo.arena.sensors import REAR_SENSORS
from khepera_emo.config import N_SENSORS, RobotConfigs, WorldConfig
from khepera_emo.seeding import fill_uniform, world_generators

# Noise draws per robot per step, in this order: 2 wheels, 8 IR readings, 8 light readings.
_N_NOISE = 2 + 2 * N_SENSORS


@dataclasses.dataclass
class Observation:
    """What one control step gives, per robot (leading axis N).

    Attributes:
        xy: (N, 2) robot centre, m.
        heading: (N,) yaw, rad.
        proximity: (N, 8) normalised IR readings in [0, 1] (reading / 1023).
        light: (N, 8) normalised light readings in [0, 1] ((500 − reading) / 450).
        sensations: (N, 8) the eight sensations of SPEC §3, in config.FEELING_NAMES order.
        energy: (N,) in [0, 1].
        collision: (N,) the chassis touched an obstacle on some substep of this step.
        bumped: (N, n_lamps) the chassis touched that lamp on some substep of this step.
        lamp_lit: (N, n_lamps) the lamp is lit (not exhausted).
        window_open: (N, n_lamps) the lamp's release window was open during this step (odour released).
        opened: (N, n_lamps) the lamp's release window opened on this step.
        gained: (N,) energy gained this step.
        motor_usage: (N,) u in [0, 1].
        dead: (N,) energy reached 0 on this step (from above: a robot left at E = 0 is not dead again).
    """

    xy: np.ndarray
    heading: np.ndarray
    proximity: np.ndarray
    light: np.ndarray
    sensations: np.ndarray
    energy: np.ndarray
    collision: np.ndarray
    bumped: np.ndarray
    lamp_lit: np.ndarray
    window_open: np.ndarray
    opened: np.ndarray
    gained: np.ndarray
    motor_usage: np.ndarray
    dead: np.ndarray

    def replace_rows(self, rows: np.ndarray, other: Observation) -> None:
        """Writes `other`'s rows (one per index in `rows`) into these arrays, in place."""
        for field in dataclasses.fields(self):
            getattr(self, field.name)[rows] = getattr(other, field.name)


@dataclasses.dataclass
class CoreState:
    """The world core's own state per robot (physics state lives in MjData). Arrays of leading axis N.

    Attributes:
        energy: (N,) E in [0, 1].
        restlessness: (N,) in [0, 1].
        temperature: (N,) in [0, 1].
        windows_left: (N, n_lamps) release windows a lamp still gives before it is exhausted.
        window_steps_left: (N, n_lamps) steps left in the open window, 0 when closed.
        recovery_steps_left: (N, n_lamps) steps until an exhausted lamp is lit again, 0 when lit.
        left_lamp: (N, n_lamps) contact with the lamp broke since its last window opened (`window_reopens`).
        eaten: (N, n_lamps) energy was taken in the lamp's current or last window (`lamp_spent_by`).
        lamp_store: (N, n_lamps) energy the lamp still holds, with `lamp_spent_by` "energy-taken".
        prev_xy: (N, 2) the centre at the end of the previous step, m.
        selected: (N,) a behaviour was selected since the last step (restlessness resets at the next step).
    """

    energy: np.ndarray
    restlessness: np.ndarray
    temperature: np.ndarray
    windows_left: np.ndarray
    window_steps_left: np.ndarray
    recovery_steps_left: np.ndarray
    left_lamp: np.ndarray
    eaten: np.ndarray
    lamp_store: np.ndarray
    prev_xy: np.ndarray
    selected: np.ndarray


class _KernelParams(NamedTuple):
    """The world's constants as the step's kernels read them, one record per kernel (`world_step`)."""

    window: world_step.WindowParams
    advance: world_step.AdvanceParams
    sensation: world_step.SensationParams


def kernel_params(configs: RobotConfigs) -> _KernelParams:
    """The kernels' constant records of the robots' world configs, each field an (N,) array of every robot's value,
    built once per batch (`RobotConfigs.derived`): building them every step cost about as much as the step's sensors
    did. Kept with the configs, out of the core's state, which checkpoints walk."""
    return configs.derived(
        "kernel_params",
        lambda: _KernelParams(
            world_step.WindowParams.of(configs),
            world_step.AdvanceParams.of(configs),
            world_step.SensationParams.of(configs),
        ),
    )


class WorldCore:
    """The task's logic over MuJoCo arrays for N robots; it does not step physics itself.

    Args:
        model: the compiled world model (`model.build_world_mjcf` + `model.compile_mjcf`).
        n_robots: N.
        config: the world parameters: one config for every robot, or one per robot (a sequence or
            `config.RobotConfigs`: a batch of robots of different settings, which share `config.BATCH_FIELDS`).
        generators: one numpy Generator per robot (see `seeding.world_generators`).

    Attributes:
        configs: each robot's world config (`config.RobotConfigs`); the kernels read each robot's values.
        config: the first robot's: every robot's in a batch of one setting, and the fields the batch shares.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        n_robots: int,
        config: WorldConfig | RobotConfigs | Sequence[WorldConfig],
        generators: Sequence[np.random.Generator],
    ):
        if len(generators) != n_robots:
            raise ValueError(f"got {len(generators)} generators: expected one per robot ({n_robots})")
        self.configs = RobotConfigs.of(config, n_robots)
        self.config = config = self.configs.first
        self.n_robots = n_robots
        self.layout = model_lib.read_layout(model, model_lib.substeps(model.opt.timestep, config.control_dt))
        self.generators = list(generators)
        self._noise = np.empty((n_robots, _N_NOISE))
        self._usage = np.zeros(n_robots)
        n_lamps = self.layout.n_lamps
        self.state = CoreState(
            energy=np.ones(n_robots),
            restlessness=np.zeros(n_robots),
            temperature=np.zeros(n_robots),
            windows_left=np.repeat(self._column("windows_per_lamp", int)[:, None], n_lamps, axis=1),
            window_steps_left=np.zeros((n_robots, n_lamps), dtype=int),
            recovery_steps_left=np.zeros((n_robots, n_lamps), dtype=int),
            left_lamp=np.ones((n_robots, n_lamps), dtype=bool),
            eaten=np.zeros((n_robots, n_lamps), dtype=bool),
            lamp_store=np.repeat(self._column("lamp_energy")[:, None], n_lamps, axis=1),
            prev_xy=np.zeros((n_robots, 2)),
            selected=np.zeros(n_robots, dtype=bool),
        )
        self._probes = sensors_lib.ir_probe_rays()
        # An IR ray's length: a hit beyond the farthest probe point reads nothing, m (1 mm spare against rounding).
        self._ir_reach = self._probes.reach + 0.001

    # --- resets -------------------------------------------------------------------------------------------

    def random_free_poses(self, robots: np.ndarray) -> np.ndarray:
        """Draws a start pose for each listed robot from its own generator (SPEC §2).

        x, y are uniform over the arena and rejected until the centre is `start_clearance` from every
        obstacle; yaw is uniform in [−π, π).

        Returns:
            (len(robots), 3) poses (x, y, yaw), m and rad.
        """
        layout, clearances = self.layout, self._column("start_clearance")
        low = layout.obstacle_center.min(axis=0)
        high = layout.obstacle_center.max(axis=0)
        poses = np.empty((len(robots), 3))
        for row, robot in enumerate(robots):
            rng, clearance = self.generators[robot], float(clearances[robot])
            for _ in range(10_000):
                xy = rng.uniform(low, high)
                if obstacle_distance(layout, xy[None])[0] >= clearance:
                    break
            else:
                raise RuntimeError(f"start_clearance={clearance!r}: no free start pose found in the arena")
            poses[row] = (*xy, rng.uniform(-np.pi, np.pi))
        return poses

    def reset(self, robots: np.ndarray, xy: np.ndarray, full: bool) -> None:
        """Starts robots afresh: energy full, restlessness and temperature 0.

        Args:
            robots: indices of the robots.
            xy: (len(robots), 2) their new centres, m.
            full: also relight every lamp with K windows (a new trial); False keeps the lamps as they are
                (a robot recharged after a death, SPEC §2).
        """
        s = self.state
        s.energy[robots] = 1.0
        s.restlessness[robots] = 0.0
        s.temperature[robots] = 0.0
        s.prev_xy[robots] = xy
        s.selected[robots] = False
        if full:
            s.windows_left[robots] = self._column("windows_per_lamp", int)[robots, None]
            s.window_steps_left[robots] = 0
            s.recovery_steps_left[robots] = 0
            s.left_lamp[robots] = True
            s.eaten[robots] = False
            s.lamp_store[robots] = self._column("lamp_energy")[robots, None]

    def behaviour_selected(self, robots: np.ndarray | slice) -> None:
        """The agent selected a behaviour for these robots: restlessness restarts from 0 (SPEC §3).

        The reset takes effect at the next step, before its restlessness update.
        """
        self.state.selected[robots] = True

    # --- one step -----------------------------------------------------------------------------------------

    def command(self, actions: np.ndarray) -> np.ndarray:
        """Turns normalised wheel commands into servo targets, drawing this step's noise.

        Args:
            actions: (N, 2) left and right wheel speeds, in [−1, 1] (clipped).

        Returns:
            (N, 2) wheel speed targets (the speed of each wheel's contact point along the heading), m/s, for
            ctrl[layout.actuators].

        Raises:
            ValueError: actions of the wrong shape, or not finite.
        """
        actions = np.asarray(actions, dtype=float)
        if actions.shape != (self.n_robots, 2):
            raise ValueError(f"actions of shape {actions.shape}: expected ({self.n_robots}, 2)")
        if not np.all(np.isfinite(actions)):
            raise ValueError(f"actions {actions[~np.isfinite(actions).all(axis=1)]}: expected finite numbers")
        self._draw_noise()
        clipped = np.clip(actions, -1.0, 1.0)
        # SPEC §2: u = (|v_left| + |v_right|) / (2 v_max), from the commands after clipping.
        self._usage = 0.5 * np.abs(clipped).sum(axis=1)
        noise = 1.0 + self._column("motor_noise")[:, None] * (2.0 * self._noise[:, :2] - 1.0)
        return clipped * noise * self._column("v_max")[:, None]

    def _draw_noise(self, robots: np.ndarray | None = None) -> None:
        """Draws the next step's noise of each robot (all by default) from its own generator."""
        rows = np.arange(self.n_robots) if robots is None else np.asarray(robots, dtype=np.intp)
        fill_uniform(self.generators, rows, self._noise)

    def blank_observation(self) -> Observation:
        """An all-zero Observation of the right shapes, for code that needs shapes before the first reset."""
        n, n_lamps = self.n_robots, self.layout.n_lamps
        zeros = np.zeros
        return Observation(
            xy=zeros((n, 2)),
            heading=zeros(n),
            proximity=zeros((n, N_SENSORS)),
            light=zeros((n, N_SENSORS)),
            sensations=zeros((n, N_SENSORS)),
            energy=zeros(n),
            collision=zeros(n, dtype=bool),
            bumped=zeros((n, n_lamps), dtype=bool),
            lamp_lit=zeros((n, n_lamps), dtype=bool),
            window_open=zeros((n, n_lamps), dtype=bool),
            opened=zeros((n, n_lamps), dtype=bool),
            gained=zeros(n),
            motor_usage=zeros(n),
            dead=zeros(n, dtype=bool),
        )

    def _column(self, name: str, dtype: type = float) -> np.ndarray:
        """(N,) each robot's value of a world config field (`RobotConfigs.column`)."""
        return self.configs.column(name, dtype)

    def _read(
        self, *args: np.ndarray, rows: np.ndarray | slice = slice(None)
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`sensors.read` of some robots (`rows`, default all) with this world's layout, their constants and the IR
        probes."""
        params = sensors_lib.SensorParams.of(self.configs, self._ir_reach)
        params = params if isinstance(rows, slice) else world_step.rows_of(params, rows)
        return sensors_lib.read(self.layout, params, self._probes, *args)

    def look(self, qpos: np.ndarray, robots: np.ndarray | None = None) -> Observation:
        """Readings and sensations at the current poses without a step: a reset's first observation.

        Nothing moved and nothing was bumped or eaten; it draws fresh sensor noise for the robots it looks at
        (as a step does) and changes no other state.

        Args:
            qpos: (N, nq) MjData.qpos of all robots.
            robots: the robots to look at (default all); the Observation has one row per robot listed.
        """
        robots = np.arange(self.n_robots) if robots is None else np.asarray(robots, dtype=int)
        self._draw_noise(robots)
        self._usage[robots] = 0.0
        xy, heading = model_lib.pose_of(qpos[robots], self.layout)
        s = self.state
        n, n_lamps = len(robots), self.layout.n_lamps
        lit = s.recovery_steps_left[robots] == 0
        open_now = s.window_steps_left[robots] > 0
        proximity, light, _ = self._read(xy, heading, lit, open_now, self._noise[robots, 2:], rows=robots)
        none = np.zeros((n, n_lamps), dtype=bool)
        nothing = np.zeros(n, dtype=bool)
        return self._observation(
            robots, (xy, heading), proximity, light, nothing, none, np.zeros(n), open_now, none.copy(), nothing
        )

    def _params(self) -> _KernelParams:
        """The kernels' constant records of the robots' configs (`kernel_params`)."""
        return kernel_params(self.configs)

    def observe(self, qpos: np.ndarray, history: np.ndarray) -> Observation:
        """Completes a step after its physics substeps: readings, lamps, energy, sensations.

        Args:
            qpos: (N, nq) MjData.qpos after the substeps.
            history: (N, nhistory) MjData.history after the substeps.
        """
        layout, s = self.layout, self.state
        n, n_lamps = self.n_robots, layout.n_lamps
        xy, heading = model_lib.pose_of(qpos, self.layout)
        collision, bumped = np.empty(n, dtype=bool), np.empty((n, n_lamps), dtype=bool)
        lit, window_open = np.empty((n, n_lamps), dtype=bool), np.empty((n, n_lamps), dtype=bool)
        opened = np.empty((n, n_lamps), dtype=bool)
        # Contacts on any substep; lamps (§3.1): a bump on a lit lamp with no open window opens one.
        world_step.open_windows(
            history,
            layout.contact_history,
            s.recovery_steps_left,
            s.window_steps_left,
            s.windows_left,
            s.left_lamp,
            s.eaten,
            self._params().window,
            collision,
            bumped,
            lit,
            window_open,
            opened,
        )
        everyone = slice(None)
        proximity, light, window_light = self._read(xy, heading, lit, window_open, self._noise[:, 2:])
        # Energy (SPEC §2), the windows' countdown, restlessness and temperature (SPEC §3).
        gained = np.empty(n)
        alive = s.energy > 0.0  # a death is the step on which E reaches 0 (with "stay", E may then stay at 0)
        world_step.advance(
            window_light,
            REAR_SENSORS,
            self._usage,
            xy,
            s.prev_xy,
            s.selected,
            window_open,
            s.window_steps_left,
            s.windows_left,
            s.recovery_steps_left,
            s.eaten,
            s.lamp_store,
            s.energy,
            s.restlessness,
            s.temperature,
            self._params().advance,
            gained,
        )
        s.prev_xy = xy
        dead = alive & (s.energy <= 0.0)
        return self._observation(
            everyone, (xy, heading), proximity, light, collision, bumped, gained, window_open, opened, dead
        )

    def _observation(
        self,
        robots: np.ndarray | slice,
        pose: tuple[np.ndarray, np.ndarray],
        proximity: np.ndarray,
        light: np.ndarray,
        collision: np.ndarray,
        bumped: np.ndarray,
        gained: np.ndarray,
        window_open: np.ndarray,
        opened: np.ndarray,
        dead: np.ndarray,
    ) -> Observation:
        """The eight sensations (SPEC §3, in FEELING_NAMES order) and the rest of an Observation.

        `window_open` is the windows open during this step (a window's W steps all show it, the last one
        included, as they all feed the robot). `robots` selects the rows of the world's state described; `pose` is
        their (xy (n, 2) m, heading (n,) rad), as `model.pose_of` gives it.
        """
        xy, heading = pose
        s = self.state
        energy, usage = s.energy[robots], self._usage[robots]
        sensation = self._params().sensation
        sensations = np.empty((len(xy), N_SENSORS))
        world_step.sensations(
            energy,
            collision,
            s.restlessness[robots],
            s.temperature[robots],
            gained,
            window_open,
            xy,
            self.layout.lamp_xy,
            light,
            proximity,
            sensation if isinstance(robots, slice) else world_step.rows_of(sensation, robots),
            sensations,
        )
        return Observation(
            xy=xy,
            heading=heading,
            proximity=proximity,
            light=light,
            sensations=sensations,
            energy=energy.copy(),
            collision=collision,
            bumped=bumped,
            lamp_lit=s.recovery_steps_left[robots] == 0,
            window_open=window_open,
            opened=opened,
            gained=gained,
            motor_usage=usage.copy(),
            dead=dead,
        )


class BatchedWorld:
    """N robots, each in its own arena, stepped together in C: the experiment's door onto the world.

    Args:
        n_robots: N.
        seed: the experiment's seed (int ≥ 0) or None.
        robots: the global indices of these robots (their random streams, SPEC §2); default 0 … N − 1.
        config: world parameters; default `WorldConfig()`. One config per robot (a sequence, or
            `config.RobotConfigs`) mixes settings in one batch: each robot steps as it would alone with its own.
        nthread: threads for the physics batch (1 per worker process is best; 0 means all CPUs).

    Example:
        world = BatchedWorld(4, seed=1)
        obs = world.reset()
        obs = world.step(np.ones((4, 2)))
    """

    def __init__(
        self,
        n_robots: int,
        seed: int | None = None,
        robots: Sequence[int] | None = None,
        config: WorldConfig | RobotConfigs | Sequence[WorldConfig] | None = None,
        nthread: int = 1,
    ):
        if not isinstance(n_robots, (int, np.integer)) or n_robots < 1:
            raise ValueError(f"n_robots={n_robots!r}: expected an integer >= 1")
        robots = list(range(n_robots)) if robots is None else [int(r) for r in robots]
        if len(robots) != n_robots:
            raise ValueError(f"robots has {len(robots)} indices: expected n_robots={n_robots}")
        configs = RobotConfigs.of(config or WorldConfig(), n_robots)
        self.config = configs.first  # the first robot's (`WorldCore.config`)
        self.robots = robots
        self.model = model_lib.compile_mjcf(model_lib.build_world_mjcf(self.config.control_dt))
        self.physics = mujoco.batch.Batch(self.model, n_robots, nthread=nthread)
        self._qpos = self.physics.bind("qpos")
        self._ctrl = self.physics.bind("ctrl")
        self._history = self.physics.bind("history")
        self.core = WorldCore(self.model, n_robots, configs, world_generators(seed, robots))
        self.n_robots = n_robots
        self.last: Observation | None = None

    @property
    def layout(self) -> model_lib.Layout:
        """The arena's layout (lamps, nests, walls: `model_lib.Layout`), shared with the composer env's core."""
        return self.core.layout

    def reset(self) -> Observation:
        """Starts every robot on a new trial at a random free pose; returns the observation there."""
        robots = np.arange(self.n_robots)
        self.place(robots, self.core.random_free_poses(robots), full=True)
        return self.observe_still()

    def respawn(self, mask: np.ndarray) -> Observation:
        """Recharges the masked robots and puts them at random free poses; their lamps keep their state.

        Returns:
            The last observation with the respawned robots' rows replaced by a look at their new poses.
        """
        robots = np.flatnonzero(mask)
        if len(robots):
            self.place(robots, self.core.random_free_poses(robots), full=False)
            self.last.replace_rows(robots, self.core.look(np.asarray(self._qpos), robots))
        return self.last

    def place(self, robots: np.ndarray, poses: np.ndarray, full: bool = True) -> None:
        """Puts robots at given poses, at rest, with energy full (for tests and scripted set-ups).

        Args:
            robots: indices of the robots.
            poses: (len(robots), 3) x, y in m, yaw in rad.
            full: also relight their lamps (see `WorldCore.reset`).
        """
        robots = np.asarray(robots, dtype=int)
        poses = np.asarray(poses, dtype=float).reshape(len(robots), 3)
        self.physics.reset(robots, stage=mujoco.mjtStage.mjSTAGE_NONE)
        model_lib.write_pose(self._qpos, self.layout, robots, poses)
        self.physics.forward(robots)
        self.core.reset(robots, poses[:, :2], full=full)

    def observe_still(self) -> Observation:
        """Readings and sensations at the current poses, without stepping (a reset's first observation)."""
        self.last = self.core.look(np.asarray(self._qpos))
        return self.last

    def behaviour_selected(self, mask: np.ndarray) -> None:
        """The agent selected a behaviour for the masked robots (restlessness reset, SPEC §3)."""
        self.core.behaviour_selected(np.flatnonzero(mask))

    def step(self, actions: np.ndarray) -> Observation:
        """One control step of every robot.

        Args:
            actions: (N, 2) normalised wheel speeds in [−1, 1] (clipped).
        """
        self._ctrl[:, self.layout.actuators] = self.core.command(actions)
        self.physics.step(nstep=self.layout.n_substeps)
        self.last = self.core.observe(np.asarray(self._qpos), np.asarray(self._history))
        return self.last
