"""The dm_env door: the Khepera survival task as a dm_control composer environment.

A thin adapter over `world.WorldCore` with a batch of one: composer steps the physics, the core computes the
readings, lamps, energy and sensations exactly as it does for the batched runner (a test checks both doors
give the same trajectory). The model is built from the same MJCF roots by the same functions (`model.py`).

Example:
    env = make_env(seed=1, time_limit=60.0)
    timestep = env.reset()
    while not timestep.last():
        timestep = env.step(np.array([1.0, 1.0]))
"""

from __future__ import annotations

import math
import pathlib
from collections.abc import Callable
from typing import Any

import numpy as np
from dm_control import composer, mjcf
from dm_control.composer.observation import observable
from dm_env import specs

from khepera_emo import seeding
from khepera_emo.arena import model as model_lib
from khepera_emo.arena import world as world_lib
from khepera_emo.config import WorldConfig, replace_checked
from khepera_emo.emotion import sensation_reinforcement
from khepera_emo.worlds import DEFAULT_WORLD, world_overrides


class Khepera(composer.Entity):
    """The Khepera robot of `models/khepera.xml`, with its IR and light readings as observables.

    The readings are computed by the world core (rays against the arena need the whole world); the task
    hands each step's `world.Observation` to the robot through `readings`.
    """

    def _build(self, xml_path: pathlib.Path | str = model_lib.ROBOT_XML) -> None:
        self._mjcf_root = model_lib.load_robot_mjcf(xml_path)
        self.readings: world_lib.Observation | None = None

    def _build_observables(self) -> KheperaObservables:
        return KheperaObservables(self)

    @property
    def mjcf_model(self) -> mjcf.RootElement:
        return self._mjcf_root


# What each observable reads from the world core's Observation, batched (leading robot axis N): the one owner of
# the observations, for the composer observables (row 0) and the batched gymnasium environment (all rows).
ROBOT_OBSERVABLES: dict[str, Callable[[world_lib.Observation], np.ndarray]] = {
    "proximity": lambda o: o.proximity,
    "light": lambda o: o.light,
    "position": lambda o: o.xy,
    "heading": lambda o: o.heading[:, None],
}
TASK_OBSERVABLES: dict[str, Callable[[world_lib.Observation], np.ndarray]] = {
    "sensations": lambda o: o.sensations,
    "energy": lambda o: o.energy[:, None],
    "lamps": lambda o: np.stack([o.lamp_lit, o.window_open], axis=2).astype(float),
}
ROBOT_NAME = "khepera"  # the robot's MJCF model name: composer prefixes the robot's observables with it


def observations(readings: world_lib.Observation) -> dict[str, np.ndarray]:
    """The environment's observations of every robot, keyed as `make_env()`'s observation_spec (leading axis N)."""
    out = {f"{ROBOT_NAME}/{name}": read(readings) for name, read in ROBOT_OBSERVABLES.items()}
    out.update((name, read(readings)) for name, read in TASK_OBSERVABLES.items())
    return out


def _row0(read: Callable[[world_lib.Observation], np.ndarray], owner: Khepera) -> observable.Generic:
    """A composer observable of robot 0's row of `read(owner.readings)`."""
    return observable.Generic(lambda physics: read(owner.readings)[0].copy())


class KheperaObservables(composer.Observables):
    """The robot's sensors: proximity and light (normalised, SPEC §1), position (m) and heading (rad)."""

    _entity: Khepera

    @composer.observable
    def proximity(self) -> observable.Generic:
        return _row0(ROBOT_OBSERVABLES["proximity"], self._entity)

    @composer.observable
    def light(self) -> observable.Generic:
        return _row0(ROBOT_OBSERVABLES["light"], self._entity)

    @composer.observable
    def position(self) -> observable.Generic:
        return _row0(ROBOT_OBSERVABLES["position"], self._entity)

    @composer.observable
    def heading(self) -> observable.Generic:
        return _row0(ROBOT_OBSERVABLES["heading"], self._entity)


class SurvivalArena(composer.Arena):
    """The arena of `models/arena.xml`, with its own options (not composer's default arena's)."""

    def _build(self, xml_path: pathlib.Path | str = model_lib.ARENA_XML) -> None:
        self._mjcf_root = model_lib.load_arena_mjcf(xml_path)


