"""The named worlds and the free constants a fitted world may move (issue 36; docs/departures.md, item 22).

A **world** is a named choice like a learner (`config.LEARNERS`): a dict of "section.field" values over the configs'
defaults, selected by one option (`--world NAME`, `ExperimentConfig.world`), recorded in the manifest, and changing
no bytes when not chosen. `default` is the world of SPEC §2's rule (every value at its config default); a fitted world
holds the constants a fit chose.

The **free constants** are the values the paper does not give that a fit may move, each with the range that our
reading of the paper and of Michel's simulator allows (`why` says on what grounds). The paper's own values stay fixed:
Tables 1 and 2, β, the learning rate, γ, τ, α, the 35-step interval, the 10,000-step limit and 5 mm a step at full
speed. A fit samples each constant in its range, on a log scale where the range spans a factor of several.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any


@dataclasses.dataclass(frozen=True)
class FreeConstant:
    """One value the paper does not give, and the range a fit may move it in.

    Attributes:
        key: "section.field" of the configs (`--set` keys).
        low, high: the range's ends, in the field's units.
        log: sampled on a log scale (the range spans a factor of several).
        integer: the field takes whole numbers (rounded after sampling).
        why: the grounds for the range, in one sentence.
        changes: the paper's stated definition that any value but the default changes, in one sentence; empty for a
            value the paper does not give. Such a constant is a departure (docs/departures.md, item 25), not a free
            constant: a fit may still move it, and says so.
    """

    key: str
    low: float
    high: float
    log: bool = False
    integer: bool = False
    why: str = ""
    changes: str = ""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ValueError(f"{self.key}: low={self.low!r}, high={self.high!r}: expected finite numbers, low < high")
        if self.log and self.low <= 0:
            raise ValueError(f"{self.key}: low={self.low!r}: expected > 0 on a log scale")

    def value(self, unit: float) -> float | int:
        """The constant's value at `unit` ∈ [0, 1] of its range (0 its low end, 1 its high end)."""
        if not 0 <= unit <= 1:
            raise ValueError(f"{self.key}: unit={unit!r}: expected a share of the range in [0, 1]")
        value = self.extrapolated(unit)
        return int(round(value)) if self.integer else float(f"{value:.6g}")  # 6 digits: a readable sweep file

    def extrapolated(self, unit: float) -> float:
        """The same map as `value`, continued past the range's ends and unrounded: where a line through candidates
        would put a constant (`fit_report.lever`), not a value the fit allows."""
        if self.log:
            return math.exp(math.log(self.low) + unit * (math.log(self.high) - math.log(self.low)))
        return self.low + unit * (self.high - self.low)

    def unit(self, value: float) -> float:
        """Where `value` lies in the range, as a share in [0, 1] (the inverse of `value`)."""
        if self.log:
            return (math.log(value) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        return (value - self.low) / (self.high - self.low)


# What a fit may move: the free constants (docs/departures.md, item 22, gives each with its reasons at length) and
# the one that changes a definition the paper states (`changes`; item 25). Fewer is better: five
# numbers of Table 4 cannot pin down twenty, so the screening (Morris) keeps only those that move a statistic.
FREE_CONSTANTS: tuple[FreeConstant, ...] = (
    # The food supply (SPEC §2). c_idle stays 1e-4 (SPEC §2's rule fixes it and lets c_motor set the room).
    FreeConstant(
        "world.c_motor",
        5e-5,
        2e-4,
        log=True,
        why="SPEC §2's first value was 2e-4 and the default world's is 1e-4; below 5e-5 moving costs next to nothing",
    ),
    FreeConstant(
        "world.window_steps",
        20,
        80,
        integer=True,
        why="a window must outlast avoid obstacles' turn away from the lamp (≈ 20 steps) and the paper calls the "
        "robot's feeding quick",
    ),
    FreeConstant(
        "world.energy_gain",
        0.008,
        0.03,
        log=True,
        why="what a window yields sets the food budget: at W = 40 a window yields 0.28 of a battery at 0.015 "
        "(measured), so about 0.15 at 0.008 and 0.55 at 0.03",
    ),
    FreeConstant(
        "world.windows_per_lamp",
        2,
        20,
        integer=True,
        why="the paper says a lamp is exhausted after some windows; 2 is the least that makes bumping again worth it",
    ),
    FreeConstant(
        "world.recovery_steps",
        5_000,
        60_000,
        log=True,
        integer=True,
        why="SPEC §2 started at 10,000 and the default world is at 50,000; longer than a 50,000-step period is moot",
    ),
    # The feelings' rates (SPEC §3).
    FreeConstant(
        "world.temperature_rate",
        0.002,
        0.05,
        log=True,
        why="temperature follows the motor usage over 20 to 500 steps: slower than a behaviour's reflexes, faster "
        "than a period",
    ),
    FreeConstant(
        "world.temperature_gain",
        1.0,
        3.0,
        why="temperature saturates at full usage (1) or already at a third of it (3): the paper says only that it "
        "rises with high motor usage",
    ),
    FreeConstant(
        "world.restlessness_up",
        0.001,
        0.02,
        log=True,
        why="a still robot's restlessness fills in 50 to 1,000 steps, and anger (0.7 of it) reaches Ith_s after 14 "
        "to 290 still steps",
    ),
    FreeConstant(
        "world.odour_radius",
        0.1,
        0.35,
        why="the odour reaches from a nest's opening (0.1 m) to a third of the arena",
    ),
    FreeConstant(
        "emotion.hunger_exponent",
        1.0,
        3.0,
        why="the hunger feeling as the energy deficit itself (1) or its cube (3)",
        changes="the paper defines hunger as the robot's energy deficit (§3.1): any exponent but 1 changes it",
    ),
    # The behaviours (SPEC §6): the paper gives full speed with no wall in sight, and nothing else.
    FreeConstant(
        "behaviour.wall_speed",
        0.2,
        1.0,
        why="the paper's robots travel 1.0 per 100 steps where ours travel 2.5 along walls at full speed: the speed "
        "along a wall is not given",
    ),
    FreeConstant(
        "behaviour.wall_front",
        0.5,
        3.0,
        why="how hard wall following turns from a wall ahead: the lower end is meant to let it run into walls, the "
        "unreliable wall follower of §3.3 (how often it does at each value is not measured)",
    ),
    # The event test (SPEC §8).
    FreeConstant(
        "controller.event_tolerance",
        0.01,
        0.15,
        log=True,
        why="the paper's 'small tolerance threshold': small against the intensities' range of 0 to 1",
    ),
)
# What every point of a fit or screening runs with besides the free constants: the hunger feeling as S^p, so that
# its exponent is a number (p = 1 is the default world's linear hunger).
FIT_BASE: dict[str, Any] = {"emotion.hunger_shape": "power"}

# The named worlds: "section.field" → value over the configs' defaults. "default" is SPEC §2's rule.
WORLDS: dict[str, dict[str, Any]] = {
    "default": {},
    # The fit of results/world-fit/fit (issue 36), candidate 57: the best fit whose emotional row, measured again on
    # new robots (fit/predictions.md), came nearest the paper's. Its values are
    # fit.fitted_world("results/world-fit/fit", candidate=57), unrounded (FITTED_FROM; a test checks they agree).
    "paper-fit": {
        "emotion.hunger_shape": "power",
        "world.energy_gain": 0.014502269356597569,
        "world.recovery_steps": 38999,
        "world.temperature_gain": 2.3782405253679024,
        "world.restlessness_up": 0.0022260429182900925,
        "emotion.hunger_exponent": 2.0754127082119767,
        "behaviour.wall_speed": 0.450689441638846,
    },
}
DEFAULT_WORLD = "default"
# The rows of the paper's Table 4 each fitted world was fitted to (a world not listed was fitted to none): the report
# that compares worlds (`analysis/worlds_compared.py`) judges a world on the other rows, the ones it did not see.
FITTED_ROWS: dict[str, tuple[str, ...]] = {"paper-fit": ("emotional",)}
# Where each fitted world came from: its fit's directory and candidate (`fit.fitted_world` gives its values).
FITTED_FROM: dict[str, tuple[str, int]] = {"paper-fit": ("results/world-fit/fit", 57)}


def check_world(name: Any) -> str:
    """Returns a world's name, or raises a ValueError listing the valid ones."""
    if not (isinstance(name, str) and name in WORLDS):
        raise ValueError(f"world={name!r}: expected one of {', '.join(WORLDS)}")
    return name


def world_overrides(name: str = DEFAULT_WORLD) -> tuple[tuple[str, Any], ...]:
    """The ("section.field", value) overrides a named world makes, in a stable order."""
    return tuple(WORLDS[check_world(name)].items())


def definition_changes() -> tuple[FreeConstant, ...]:
    """The constants a fit may move that change a definition the paper states (departures, item 25)."""
    return tuple(c for c in FREE_CONSTANTS if c.changes)


def free_constant(key: str) -> FreeConstant:
    """The free constant of a "section.field" key; a ValueError lists them."""
    for constant in FREE_CONSTANTS:
        if constant.key == key:
            return constant
    raise ValueError(f"{key!r}: expected a free constant, one of {', '.join(c.key for c in FREE_CONSTANTS)}")
