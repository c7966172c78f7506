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
    RobotConfigs,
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


@dataclasses.dataclass(frozen=True)
class RobotSetups:
    """Each robot's setup in a batch, which may mix settings: robot by robot, any value of the world, the emotion model
    and the behaviours; the learner's (the controller config) and `config.BATCH_FIELDS` are the batch's.

    Each robot steps bit for bit as it would in a batch of its own setting: the world's and the behaviours' kernels
    read each robot's values (`config.RobotConfigs`), the emotion model steps each group of robots that share a config.

    Attributes:
        setups: each robot's setup, in the batch's row order.

    Raises:
        ValueError: no setup, robots of different learners' configs, or of different `config.BATCH_FIELDS` (named).
    """

    setups: tuple[Setup, ...]

    def __post_init__(self) -> None:
        setups = tuple(self.setups)
        object.__setattr__(self, "setups", setups)
        if not setups or not all(isinstance(s, Setup) for s in setups):
            raise ValueError(f"setups={setups!r}: expected one Setup per robot")
        controllers = list(dict.fromkeys(s.controller for s in setups))
        if len(controllers) > 1:
            raise ValueError(
                f"{len(controllers)} controller configs in one batch: expected one (robots of different learners' "
                "settings run in batches of their own)"
            )
        for name in ("world", "emotion", "behaviour"):  # checks each section's BATCH_FIELDS
            object.__setattr__(self, f"_{name}", RobotConfigs(tuple(getattr(s, name) for s in setups)))

    @classmethod
    def of(cls, setup: Setup | Sequence[Setup] | RobotSetups | None, n: int) -> RobotSetups:
        """Each of n robots' setup from one setup (every robot's; None: the defaults) or one per robot.

        Raises:
            ValueError: a sequence of another length than n.
        """
        if isinstance(setup, RobotSetups):
            setups = setup.setups
        elif setup is None or isinstance(setup, Setup):
            setups = (setup or Setup(),) * n
        else:
            setups = tuple(setup)
        if len(setups) != n:
            raise ValueError(f"{len(setups)} setups: expected one per robot ({n})")
        return setup if isinstance(setup, RobotSetups) else cls(setups)  # one given is kept, its sections' caches too

    @property
    def first(self) -> Setup:
        """The first robot's setup: every robot's in a batch of one setting."""
        return self.setups[0]

    @property
    def controller(self) -> ControllerConfig:
        """The batch's controller config (every robot's)."""
        return self.setups[0].controller

    @property
    def world(self) -> RobotConfigs:
        """Each robot's world config."""
        return self._world

    @property
    def emotion(self) -> RobotConfigs:
        """Each robot's emotion config."""
        return self._emotion

    @property
    def behaviour(self) -> RobotConfigs:
        """Each robot's behaviour config."""
        return self._behaviour