class SurvivalTask(composer.Task):
    """Survive: find lamps, take their energy, avoid collisions (§3.1).

    Action: two normalised wheel speeds in [−1, 1]. Observations: `khepera/proximity` (8), `khepera/light`
    (8), `khepera/position` (2, m), `khepera/heading` (1, rad), `sensations` (8, SPEC §3 order), `energy`
    (1), `lamps` (n_lamps × 2: lit, window open). Reward: the sensation-dependent reinforcement R_s (Eq. 14).
    The episode ends with discount 0 when energy reaches 0.

    Randomness (SPEC §2): the first episode's world stream (start pose, sensor and motor noise) is robot 0's
    stream of `SeedSequence(seed)`, so that episode equals robot 0 of `BatchedWorld(n, seed=seed)`. Every later
    episode, and any episode after the environment's `random_state` was replaced (gymnasium's `reset(seed=k)`
    through shimmy replaces it), draws its stream's entropy from that `random_state` (`episode_generator`), so
    reseeding the environment reproduces the episode.

    Args:
        config: world parameters.
        seed: the seed of robot 0's world stream for the first episode (SPEC §2); None for fresh entropy.
        arena_xml: the arena file.
        robot_xml: the robot file.
    """

    def __init__(
        self,
        config: WorldConfig | None = None,
        seed: int | None = None,
        arena_xml: pathlib.Path | str = model_lib.ARENA_XML,
        robot_xml: pathlib.Path | str = model_lib.ROBOT_XML,
    ):
        self.config = config or WorldConfig()
        self._arena = SurvivalArena(xml_path=arena_xml)
        self._robot = Khepera(xml_path=robot_xml)
        self._arena.attach(self._robot)  # the robot brings its own planar joints
        timestep = float(self._arena.mjcf_model.option.timestep)
        n_substeps = model_lib.substeps(timestep, self.config.control_dt)
        model_lib.add_world_sensors(self._arena.mjcf_model, self._robot.mjcf_model, n_substeps)
        self.set_timesteps(control_timestep=self.config.control_dt, physics_timestep=timestep)
        self._generators = seeding.world_generators(seed, [0])
        # The random_state the environment was built with (seen by the first after_compile), and whether an
        # episode began: the seeded stream serves only a first episode run under that random_state.
        self._built_random_state: Any = None
        self._episodes = 0
        self.core: world_lib.WorldCore | None = None
        for obs in self._robot.observables.as_dict().values():
            obs.enabled = True
        self._task_observables = {name: _row0(read, self._robot) for name, read in TASK_OBSERVABLES.items()}
        for obs in self._task_observables.values():
            obs.enabled = True

    @property
    def root_entity(self) -> SurvivalArena:
        return self._arena

    @property
    def robot(self) -> Khepera:
        return self._robot

    @property
    def task_observables(self) -> dict[str, observable.Observable]:
        return self._task_observables

    def action_spec(self, physics: mjcf.Physics) -> specs.BoundedArray:
        del physics  # Unused.
        return specs.BoundedArray(
            shape=(2,), dtype=np.float64, minimum=-1.0, maximum=1.0, name="left_wheel,right_wheel"
        )

    def after_compile(self, physics: mjcf.Physics, random_state: np.random.RandomState) -> None:
        if self._built_random_state is None:
            self._built_random_state = random_state
        model = physics.model.ptr
        self.core = world_lib.WorldCore(model, 1, self.config, self._generators)
        # Composer reads every observable once at compile time for its shape; no noise is drawn for that.
        self._robot.readings = self.core.blank_observation()

    def initialize_episode(self, physics: mjcf.Physics, random_state: np.random.RandomState) -> None:
        if self._episodes > 0 or random_state is not self._built_random_state:
            self._generators[0] = episode_generator(random_state)
        # Composer recompiles (a new core) before every episode; the core must draw from this episode's stream.
        self.core.generators[0] = self._generators[0]
        self._episodes += 1
        robots = np.array([0])
        pose = self.core.random_free_poses(robots)[0]
        model_lib.write_pose(physics.data.qpos[None], self.core.layout, np.array([0]), pose[None])
        physics.forward()
        self.core.reset(robots, pose[None, :2], full=True)
        self._robot.readings = self.core.look(physics.data.qpos[None])

    def behaviour_selected(self) -> None:
        """Tells the world the agent selected a behaviour: restlessness restarts at the next step (SPEC §3).

        Agents that select behaviours (the paper's controllers) call this when they select one.
        """
        self.core.behaviour_selected(np.array([0]))

    def before_step(self, physics: mjcf.Physics, action: np.ndarray, random_state: Any) -> None:
        del random_state  # Unused.
        action = np.asarray(action, dtype=float)
        if action.shape != (2,):
            raise ValueError(f"action of shape {action.shape}: expected (2,) wheel speeds in [-1, 1]")
        physics.data.ctrl[self.core.layout.actuators] = self.core.command(action[None])[0]

    def after_step(self, physics: mjcf.Physics, random_state: Any) -> None:
        del random_state  # Unused.
        self._robot.readings = self.core.observe(physics.data.qpos[None], physics.data.history[None])

    def get_reward(self, physics: mjcf.Physics) -> float:
        del physics  # Unused.
        return float(sensation_reinforcement(self._robot.readings.sensations[0]))

    def should_terminate_episode(self, physics: mjcf.Physics) -> bool:
        del physics  # Unused.
        return bool(self._robot.readings.dead[0])

    def get_discount(self, physics: mjcf.Physics) -> float:
        del physics  # Unused.
        return 0.0 if self._robot.readings.dead[0] else 1.0


