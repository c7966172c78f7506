"""The controllers compared (the paper's Table 3, and ours beside them), each a `ControllerSpec` with its stream id."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from khepera_emo.config import CONTROLLER_REINFORCEMENTS, PERCEPTIONS

LEVELS = ("behaviour", "action")  # what a controller chooses among: the behaviours (the paper's) or motor actions


@dataclasses.dataclass(frozen=True)
class ControllerSpec:
    """One controller of Table 3 (or one of ours beside them).

    Attributes:
        stream: the controller's block of robot ids, and so of random streams (SPEC §2): trial t of this
            controller is robot `stream × experiment.ROBOTS_PER_CONTROLLER + t`. Unique per controller and never
            reused: it, not the controller's place in CONTROLLERS, keeps a trial's trajectory when controllers
            are added or reordered.
        perception: "feelings" (emotional perception: the emotion model's feelings) or "sensations".
        reinforcement: "emotion" (R_e, Eq. 12–13), "sensation" (R_s, Eq. 14), or "all-emotions" (every emotion's
            signed intensity summed, §3.7's alternative to Eq. 13: `emotion.all_emotions_reinforcement`).
        triggering: "event" (§3.4.3's emotion events) or "interval" (every 35 steps).
        learning: False for a baseline that never learns: its networks stay at 0 and Boltzmann selection over
            equal values picks uniformly at random.
        paper: one of the paper's five controllers (Table 3): the default experiment runs these, and the report's
            verdicts compare them.
        level: "behaviour" (the paper's: it chooses among the three behaviours at its triggers) or "action" (it
            chooses among primitive motor actions every step, `action_control`; §3.7's comparison).
    """

    stream: int
    perception: str
    reinforcement: str
    triggering: str
    learning: bool = True
    paper: bool = True
    level: str = "behaviour"

    def __post_init__(self) -> None:
        if not isinstance(self.stream, int) or isinstance(self.stream, bool) or self.stream < 0:
            raise ValueError(f"stream={self.stream!r}: expected a non-negative integer")
        for name, valid in (
            ("perception", PERCEPTIONS),
            ("reinforcement", CONTROLLER_REINFORCEMENTS),
            ("triggering", ("event", "interval")),
            ("level", LEVELS),
        ):
            if getattr(self, name) not in valid:
                raise ValueError(f"{name}={getattr(self, name)!r}: expected one of {valid}")


# Table 3 of the paper, plus two random baselines: `random` at the emotional controller's triggers (emotion events),
# `random-interval` at the interval-triggered controllers' (every 35 steps). Each chooses uniformly at random, so
# every paper controller has a chooser at its own triggers to be compared with.
# A new controller takes a new stream id; the ids below must never change (they are every trial's seeds).
CONTROLLERS: dict[str, ControllerSpec] = {
    "emotional": ControllerSpec(0, "feelings", "emotion", "event"),
    "nonemotional-perception": ControllerSpec(1, "sensations", "emotion", "event"),
    "nonemotional-reinforcement": ControllerSpec(2, "feelings", "sensation", "event"),
    "nonemotional-triggering": ControllerSpec(3, "feelings", "emotion", "interval"),
    "nonemotional": ControllerSpec(4, "sensations", "sensation", "interval"),
    "random": ControllerSpec(5, "feelings", "emotion", "event", learning=False, paper=False),
    "random-interval": ControllerSpec(6, "feelings", "emotion", "interval", learning=False, paper=False),
    # §3.7's test of the dominant emotion's reinforcement (claim 10): the emotional controller reinforced by every
    # emotion at once. Not the paper's five; judged against `random` (the same triggers).
    "all-emotions": ControllerSpec(7, "feelings", "all-emotions", "event", paper=False),
    # §3.7's action-level comparison (claim 11): the same Q-learner choosing a primitive motor action every step, its
    # state the feelings and the IR and light readings, reinforced by R_e or by R_s; and a chooser of random actions.
    "action-emotion": ControllerSpec(8, "feelings", "emotion", "interval", paper=False, level="action"),
    "action-sensation": ControllerSpec(9, "feelings", "sensation", "interval", paper=False, level="action"),
    "action-random": ControllerSpec(10, "feelings", "emotion", "interval", learning=False, paper=False, level="action"),
}
PAPER_CONTROLLERS = tuple(name for name, spec in CONTROLLERS.items() if spec.paper)
# The random coordinators beside the paper's five (behaviour-level); `random_baseline` also knows action-random.
RANDOM_CONTROLLERS = tuple(
    name for name, spec in CONTROLLERS.items() if not spec.learning and spec.level == "behaviour"
)
_CHOOSERS_AT_RANDOM = tuple(name for name, spec in CONTROLLERS.items() if not spec.learning)


def random_baseline(name: str, present: Sequence[str] = tuple(CONTROLLERS)) -> str | None:
    """The random coordinator at the same triggers (and choosing at the same level) as controller `name`, among
    `present` (None if absent)."""
    spec = controller_spec(name)
    return next(
        (
            r
            for r in _CHOOSERS_AT_RANDOM
            if r in present and (CONTROLLERS[r].triggering, CONTROLLERS[r].level) == (spec.triggering, spec.level)
        ),
        None,
    )


def check_streams(names: Sequence[str]) -> None:
    """Raises a ValueError when two of the named controllers share a stream id (their trials would share seeds)."""
    owners: dict[int, str] = {}
    for name in names:
        stream = controller_spec(name).stream
        if stream in owners and owners[stream] != name:
            raise ValueError(
                f"controllers {owners[stream]!r} and {name!r} share stream={stream}: expected one stream id each"
            )
        owners[stream] = name


def controller_spec(name: str) -> ControllerSpec:
    """The named controller; a ValueError lists the valid names."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}: expected one of {', '.join(CONTROLLERS)}")
    return CONTROLLERS[name]
