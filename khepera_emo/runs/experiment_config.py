"""One experiment's configuration (`ExperimentConfig`), its presets, and the config a run's manifest recorded."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping, Sequence
from typing import Any

from khepera_emo.compared_controllers import CONTROLLERS, PAPER_CONTROLLERS, RANDOM_CONTROLLERS, check_streams
from khepera_emo.config import DEFAULT_LEARNER, LITERAL_LEARNER, check_learner
from khepera_emo.run_setup import Setup
from khepera_emo.runs.overrides import as_field_value, parse_override
from khepera_emo.runs.periods import check_period, default_period
from khepera_emo.worlds import DEFAULT_WORLD, check_world


@dataclasses.dataclass(frozen=True)
class ExperimentConfig:
    """One experiment.

    Attributes:
        controllers: the controllers compared.
        trials: trials per controller.
        steps: control steps per trial.
        period: steps per statistics period (a multiple of 100 dividing steps).
        seed: the seed every robot's streams are spawned from.
        workers: worker processes (local) or tasks at once (Ray); 0 means one per CPU.
        max_batch: the most robots stepped together in one batch.
        checkpoint_periods: periods between checkpoints of a batch.
        overrides: `--set` values, "section.field" → value (sections: world, emotion, controller, behaviour),
            applied on top of the learner's fields.
        learner: the named learner every controller's choices come from (`config.LEARNERS`): "linear-replay",
            the learning study's, by default; "paper-literal", the paper's as printed.
        world: the named world (`worlds.WORLDS`): "default", SPEC §2's rule; its values come before `overrides`.
    """

    controllers: tuple[str, ...] = PAPER_CONTROLLERS
    trials: int = 30
    steps: int = 3_000_000
    period: int = 50_000
    seed: int = 1
    workers: int = 0
    max_batch: int = 75
    checkpoint_periods: int = 1
    overrides: tuple[tuple[str, Any], ...] = ()
    learner: str = DEFAULT_LEARNER
    world: str = DEFAULT_WORLD

    def __post_init__(self) -> None:
        unknown = [name for name in self.controllers if name not in CONTROLLERS]
        if unknown or not self.controllers:
            raise ValueError(f"controllers={list(self.controllers)!r}: expected names among {', '.join(CONTROLLERS)}")
        check_streams(self.controllers)
        for name in ("trials", "steps", "period", "max_batch", "checkpoint_periods"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"{name}={value!r}: expected an integer >= 1")
        check_period(self.period, self.steps)
        if not isinstance(self.workers, int) or self.workers < 0:
            raise ValueError(f"workers={self.workers!r}: expected an integer >= 0 (0: one per CPU)")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed={self.seed!r}: expected a non-negative integer")
        check_learner(self.learner)
        check_world(self.world)
        Setup.resolve(self.overrides, self.learner, self.world)  # validates the overrides

    @property
    def n_workers(self) -> int:
        """Worker processes to use: `workers`, or this machine's CPU count when it is 0."""
        return self.workers or os.cpu_count() or 1


# The paper's five controllers and a random coordinator at each of their two triggerings: every paper controller is
# compared with a random chooser at its own triggers ("all learn", "learns its objective").
WITH_RANDOMS = (*PAPER_CONTROLLERS, *RANDOM_CONTROLLERS)
# The quick preset's: the pair that differs only in triggering (event, or every 35 steps), and the random chooser at
# the emotional controller's triggers (the interval-triggered one is judged against it too: no random-interval ran).
QUICK_CONTROLLERS = ("emotional", "nonemotional-triggering", "random")

# The claims preset's: what claims 10 and 11 compare, and the random coordinators at their triggers and level.
CLAIMS_CONTROLLERS = (
    "emotional",
    "nonemotional-reinforcement",
    "all-emotions",
    "random",
    "action-emotion",
    "action-sensation",
    "action-random",
)

PRESETS: dict[str, ExperimentConfig] = {
    # SPEC §10's scale: 30 trials × 3,000,000 steps, 60 periods of 50,000 steps; the five controllers and both randoms.
    "paper": ExperimentConfig(controllers=WITH_RANDOMS),
    # `make run`, about 5 minutes on 2 cores: the smallest run that shows the learning the project stands on — the
    # emotional controller learns its objective and event triggering loses nothing, each at p < 0.01 on seeds 1, 2
    # and 3. Of the paper's five it runs the two that differ only in triggering, and the random coordinator at the
    # emotional controller's triggers; 60 periods of 5,000 steps, a checkpoint every 100,000 (results/quick-seeds/).
    "quick": ExperimentConfig(
        controllers=QUICK_CONTROLLERS, trials=9, steps=300_000, period=5_000, checkpoint_periods=20
    ),
    # Every controller at a quick scale (that of results/superseded/quick-both/): too short for the default learner to
    # have learned (the emotional controller +0.035 over random, p = 0.13).
    "quick-all": ExperimentConfig(
        controllers=WITH_RANDOMS, trials=4, steps=150_000, period=2_500, checkpoint_periods=6
    ),
    # The controllers the paper's §3.7 needs beyond its five (the ledger's claims 10 and 11): the emotional controller
    # and the non-emotional reinforcement one beside all-emotions and random, and the action-level pair beside
    # action-random; 10 trials × 1,000,000 steps in 50 periods of 20,000 (results/claims/). The action-level robots
    # decide every step: ≈ 1,600 robot-steps/s a core at 15 robots, so their 3 × 10 trials take ≈ 3 h on 2 cores.
    "claims": ExperimentConfig(
        controllers=CLAIMS_CONTROLLERS, trials=10, steps=1_000_000, period=20_000, checkpoint_periods=5
    ),
    # About 30 s.
    "smoke": ExperimentConfig(trials=2, steps=6_000, period=100, checkpoint_periods=10),
    # A few seconds, for tests.
    "tiny": ExperimentConfig(trials=1, steps=1_200, period=100, checkpoint_periods=3),
}


