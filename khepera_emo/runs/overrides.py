"""`--set section.field=value`: parsing the overrides, the configs they resolve to, and the configs a manifest
recorded (its "resolved")."""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
from collections.abc import Mapping, Sequence
from typing import Any

from khepera_emo.config import DEFAULT_LEARNER, LITERAL_LEARNER
from khepera_emo.run_setup import SECTION_CLASSES, Setup
from khepera_emo.worlds import DEFAULT_WORLD


def as_field_value(value: Any) -> Any:
    """A JSON value as a config field holds it."""
    # JSON lists become tuples: the config dataclasses are frozen and hold tuples.
    if isinstance(value, list):
        return tuple(as_field_value(v) for v in value)
    return value


def parse_override(text: str) -> tuple[str, Any]:
    """Parses `--set key=value`: key "section.field" or a field name unique among the sections; value JSON.

    A value that is not JSON is taken as a string (`world.empty_battery=recharge`), except one that opens a JSON
    list or object (`[` or `{`): that is a malformed value, not a string.

    Raises:
        ValueError: no "=", an unknown or ambiguous key, a list or object that is not valid JSON.
    """
    if "=" not in text:
        raise ValueError(f"--set {text!r}: expected key=value, e.g. world.c_idle=2e-4")
    key, raw = text.split("=", 1)
    key = key.strip()
    try:
        value = json.loads(raw)
    except json.JSONDecodeError as error:
        if raw.lstrip().startswith(("[", "{")):
            raise ValueError(f"--set {key}={raw}: the value is not valid JSON ({error})") from error
        value = raw
    if "." not in key:
        owners = [s for s, cls in SECTION_CLASSES.items() if key in {f.name for f in dataclasses.fields(cls)}]
        if len(owners) != 1:
            fields = sorted(f"{s}.{f.name}" for s, cls in SECTION_CLASSES.items() for f in dataclasses.fields(cls))
            raise ValueError(f"--set {key!r}: expected one of {', '.join(fields)}")
        key = f"{owners[0]}.{key}"
    return key, as_field_value(value)


# Fields added after runs were committed, with the value every earlier run ran with: a manifest that lacks one ran
# with this, whatever today's default is (the learning issue's open choices, whose paper-literal values these are;
# the behaviours' tuning, module constants of behaviours.py before the "behaviour" section existed, the same in every
# run made before it: the smoke references, whose manifests lack the section, recompute byte for byte with these).
ADDED_LATER = {
    "controller": {
        "output_unit": "tanh",
        "targets": "trigger",
        "step_discount": 0.998,
        "replay": 0,
        "replay_capacity": 2_000,
        "min_record": 1,
        "keep_memory": False,
        "event_test": "mean",
        "death_penalty": 0.0,
        "reinforcement": "controller",
        "lamp_inputs": False,
    },
    "emotion": {
        "smell_satiety": "none",
        "satiety_hunger": 0.2,
        "hunger_shape": "linear",
        "hunger_battery": 0.7,
        "hunger_exponent": 1.0,
    },
    "world": {
        "empty_battery": "recharge",
        "temperature_gain": 1.0,
        "lamp_spent_by": "opened-windows",
        "window_reopens": "on-contact",
        "lamp_energy_per_window": 0.242,
    },
    "behaviour": {
        "light_threshold": 0.08,
        "proximity_threshold": 6.0 / 1023.0,
        "spin_rate": 0.2,
        "spin_lag": 0.0,
        "flee_stop": 0.5,
        "nearest_share": 0.5,
        "lit_weight": 10.0,
        "seek_spin_angle": 45.0,
        "seek_full_angle": 0.0,
        "seek_turn": 4.0,
        "seek_avoid": 2.0,
        "seek_lit": 0.8,
        "seek_tie": 1.0,
        "wall_target": 0.5,
        "wall_side": 1.5,
        "wall_diagonal": 3.0,
        "wall_front": 3.0,
        "wall_slow": 1.5,
        "wall_tie": 1e-3,
        "wall_speed": 1.0,
        "seek_lamp_stop": 0.0,
    },
}


def recorded_setup(manifest: Mapping[str, Any]) -> Setup:
    """The setup a run started with: its manifest's "resolved" configs (a field or section added since it started has
    the value it ran with, `ADDED_LATER`), with the learner, world and overrides its "config" names."""
    resolved = manifest["resolved"]
    configs = {
        name: cls(
            **{**ADDED_LATER.get(name, {}), **{key: as_field_value(v) for key, v in resolved.get(name, {}).items()}}
        )
        for name, cls in SECTION_CLASSES.items()
    }
    named = manifest.get("config") or manifest.get("settings") or {}
    return Setup(
        **configs,
        learner=named.get("learner", LITERAL_LEARNER),
        world_name=named.get("world", DEFAULT_WORLD),
        overrides=tuple((key, as_field_value(value)) for key, value in named.get("overrides", ())),
    )


def resolved_configs(
    overrides: Sequence[tuple[str, Any]] = (), learner: str = DEFAULT_LEARNER, world: str = DEFAULT_WORLD
) -> dict[str, dict[str, Any]]:
    """The configs a learner, a world and the overrides resolve to with today's code, as a manifest records them
    ("resolved")."""
    return Setup.resolve(overrides, learner, world).resolved()


def directory_setup(directory: str | os.PathLike) -> Setup:
    """The setup a run directory ran with: an experiment's or a baseline's from its manifest's "resolved"
    (`recorded_setup`), a `khepera-emo trial` directory's from the learner and the world it recorded (a run that
    recorded none ran the paper-literal learner, in the default world).

    Raises:
        FileNotFoundError: no manifest.json in `directory`.
    """
    path = pathlib.Path(directory) / "manifest.json"
    if not path.is_file():
        raise FileNotFoundError(f"{str(directory)!r}: expected a run directory with a manifest.json")
    manifest = json.loads(path.read_text())
    if "resolved" in manifest:
        return recorded_setup(manifest)
    settings = manifest.get("settings", {})
    return Setup.resolve((), settings.get("learner", LITERAL_LEARNER), settings.get("world", DEFAULT_WORLD))


def run_world(run: str | os.PathLike) -> str:
    """The named world a run ran in (its manifest's: an experiment's config or a trial's settings; a run from before
    worlds had names ran the default)."""
    path = pathlib.Path(run) / "manifest.json"
    manifest = json.loads(path.read_text()) if path.exists() else {}
    return str((manifest.get("config") or manifest.get("settings") or {}).get("world", DEFAULT_WORLD))
