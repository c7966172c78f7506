"""MCAP logs of one robot's run: its trajectory, lamps and emotion traces, readable by Foxglove and by us.

`record` drives a real learning run (`trial.run_batch` with one robot) and writes one message per step per
topic from its `on_step` hook, so the log is the code path of the experiment, not a re-implementation. Every
message is JSON with a JSON schema; log times are simulated time, step × control_dt, in nanoseconds.

Topics::

    /tf                   foxglove.FrameTransform  every step: world → robot pose
    /scene/arena          foxglove.SceneUpdate     once at t = 0: floor, walls, bricks (from the MJCF model)
    /scene/lamps          foxglove.SceneUpdate     at step 1 and when a lamp changes: dark / lit / releasing
    /scene/robot          foxglove.SceneUpdate     at step 1 and when the dominant emotion changes: its colour
    /robot/state          x, y (m), heading (rad), collision
    /sensations           the 8 sensations (SPEC §3), one field each
    /feelings             the 8 feelings (Eq. 5)
    /hormones             the 8 hormones (Eq. 6)
    /emotion/intensities  the 4 emotion intensities (Eq. 4)
    /emotion/dominant     index (−1 for none) and name ("neutral" for none)
    /reinforcement        R_e (Eq. 12–13) and the reward the controller learns from
    /behaviour            the behaviour driving this step, and whether the controller ran (a trigger)
    /trigger              only on trigger steps: the cause (SPEC §8) and the behaviour selected
    /energy               energy, energy gained this step, death
    /wheels               the behaviour's normalised wheel commands in [−1, 1] and the motor usage u
    /lamps                per lamp: lit, release window open, bumped

A metadata record "khepera-emo" written first holds the settings, the three configs, versions and the git
commit; "khepera-emo/statistics" written last holds the run's period statistics (only in a complete file).

The format (topics, schemas, frames) is `log_schemas`; what the scene draws is `scene`; reading a log back
is `log_reader.read_recording`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd
from mcap.writer import CompressionType, Writer

from khepera_emo import behaviours
from khepera_emo.arena import model as model_lib
from khepera_emo.compared_controllers import controller_spec
from khepera_emo.config import EMOTION_NAMES, FEELING_NAMES
from khepera_emo.media.log_schemas import (
    FORMAT_VERSION,
    METADATA_NAME,
    NS_PER_S,
    ROBOT_FRAME,
    STATISTICS_NAME,
    TOPICS,
    WORLD_FRAME,
)
from khepera_emo.media.scene import (
    DOMINANT_COLOURS,
    LAMP_STATES,
    SceneGeom,
    dominant_name,
    lamp_colour,
    lamp_states,
    scene_geoms,
)
from khepera_emo.run_setup import Setup
from khepera_emo.runs import results, trial
from khepera_emo.triggering import TriggerCause

PAPER_PERIOD = 50_000  # steps per statistics period of the paper (§3.5): the longest period a recording uses


# ----------------------------------------------------------------------------------------------------------
# Writing.


def _time(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // NS_PER_S, "nsec": t_ns % NS_PER_S}


def _pose(pos, quat) -> dict[str, Any]:
    w, x, y, z = quat
    return {"position": {"x": pos[0], "y": pos[1], "z": pos[2]}, "orientation": {"x": x, "y": y, "z": z, "w": w}}


def _primitive(geom: SceneGeom, rgba) -> dict[str, Any]:
    primitive = {
        "pose": _pose(geom.pos, geom.quat),
        "size": {"x": geom.size[0], "y": geom.size[1], "z": geom.size[2]},
        "color": {"r": rgba[0], "g": rgba[1], "b": rgba[2], "a": rgba[3]},
    }
    if geom.kind == "cylinder":
        primitive.update(bottom_scale=1.0, top_scale=1.0)
    return primitive


def _entity(t_ns: int, frame: str, entity_id: str, geoms: list[tuple[SceneGeom, Any]]) -> dict[str, Any]:
    """A foxglove.SceneEntity of (geom, colour) pairs; frame-locked so a robot entity follows its frame."""
    entity: dict[str, Any] = {
        "timestamp": _time(t_ns),
        "frame_id": frame,
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": True,
        "metadata": [],
    }
    for kind in ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"):
        entity[kind] = []
    plural = {"box": "cubes", "sphere": "spheres", "cylinder": "cylinders"}
    for geom, rgba in geoms:
        entity[plural[geom.kind]].append(_primitive(geom, rgba))
    return entity


def _fields(head: dict[str, Any], names: tuple[str, ...], values: np.ndarray) -> dict[str, Any]:
    """A per-step message of named numbers: head (timestamp, step) and one field per name."""
    return {**head, **dict(zip(names, values.tolist(), strict=True))}


def _dumps(message: dict[str, Any]) -> bytes:
    return json.dumps(message, separators=(",", ":")).encode()


def _config_json(config: Any) -> str:
    return json.dumps(dataclasses.asdict(config))


class _StepWriter:
    """The on_step hook: writes one message per step per topic, and the scene updates when they change."""

    def __init__(self, writer: Any, channels: dict[str, int], dt_ns: int, geoms: list[SceneGeom]):
        self._writer = writer
        self._channels = channels
        self._dt_ns = dt_ns
        self._lamps = [g for g in geoms if g.part == "lamp"]
        self._robot = [g for g in geoms if g.part in ("robot", "chassis")]
        self._lamp_state: tuple[int, ...] | None = None
        self._dominant: int | None = None
        self._behaviours = behaviours.BEHAVIOURS
        self._causes = {int(c): c.name.lower() for c in TriggerCause}

    def _write(self, topic: str, t_ns: int, message: dict[str, Any]) -> None:
        self._writer.add_message(self._channels[topic], log_time=t_ns, publish_time=t_ns, data=_dumps(message))

    def __call__(self, step: int, observation: Any, decision: Any, actions: np.ndarray) -> None:
        t_ns = step * self._dt_ns
        stamp = _time(t_ns)
        write = self._write
        x, y = observation.xy[0].tolist()
        heading = float(observation.heading[0])
        half = 0.5 * heading
        write(
            "/tf",
            t_ns,
            {
                "timestamp": stamp,
                "parent_frame_id": WORLD_FRAME,
                "child_frame_id": ROBOT_FRAME,
                "translation": {"x": x, "y": y, "z": 0.0},
                "rotation": {"x": 0.0, "y": 0.0, "z": math.sin(half), "w": math.cos(half)},
            },
        )
        head = {"timestamp": stamp, "step": step}
        collision = bool(observation.collision[0])
        write("/robot/state", t_ns, {**head, "x": x, "y": y, "heading": heading, "collision": collision})
        write("/sensations", t_ns, _fields(head, FEELING_NAMES, observation.sensations[0]))
        write("/feelings", t_ns, _fields(head, FEELING_NAMES, decision.feelings[0]))
        write("/hormones", t_ns, _fields(head, FEELING_NAMES, decision.hormones[0]))
        write("/emotion/intensities", t_ns, _fields(head, EMOTION_NAMES, decision.intensities[0]))
        dominant = int(decision.dominant[0])
        write("/emotion/dominant", t_ns, {**head, "index": dominant, "name": dominant_name(dominant)})
        write(
            "/reinforcement",
            t_ns,
            {**head, "emotion_reward": float(decision.emotion_reward[0]), "reward": float(decision.reward[0])},
        )
        behaviour = int(decision.behaviour[0])
        triggered = bool(decision.triggered[0])
        name = self._behaviours[behaviour]
        write("/behaviour", t_ns, {**head, "index": behaviour, "name": name, "triggered": triggered})
        energy = {"energy": float(observation.energy[0]), "gained": float(observation.gained[0])}
        write("/energy", t_ns, {**head, **energy, "dead": bool(observation.dead[0])})
        left, right = actions[0].tolist()
        write("/wheels", t_ns, {**head, "left": left, "right": right, "motor_usage": float(observation.motor_usage[0])})
        lit = observation.lamp_lit[0].tolist()
        window = observation.window_open[0].tolist()
        write("/lamps", t_ns, {**head, "lit": lit, "window_open": window, "bumped": observation.bumped[0].tolist()})
        if triggered:
            cause = int(decision.cause[0])
            trigger = {"cause": cause, "cause_name": self._causes.get(cause, str(cause))}
            write("/trigger", t_ns, {**head, **trigger, "behaviour": behaviour, "behaviour_name": name})
        states = tuple(lamp_states(np.asarray(lit), np.asarray(window)).tolist())
        if states != self._lamp_state:
            self._lamp_state = states
            entities = [
                _entity(t_ns, WORLD_FRAME, f"lamp_{g.lamp}", [(g, lamp_colour(g, LAMP_STATES[states[g.lamp]]))])
                for g in self._lamps
            ]
            write("/scene/lamps", t_ns, {"deletions": [], "entities": entities})
        if dominant != self._dominant:
            self._dominant = dominant
            colour = (*DOMINANT_COLOURS[dominant_name(dominant)], 1.0)
            geoms = [(g, colour if g.part == "chassis" else g.rgba) for g in self._robot]
            write("/scene/robot", t_ns, {"deletions": [], "entities": [_entity(t_ns, ROBOT_FRAME, "robot", geoms)]})


def recording_period(steps: int) -> int:
    """The statistics period of a recorded run: the longest multiple of 100 ≤ 50,000 that divides `steps`.

    Raises:
        ValueError: steps is not a positive multiple of 100 (run_batch's periods are multiples of 100).
    """
    if not isinstance(steps, (int, np.integer)) or steps <= 0 or steps % 100:
        raise ValueError(f"steps={steps!r}: expected a positive multiple of 100")
    for period in range(min(steps, PAPER_PERIOD) // 100 * 100, 0, -100):
        if steps % period == 0:
            return period
    raise AssertionError("unreachable: 100 divides steps")


def record(
    out: str | os.PathLike,
    controller: str = "emotional",
    steps: int = 10_000,
    seed: int = 1,
    initial_weights: dict[str, np.ndarray] | None = None,
    source: dict[str, Any] | None = None,
    setup: Setup | None = None,
    progress: Callable[[int], None] | None = None,
    on_step: Callable[[int, Any, Any, np.ndarray], None] | None = None,
    chunk_size: int = 1 << 20,
) -> pd.DataFrame:
    """Runs one robot through `trial.run_batch` and writes every step of it to an MCAP file.

    The file is written in place as the run goes (zstd-compressed chunks of `chunk_size` bytes), so a run
    killed midway leaves a truncated file whose complete chunks still read (`read_recording`).

    Args:
        out: the .mcap file to write (its directory is created).
        controller: a name of `compared_controllers.CONTROLLERS`.
        steps: control steps (a multiple of 100).
        seed: the seed of the robot's random streams (it is robot 0 of that seed).
        initial_weights: networks to start from, one row (`trained_weights`); default fresh ones.
        source: where the networks came from, for the metadata (e.g. {"from_run": DIR, "trial": K}).
        setup: the configs (`run_setup.Setup`; default each config's defaults).
        progress: called with the number of steps done since its last call (a progress bar's update).
        on_step: also called after each step, after the step was written (same arguments as run_batch's).
        chunk_size: uncompressed bytes per MCAP chunk.

    Returns:
        The run's period statistics (`trial.run_batch`'s table).

    Raises:
        ValueError: steps not a multiple of 100, an unknown controller, weights of the wrong shape.
        OSError: `out` cannot be written.
    """
    period = recording_period(steps)
    setup = setup or Setup()
    world_config = setup.world
    controller_spec(controller)  # fail before the file is created
    if initial_weights is not None:
        rows = {key: np.shape(initial_weights.get(key))[:1] for key in ("hidden", "output")}
        if rows != {"hidden": (1,), "output": (1,)}:
            raise ValueError(f"initial_weights with leading shapes {rows}: expected one robot's networks (1, ...)")
    model = model_lib.compile_mjcf(model_lib.build_world_mjcf(world_config.control_dt))
    geoms = scene_geoms(model)
    dt_ns = round(world_config.control_dt * NS_PER_S)
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    settings = {
        "format_version": FORMAT_VERSION,
        "controller": controller,
        "steps": steps,
        "period": period,
        "seed": seed,
        "robot": 0,
        "control_dt": world_config.control_dt,
        "source": source or {"networks": "fresh"},
        "topics": list(TOPICS),
    }
    metadata = {
        "settings": json.dumps(settings),
        "world_config": _config_json(world_config),
        "controller_config": _config_json(setup.controller),
        "emotion_config": _config_json(setup.emotion),
        "behaviour_config": _config_json(setup.behaviour),
        **{key: json.dumps(value) for key, value in results.provenance().items()},
    }
    with open(out, "wb") as stream:
        writer = Writer(stream, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        writer.start(profile="", library="khepera-emo")
        writer.add_metadata(METADATA_NAME, metadata)
        channels = {}
        schema_ids: dict[str, int] = {}
        for topic, (schema_name, schema) in TOPICS.items():
            if schema_name not in schema_ids:
                schema_ids[schema_name] = writer.register_schema(schema_name, "jsonschema", _dumps(schema))
            channels[topic] = writer.register_channel(topic, "json", schema_ids[schema_name])
        arena = [(g, g.rgba) for g in geoms if g.part == "arena"]
        writer.add_message(
            channels["/scene/arena"],
            log_time=0,
            publish_time=0,
            data=_dumps({"deletions": [], "entities": [_entity(0, WORLD_FRAME, "arena", arena)]}),
        )
        try:
            hook = _StepWriter(writer, channels, dt_ns, geoms)
            if on_step is not None:
                inner = hook

                def hook(step, observation, decision, actions):
                    inner(step, observation, decision, actions)
                    on_step(step, observation, decision, actions)

            result = trial.run_batch(
                [controller],
                steps,
                period,
                seed,
                setup=setup,
                progress=progress,
                initial_weights=initial_weights,
                on_step=hook,
            )
            writer.add_metadata(STATISTICS_NAME, {"periods_csv": result.periods.to_csv(index=False)})
        finally:
            writer.finish()  # an interrupted run still leaves a valid file of the steps done
    return result.periods


@dataclasses.dataclass(frozen=True)
class RecordingPlan:
    """A recording's robot, networks and configs, checked (`prepare_recording`), for `run_recording`.

    Attributes:
        out: the .mcap file to write.
        controller: a name of `compared_controllers.CONTROLLERS`.
        steps: control steps (of 50 ms; a multiple of 100).
        seed: the seed of the robot's random streams.
        weights: a trained trial's networks (one row), or None: fresh ones.
        setup: the configs the robot runs with (a trained run's own, or the learner's in the world).
        source: where the networks came from, with the learner and world, for the log's metadata.
        note: a line saying whose networks and configs a trained run gives, or None for fresh networks.
    """

    out: str | os.PathLike
    controller: str
    steps: int
    seed: int
    weights: dict[str, np.ndarray] | None
    setup: Setup
    source: dict[str, Any]
    note: str | None


def prepare_recording(
    out: str | os.PathLike,
    controller: str = "emotional",
    steps: int = 10_000,
    seed: int = 1,
    *,
    from_run: str | os.PathLike | None = None,
    trial: int = 0,
    learner: str | None = None,
    world: str | None = None,
) -> RecordingPlan:
    """The `record` command's checks and choices, before the robot runs: the controller, steps and seed; with
    `from_run`, a trained trial's networks and the run's own configs, learner and world; else fresh networks in the
    learner's and world's configs.

    Args:
        out: the .mcap file to write.
        controller: a name of `compared_controllers.CONTROLLERS`.
        steps: control steps (of 50 ms; a positive multiple of 100).
        seed: the seed of the robot's random streams (at least 0).
        from_run: a run directory whose trial `trial` of `controller` gives the networks.
        trial: with `from_run`, the trial K whose networks to use (else 0).
        learner: without `from_run`, a name of `config.LEARNERS` (default the default learner).
        world: without `from_run`, a name of `worlds.WORLDS` (default the default world).

    Returns:
        The plan.

    Raises:
        ValueError: an unknown controller, learner or world, bad steps or seed (named as their fields), a learner
            or world given with `from_run` (`learner, world: …`), a trial other than 0 without it, a trial the
            run does not hold.
        OSError: `from_run` cannot be read.
    """
    from khepera_emo.compared_controllers import CONTROLLERS
    from khepera_emo.config import DEFAULT_LEARNER, check_learner
    from khepera_emo.runs import overrides
    from khepera_emo.worlds import DEFAULT_WORLD, check_world

    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}: expected one of {', '.join(CONTROLLERS)}")
    recording_period(steps)  # steps=…: expected a positive multiple of 100
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed={seed!r}: expected a non-negative integer")
    if learner is not None:
        check_learner(learner)
    if world is not None:
        check_world(world)
    weights, note = None, None
    if from_run is not None:
        if learner is not None or world is not None:
            raise ValueError("learner, world: with --from-run the run's own learner, world and configs are used")
        weights = results.trained_weights(from_run, controller, trial)
        setup = overrides.directory_setup(from_run)
        learner = setup.learner
        source = {"from_run": str(pathlib.Path(from_run).resolve()), "controller": controller, "trial": trial}
        source["world"] = overrides.run_world(from_run)
        note = f"networks of {controller!r} trial {trial} from {from_run} (learner {learner}, the run's configs)"
    elif trial != 0:
        raise ValueError(f"trial={trial} needs --from-run DIR (the run whose trial K to replay)")
    else:
        learner = learner or DEFAULT_LEARNER
        setup = Setup.resolve((), learner, world or DEFAULT_WORLD)
        source = {"networks": "fresh", "world": world or DEFAULT_WORLD}
    return RecordingPlan(out, controller, steps, seed, weights, setup, {**source, "learner": learner}, note)


def run_recording(plan: RecordingPlan, progress: Callable[[int], None] | None = None) -> str:
    """Runs a prepared recording (`record`) and says what it wrote.

    Args:
        plan: `prepare_recording`'s.
        progress: as `record`.

    Returns:
        A line to print: the steps, the file and its size (MB), the last period's energy, collisions and events.

    Raises:
        OSError: the file cannot be written (`out='…' cannot be written: …`).
    """
    try:
        periods = record(
            plan.out,
            plan.controller,
            plan.steps,
            plan.seed,
            initial_weights=plan.weights,
            source=plan.source,
            setup=plan.setup,
            progress=progress,
        )
    except OSError as error:
        raise OSError(f"out={str(plan.out)!r} cannot be written: {error}") from error
    size = pathlib.Path(plan.out).stat().st_size
    last = periods.iloc[-1]
    return (
        f"{plan.steps} steps of {plan.controller!r} (seed {plan.seed}) written to {plan.out} ({size / 1e6:.1f} MB); "
        f"last period: energy {last['energy']:.3f}, collisions {last['collisions_pct']:.1f} %, events "
        f"{last['events_pct']:.2f} %"
    )