def episode_generator(random_state: np.random.RandomState | np.random.Generator) -> np.random.Generator:
    """A world stream for one episode, its entropy drawn from an environment's random state (SPEC §2).

    The same random state (e.g. `np.random.RandomState(k)`, as gymnasium's `reset(seed=k)` through shimmy sets
    it) gives the same stream, so reseeding reproduces an episode; the state advances, so the next episode
    gets a new stream.

    Args:
        random_state: composer's legacy `np.random.RandomState`, or a `np.random.Generator`.

    Returns:
        A PCG64 generator seeded with 128 bits drawn from `random_state`.

    Raises:
        TypeError: random_state is neither.
    """
    if isinstance(random_state, np.random.RandomState):
        entropy = random_state.randint(0, 2**32, size=4, dtype=np.uint64)
    elif isinstance(random_state, np.random.Generator):
        entropy = random_state.integers(0, 2**32, size=4, dtype=np.uint64)
    else:
        raise TypeError(f"random_state={random_state!r}: expected a numpy RandomState or Generator")
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(e) for e in entropy])))


def world_config(world: str = DEFAULT_WORLD, overrides: dict[str, Any] | None = None) -> WorldConfig:
    """The `WorldConfig` of a named world (`worlds.WORLDS`: its `world.` values) with `overrides` (fields by name)
    after it: what the doors that drive the wheels themselves (`make_env`, the gym envs) simulate.

    Raises:
        ValueError: an unknown world or field, a value out of range.
    """
    named = {key.partition(".")[2]: value for key, value in world_overrides(world) if key.startswith("world.")}
    return replace_checked(WorldConfig(), {**named, **(overrides or {})})


def make_env(
    seed: int | None = None, time_limit: float | None = None, world: str = DEFAULT_WORLD, **overrides: Any
) -> composer.Environment:
    """The Khepera survival task as a dm_env environment (composer).

    Args:
        seed: an int ≥ 0 or None. With seed s the first episode's robot is robot 0 of `BatchedWorld(n, seed=s)`;
            later episodes draw their streams from the environment's `random_state`, `RandomState(s)` (SPEC §2).
        time_limit: seconds of simulated time per episode (composer's convention), None for none.
        world: a named world (`worlds.WORLDS`): its `world.` values, before the overrides (its emotion, behaviour
            and controller values belong to the agent, which this door leaves to its user).
        **overrides: any `WorldConfig` field by name, e.g. `window_steps=60`.

    Raises:
        ValueError: an unknown world or override, a value out of range, a bad seed or time limit.
    """
    if seed is not None and (not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0):
        raise ValueError(f"seed={seed!r}: expected a non-negative integer or None")
    if time_limit is not None and (
        not isinstance(time_limit, (int, float)) or not math.isfinite(time_limit) or time_limit <= 0
    ):
        raise ValueError(f"time_limit={time_limit!r}: expected seconds > 0, or None for no limit")
    task = SurvivalTask(config=world_config(world, overrides), seed=seed)
    return composer.Environment(
        task,
        time_limit=float("inf") if time_limit is None else float(time_limit),
        random_state=seed,
        strip_singleton_obs_buffer_dim=True,
        legacy_step=False,
    )
