"""The run's setup: the world, emotion, controller and behaviour configs, with the named learner, the named world and
the `--set` overrides they were resolved from, checked once.

Every door builds one: the CLI and a sweep file through `Setup.resolve`, a manifest through
`runs.overrides.recorded_setup`, the gym doors and Python by `Setup.resolve` or by giving configs outright. Everything
below the command line takes the `Setup`, or the one config it needs (the world core takes `setup.world`).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from typing import Any

from khepera_emo.config import (
    DEFAULT_LEARNER,
    LEARNERS,
    BehaviourConfig,
    ControllerConfig,
    EmotionConfig,
    WorldConfig,
    check_learner,
    check_robot_emotions,
    replace_checked,
)
from khepera_emo.worlds import DEFAULT_WORLD, world_overrides

SECTION_CLASSES = {
    "world": WorldConfig,
    "emotion": EmotionConfig,
    "controller": ControllerConfig,
    "behaviour": BehaviourConfig,
}
SECTIONS = tuple(SECTION_CLASSES)  # the `--set` sections, the fields of a Setup of the same names


@dataclasses.dataclass(frozen=True)
class Setup:
    """The four configs a run steps with, and where they came from.

    Attributes:
        world, emotion, controller, behaviour: the configs (defaults: each config's own defaults).
        learner: the named learner (`config.LEARNERS`) the controller config started from; None for configs given
            outright.
        world_name: the named world (`worlds.WORLDS`) whose values came next; None for configs given outright.
        overrides: the ("section.field", value) pairs applied last, in order.

    Raises:
        ValueError: a config of the wrong type, or an emotion config whose robots cannot run (named).
    """

    world: WorldConfig = dataclasses.field(default_factory=WorldConfig)
    emotion: EmotionConfig = dataclasses.field(default_factory=EmotionConfig)
    controller: ControllerConfig = dataclasses.field(default_factory=ControllerConfig)
    behaviour: BehaviourConfig = dataclasses.field(default_factory=BehaviourConfig)
    learner: str | None = None
    world_name: str | None = None
    overrides: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        for name, cls in SECTION_CLASSES.items():
            value = getattr(self, name)
            if not isinstance(value, cls):
                raise ValueError(f"{name}={value!r}: expected a {cls.__name__}")
        check_robot_emotions(self.emotion)
        object.__setattr__(self, "overrides", tuple((str(k), v) for k, v in self.overrides))

    @classmethod
    def resolve(
        cls,
        overrides: Sequence[tuple[str, Any]] = (),
        learner: str = DEFAULT_LEARNER,
        world: str = DEFAULT_WORLD,
    ) -> Setup:
        """The setup of a named learner in a named world with the overrides applied, validated.

        Args:
            overrides: ("section.field", value) pairs, applied in order after the learner's and the world's values.
            learner: the named learner (`config.LEARNERS`) the controller config starts from.
            world: the named world (`worlds.WORLDS`) whose values come next ("default": none).

        Raises:
            ValueError: an unknown learner, world, section or field, or a value out of range; a value the user set
                is named as typed (`--set world.c_idle=-1`).
        """
        grouped: dict[str, dict[str, Any]] = {name: {} for name in SECTIONS}
        grouped["controller"].update(LEARNERS[check_learner(learner)])
        for key, value in world_overrides(world):
            section, _, field = key.partition(".")
            grouped[section][field] = value
        for key, value in overrides:
            section, _, field = key.partition(".")
            if section not in SECTION_CLASSES:
                raise ValueError(f"--set {key!r}: expected a key starting with one of {', '.join(SECTIONS)}")
            grouped[section][field] = value
        given = {key.partition(".")[2]: key for key, _ in overrides}
        configs = {}
        for name, config_class in SECTION_CLASSES.items():
            try:
                configs[name] = replace_checked(config_class(), grouped[name])
            except ValueError as error:  # a value the user set is named as they typed it: --set world.c_idle=-1
                field = str(error).partition("=")[0]
                if field in given and given[field].startswith(f"{name}."):
                    raise ValueError(f"--set {name}.{error}") from None
                raise
        return cls(**configs, learner=learner, world_name=world, overrides=tuple(overrides))

    def sections(self) -> dict[str, Any]:
        """{"world", "emotion", "controller", "behaviour"} → the config."""
        return {name: getattr(self, name) for name in SECTIONS}

    def resolved(self) -> dict[str, dict[str, Any]]:
        """The four configs as a manifest records them ("resolved"): JSON values, tuples as lists."""
        return json.loads(json.dumps({name: dataclasses.asdict(value) for name, value in self.sections().items()}))