def presets_have(field: str) -> str:
    """Each preset's value of an ExperimentConfig field, as a command's help shows it: "paper 30; quick 9; ...", or
    the one value they all share ("1"); counts with thousands separators, controller lists by name or as the paper's
    ("Table 3's five", "Table 3's five and both randoms").

    Args:
        field: a field of ExperimentConfig (e.g. "trials", "controllers").

    Returns:
        The text, presets in the order of PRESETS.
    """

    def shown(value: Any) -> str:
        if isinstance(value, int):
            return f"{value:,}"
        named = {PAPER_CONTROLLERS: "Table 3's five", WITH_RANDOMS: "Table 3's five and both randoms"}
        return named.get(tuple(value), ", ".join(value))

    values = {name: shown(getattr(config, field)) for name, config in PRESETS.items()}
    if len(set(values.values())) == 1:
        return next(iter(values.values()))
    return "; ".join(f"{name} {value}" for name, value in values.items())


# The fields of ExperimentConfig that `preset_config` changes: the `experiment` command's options.
OPTION_FIELDS = ("controllers", "trials", "steps", "period", "seed", "workers", "max_batch", "learner", "world")


def preset_config(preset: str, overrides: Sequence[str] | None = None, **values: Any) -> ExperimentConfig:
    """A preset's ExperimentConfig with the values given changed (the `experiment` command's options); None (or no
    controllers, no overrides) keeps the preset's.

    Steps given without a period take the period closest to steps / 60 that divides them (`periods.default_period`),
    not the preset's.

    Args:
        preset: a name of PRESETS.
        overrides: "section.field=value" texts, the value JSON (`overrides.parse_override`).
        **values: fields of OPTION_FIELDS: controllers (names of `compared_controllers.CONTROLLERS`), trials (per
            controller), steps (control steps of 50 ms per trial), period (steps per statistics period), seed,
            workers (0: one per CPU), max_batch (robots stepped together), learner (`config.LEARNERS`), world
            (`worlds.WORLDS`).

    Returns:
        The validated config.

    Raises:
        ValueError: an unknown preset, learner or world, an override that does not parse, or a value the config
            refuses (named as its field: `steps=-5: …`; a bad steps without a period as `--steps=…`).
        TypeError: a value for a field not in OPTION_FIELDS.
    """
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}: expected one of {', '.join(PRESETS)}")
    unknown = sorted(set(values) - set(OPTION_FIELDS))
    if unknown:
        raise TypeError(f"preset_config() takes the fields {', '.join(OPTION_FIELDS)}, not {', '.join(unknown)}")
    changes = {key: value for key, value in values.items() if value is not None}
    if "controllers" in changes:
        changes["controllers"] = tuple(changes["controllers"])
        if not changes["controllers"]:
            del changes["controllers"]  # none given: the preset's
    for key, check in (("learner", check_learner), ("world", check_world)):
        if key in changes:
            check(changes[key])
    if overrides:
        changes["overrides"] = tuple(parse_override(text) for text in overrides)
    if "steps" in changes and "period" not in changes:
        changes["period"] = default_period(changes["steps"])
    return dataclasses.replace(PRESETS[preset], **changes)


def config_from_manifest(manifest: Mapping[str, Any]) -> ExperimentConfig:
    """The ExperimentConfig a run directory's manifest recorded (its "config"), JSON lists back as tuples.

    Raises:
        KeyError: the manifest has no "config" (not an experiment's; `results.resume_manifest` checks this first).
        ValueError: a recorded value that today's validation refuses (named).

    A manifest without a "learner" ran the paper-literal learner (the only one before learners had names); its
    "resolved" configs say so field by field.
    """
    data = dict(manifest["config"])
    data["controllers"] = tuple(data["controllers"])
    data["overrides"] = tuple((key, as_field_value(value)) for key, value in data["overrides"])
    data.setdefault("learner", LITERAL_LEARNER)  # a run made before learners had names ran the paper's
    data.setdefault("world", DEFAULT_WORLD)  # … and one made before worlds had names, the default world
    return ExperimentConfig(**data)
