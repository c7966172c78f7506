"""Every parameter of khepera-emo in one place: typed, documented, validated — the world, emotion, controller and
behaviour configs (the sections `--set` reaches), and the names every module shares (emotions, feelings, behaviours,
options). The controllers compared are in `controllers`, the experiment's config and presets in `experiment_config`,
the `--set` overrides in `overrides`, the rule for statistics periods in `periods`.

Physical dimensions of the robot and the arena live in the MJCF files (`models/`); everything else that is a number
lives here, the hand-made behaviours' thresholds and steering gains (SPEC §6) included. Values the paper gives carry
its section or table; values marked **[chosen]** are ours (SPEC.md) and are listed in the README's "departures and
choices".

All per-step quantities count *control steps* of `WorldConfig.control_dt` seconds (SPEC §1: 50 ms), so the
paper's per-step constants keep their meaning.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

# Table 2 of the paper (signs restored, SPEC §4): rows are emotions, columns the eight feelings.
EMOTION_NAMES = ("happiness", "sadness", "fear", "anger")
DOMINANT_NAMES = (*EMOTION_NAMES, "neutral")  # a dominant-emotion index, −1 (none) naming the last, "neutral"
N_SENSORS = 8  # the Khepera's eight IR and light sensors (models/khepera.xml: sites ir0 … ir7)
FEELING_NAMES = (
    "hunger",
    "pain",
    "restlessness",
    "temperature",
    "eating",
    "smell",
    "warmth",
    "proximity",
)
N_LAMPS = 3  # the arena's lamps (models/arena.xml)
BEHAVIOURS = ("avoid_obstacles", "seek_light", "wall_following")  # SPEC §6, in the learner's index order (§7)
PERCEPTIONS = ("feelings", "sensations")  # SPEC §7: emotional or non-emotional perception of the controller
REINFORCEMENTS = ("emotion", "sensation")  # SPEC §5: R_e (Eq. 12–13) or R_s (Eq. 14)
# … and a controller's, besides those two: every emotion's signed intensity summed (§3.7; docs/departures.md item 23).
CONTROLLER_REINFORCEMENTS = (*REINFORCEMENTS, "all-emotions")
OUTPUT_UNITS = ("tanh", "linear")  # the Q-networks' output activation (SPEC §7's open choices)
TARGETS = ("trigger", "smdp")  # Q-learning targets per trigger (SPEC §7 as written) or over the behaviour's run
EMPTY_BATTERY = ("recharge", "stay")  # what an empty battery does (SPEC §2: ours; the paper has no deaths)
# Beyond the paper (docs/departures.md): switches whose first value is the paper's model.
SMELL_SATIETY = ("none", "hunger", "below")  # how a fed robot feels an open window's smell
HUNGER_SHAPES = ("linear", "squared", "below", "power")  # how the hunger feeling follows the battery
# What every learner is reinforced by: its controller's own (Table 3) or, beyond the paper, the homeostatic one.
LEARNER_REINFORCEMENTS = ("controller", "homeostatic")
EVENT_TESTS = ("mean", "trend")  # test (b) of event triggering: against the record's mean, or its linear trend
# Readings of the lamps' rules (§3.1: a source "can only release energy a few times before it is exhausted"; to get
# more the robot "has to restart the whole process by hitting the light again"), the first value ours by default.
LAMP_SPENDING = ("opened-windows", "eaten-windows", "energy-taken")  # what exhausts a lamp
WINDOW_REOPENING = ("on-contact", "after-leaving")  # when a bump may open the lamp's next window
TABLE2_DEPENDENCIES = (
    # hunger pain  restl. temp.  eating smell  warmth prox.
    (-0.2, -0.3, -0.2, +0.2, +0.4, +0.3, 0.0, 0.0),  # happiness
    (+0.7, 0.0, +0.1, -0.2, -0.4, 0.0, -0.2, 0.0),  # sadness
    (-0.2, +0.7, -0.2, -0.1, -0.2, -0.2, 0.0, 0.0),  # fear
    (+0.2, +0.1, +0.7, -0.2, -0.2, 0.0, 0.0, 0.0),  # anger
)
TABLE2_BIAS = (+0.1, -0.1, 0.0, 0.0)
# Happiness is the one positive emotion (§3.4.2): the sign used by Eq. 13 and Eq. 14.
EMOTION_VALENCE = (+1.0, -1.0, -1.0, -1.0)


def _check(condition: bool, name: str, value: Any, expected: str) -> None:
    """Raises a ValueError naming the parameter, its value and what was expected."""
    if not condition:
        raise ValueError(f"{name}={value!r}: expected {expected}")


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _is_sequence(value: Any) -> bool:
    return isinstance(value, (tuple, list))


def check_robot_emotions(config: EmotionConfig) -> None:
    """An emotion model a robot can run: one row per emotion of Table 2, one column per feeling of the world.

    The standalone `EmotionModel` takes any matrix (Fig. 2's one emotion); the robot's controller, its statistics
    (dominant_<emotion>_pct) and its Q-networks' 8 inputs need Table 2's 4 × 8.

    Raises:
        ValueError: naming the dependencies' shape and the one expected.
    """
    shape = (len(config.dependencies), len(config.dependencies[0]))
    expected = (len(EMOTION_NAMES), len(FEELING_NAMES))
    _check(
        shape == expected,
        "emotion.dependencies",
        config.dependencies,
        f"a {expected[0]} × {expected[1]} matrix for the robot"
        f" ({', '.join(EMOTION_NAMES)} × {', '.join(FEELING_NAMES)}), not {shape[0]} × {shape[1]}",
    )


@dataclasses.dataclass(frozen=True)
class WorldConfig:
    """The survival task: control timing, sensors, energy and food sources (SPEC §1–3).

    Attributes:
        control_dt: simulated seconds per control step [chosen: 0.05 s].
        v_max: wheel rim speed at full command, m/s; 0.1 m/s covers 5 mm per control step (SPEC §1).
        motor_noise: each wheel command is multiplied by U(1 − x, 1 + x) every step [chosen: 0.05].
        proximity_noise: an IR reading of 7 … 1022 × U(1 − x, 1 + x) [SPEC §1: ±10 %]; the probe table itself
            (Michel's simulator, SPEC §1) is in `sensors.IR_PROBE_POINTS_MM` and `sensors.IR_PROBE_VALUES`.
        light_range: a lamp farther than this is not seen, m (Michel's simulator: 250 mm).
        light_half_angle: a lamp farther off the sensor axis than this is not seen, degrees (±60°; at most 60).
        light_noise: ambient-light reading × U(1 − x, 1 + x) [SPEC §1: ±5 %].
        c_idle: energy spent every step, per unit of full battery [chosen: 1e-4].
        c_motor: extra energy per step at full motor usage u = 1 [chosen: 1e-4; SPEC §2's food budget, issue 9].
        window_steps: W, length of a lamp's release window after a bump, steps [chosen: 40].
        energy_gain: g, energy gained per step at full rear light during a window [chosen: 0.015].
        windows_per_lamp: K, release windows before a lamp is exhausted [chosen: 15; issue 9].
        recovery_steps: R, steps an exhausted lamp stays dark [chosen: 50,000; issue 9].
        odour_radius: smell is 1 while an open window's lamp is closer than this, m [chosen: 0.2].
        still_threshold: the centre moved less than this in a step counts as standing still, m [chosen: 0.5 mm].
        restlessness_up: restlessness gained per still step [chosen: 0.005].
        restlessness_down: restlessness lost per moving step [chosen: 0.01].
        temperature_rate: T ← T + rate · (min(1, temperature_gain · u) − T) per step [chosen: 0.01].
        temperature_gain: the motor usage at which temperature saturates is 1 / this: the temperature sensation
            tends to min(1, gain · u) [chosen: 1, temperature follows u itself; a free constant of the fitted world,
            docs/departures.md item 22].
        start_clearance: a start pose keeps the robot's centre this far from every obstacle, m [chosen: 0.06].
        lamp_spent_by: a reading of §3.1's "a few times": what exhausts a lamp. "opened-windows": each window
            opened spends one of its K, eaten from or not [chosen, the default]; "eaten-windows": a window is spent
            when it closes if energy was taken in it; "energy-taken": a lit lamp holds K · lamp_energy_per_window of
            energy, each step's gain is taken from it, and it is exhausted when it is empty (K then counts nothing
            else). docs/departures.md, "readings of the lamps' rules".
        window_reopens: a reading of §3.1's "hitting the light again": "on-contact" (any contact with a lit lamp
            whose window is closed opens the next one, so a robot pushing on opens them back to back) [chosen, the
            default] or "after-leaving" (the next window needs a new hit: contact with the lamp must have broken
            since its last window opened).
        lamp_energy_per_window: with lamp_spent_by "energy-taken", a lamp holds K times this [chosen: 0.242, the
            pacing oracle's yield per window in the default reading, results/oracle-150k/at-triggers-pacing, so
            that the bound's lamps hold what they give it today].
        empty_battery: what a learning trial does when E reaches 0 (a death, counted either way): "recharge" (E = 1
            at a random free pose, emotions and triggering restart; SPEC §2) or "stay" (E stays at 0 and the robot
            goes on where it is, eating when it can) [chosen; the paper describes no deaths].
    """

    control_dt: float = 0.05
    v_max: float = 0.1
    motor_noise: float = 0.05
    proximity_noise: float = 0.10
    light_range: float = 0.25
    light_half_angle: float = 60.0
    light_noise: float = 0.05
    c_idle: float = 1e-4
    c_motor: float = 1e-4
    window_steps: int = 40
    energy_gain: float = 0.015
    windows_per_lamp: int = 15
    recovery_steps: int = 50_000
    odour_radius: float = 0.2
    still_threshold: float = 0.0005
    restlessness_up: float = 0.005
    restlessness_down: float = 0.01
    temperature_rate: float = 0.01
    temperature_gain: float = 1.0
    start_clearance: float = 0.06
    lamp_spent_by: str = "opened-windows"
    window_reopens: str = "on-contact"
    lamp_energy_per_window: float = 0.242
    empty_battery: str = "recharge"

    @property
    def reopen_after_leaving(self) -> bool:
        """The next window needs a new hit (`window_reopens` "after-leaving"): for the kernels' records."""
        return self.window_reopens == "after-leaving"

    @property
    def spend_eaten_windows_only(self) -> bool:
        """A window is spent only if eaten from (`lamp_spent_by` "eaten-windows")."""
        return self.lamp_spent_by == "eaten-windows"

    @property
    def lamp_holds_energy(self) -> bool:
        """A lamp is spent by the energy taken (`lamp_spent_by` "energy-taken")."""
        return self.lamp_spent_by == "energy-taken"

    @property
    def lamp_energy(self) -> float:
        """What a lit lamp holds with `lamp_spent_by` "energy-taken", energy units: K · lamp_energy_per_window."""
        return self.windows_per_lamp * self.lamp_energy_per_window

    def __post_init__(self) -> None:
        _check(self.empty_battery in EMPTY_BATTERY, "empty_battery", self.empty_battery, f"one of {EMPTY_BATTERY}")
        _check(self.lamp_spent_by in LAMP_SPENDING, "lamp_spent_by", self.lamp_spent_by, f"one of {LAMP_SPENDING}")
        _check(
            self.window_reopens in WINDOW_REOPENING,
            "window_reopens",
            self.window_reopens,
            f"one of {WINDOW_REOPENING}",
        )
        positive = ("control_dt", "v_max", "light_range", "odour_radius", "lamp_energy_per_window")
        for name in positive:
            value = getattr(self, name)
            _check(_is_number(value) and value > 0, name, value, "a finite number > 0")
        non_negative = (
            "c_idle",
            "c_motor",
            "energy_gain",
            "still_threshold",
            "restlessness_up",
            "restlessness_down",
            "start_clearance",
        )
        for name in non_negative:
            value = getattr(self, name)
            _check(_is_number(value) and value >= 0, name, value, "a finite number >= 0")
        _check(
            _is_number(self.temperature_gain) and self.temperature_gain >= 1,
            "temperature_gain",
            self.temperature_gain,
            "a number >= 1 (1: temperature follows the motor usage; more: it saturates below full usage)",
        )
        for name in ("motor_noise", "proximity_noise", "light_noise", "temperature_rate"):
            value = getattr(self, name)
            _check(_is_number(value) and 0 <= value <= 1, name, value, "a number in [0, 1]")
        _check(
            _is_number(self.light_half_angle) and 0 < self.light_half_angle <= 60,
            "light_half_angle",
            self.light_half_angle,
            "degrees in (0, 60] (Michel's 450·cos(1.5·angle) falls to 0 at 60°; beyond it the light would go negative)",
        )
        for name in ("window_steps", "windows_per_lamp", "recovery_steps"):
            value = getattr(self, name)
            _check(
                isinstance(value, int) and not isinstance(value, bool) and value >= 1,
                name,
                value,
                "an integer >= 1",
            )


@dataclasses.dataclass(frozen=True)
class EmotionConfig:
    """The emotion model (§2.2, Table 1, Table 2; SPEC §4).

    Attributes:
        ith_a: activation threshold of an emotion for hormone production (Table 1).
        ith_s: selection threshold of the dominant emotion (Table 1).
        c_h: hormone gain on feelings, Eq. 5 (Table 1).
        eta_up: hormone gain η when the drive rises above the hormone, Eq. 8 (Table 1).
        eta_dn: hormone gain η otherwise, Eq. 8 (Table 1).
        dependencies: C_ef, one row per emotion, one column per feeling (Table 2).
        bias: B_e, one per emotion (Table 2).
        valence: +1 for a positive emotion, −1 for a negative one (§3.4.2).
        smell_satiety: beyond the paper (docs/departures.md, "beyond the paper"): how a fed robot feels an open
            window's smell. "none": as Table 2, whatever the battery holds (the paper); "hunger": the smell
            feeling times the hunger sensation (1 − E), so a full robot is indifferent to it; "below": felt only
            while the hunger sensation exceeds `satiety_hunger`.
        satiety_hunger: with smell_satiety "below", the hunger sensation above which smell is felt [0.2].
        hunger_shape: beyond the paper: the hunger feeling's shape, how Eq. 5 takes the hunger sensation
            S = 1 − E. "linear": as it comes (the paper); "squared": S² (a robot at E 0.6 feels 0.16, not 0.4);
            "below": felt only below a battery level b = `hunger_battery`, max(0, (b − E) / b), 1 at E = 0;
            "power": S^p, p = `hunger_exponent` (1 is "linear", 2 "squared"; a free constant of the fitted world,
            docs/departures.md item 22).
        hunger_battery: with hunger_shape "below", the battery level below which hunger is felt [0.7].
        hunger_exponent: with hunger_shape "power", the exponent p of S^p [1].
    """

    ith_a: float = 0.2
    ith_s: float = 0.2
    c_h: float = 0.9
    eta_up: float = 0.98
    eta_dn: float = 0.996
    dependencies: tuple[tuple[float, ...], ...] = TABLE2_DEPENDENCIES
    bias: tuple[float, ...] = TABLE2_BIAS
    valence: tuple[float, ...] = EMOTION_VALENCE
    smell_satiety: str = "none"
    satiety_hunger: float = 0.2
    hunger_shape: str = "linear"
    hunger_battery: float = 0.7
    hunger_exponent: float = 1.0

    def __post_init__(self) -> None:
        for name, valid in (("smell_satiety", SMELL_SATIETY), ("hunger_shape", HUNGER_SHAPES)):
            _check(getattr(self, name) in valid, name, getattr(self, name), f"one of {valid}")
        for name in ("satiety_hunger", "hunger_battery"):
            value = getattr(self, name)
            _check(_is_number(value) and 0 < value < 1, name, value, "a number in (0, 1)")
        _check(
            _is_number(self.hunger_exponent) and self.hunger_exponent > 0,
            "hunger_exponent",
            self.hunger_exponent,
            "a number > 0 (the exponent p of the hunger feeling S^p)",
        )
        for name in ("ith_a", "ith_s", "c_h"):
            value = getattr(self, name)
            _check(_is_number(value), name, value, "a finite number")
        for name in ("eta_up", "eta_dn"):
            value = getattr(self, name)
            _check(_is_number(value) and 0 <= value <= 1, name, value, "a number in [0, 1]")
        rows = self.dependencies
        _check(
            _is_sequence(rows)
            and len(rows) >= 1
            and all(_is_sequence(r) and len(r) == len(rows[0]) >= 1 for r in rows)
            and all(_is_number(v) for r in rows for v in r),
            "dependencies",
            rows,
            "a non-empty rectangular matrix (n_emotions × n_feelings) of finite numbers",
        )
        _check(
            _is_sequence(self.bias) and len(self.bias) == len(rows) and all(_is_number(v) for v in self.bias),
            "bias",
            self.bias,
            f"{len(rows)} finite numbers, one per row of dependencies",
        )
        _check(
            _is_sequence(self.valence)
            and len(self.valence) == len(rows)
            and all(_is_number(v) and v in (-1, 1) for v in self.valence),
            "valence",
            self.valence,
            f"{len(rows)} values of +1 or -1, one per emotion",
        )


@dataclasses.dataclass(frozen=True)
class ControllerConfig:
    """The adaptive controller (§3.3, Eq. 9–11) and its triggering (§3.4.3; SPEC §7–8).

    Attributes:
        hidden_units: hidden units per network (§3.3: 10).
        beta: slope of the activation f(x) = tanh(β x) (§3.3: 0.25).
        learning_rate: back-propagation step size (§3.3: 0.3).
        discount: γ of the Q-learning target (§3.3: 0.9).
        temperature: τ of the Boltzmann selection (§3.3: 0.1).
        init_output_scale: hidden→output weights start uniform in [−x, x] [chosen: 0.1].
        event_tolerance: a change of the dominant emotion's intensity below this never triggers [chosen: 0.05].
        event_sigmas: α, standard deviations beyond which a change triggers (§3.4.3: 2).
        max_interval: steps after which a trigger is forced (§3.4.3: 10,000).
        fixed_interval: steps between triggers of interval-triggered controllers (§3.4.3: 35).
        output_unit: the networks' output activation: "tanh" (§3.3 as printed: Q in (−1, 1)) or "linear"
            (Q = β w_o · h, unbounded) [chosen: linear, the returns under tanh are about −3].
        targets: "trigger" (SPEC §7 as written: T = R_n + γ max Q(s_n), R at the trigger step, γ per trigger) or
            "smdp" (Bradtke & Duff 1995; Sutton, Precup & Singh 1999: the reinforcement of every step of the
            behaviour's run, discounted per step by `step_discount`, plus step_discount^τ max Q(s_n) for a run of
            τ steps; the sum is multiplied by 1 − step_discount, so that Q is in per-step reinforcement units).
        step_discount: γ per control step of the "smdp" targets [chosen: 0.998, a horizon of 500 steps].
        replay: experience replay as in Lin (1992): stored transitions replayed per trigger, each one update
            towards its target with the current networks; 0 for none (the paper's learner) [chosen: 4].
        replay_capacity: transitions each robot's replay memory keeps, the newest [chosen: 2,000].
        min_record: values the record of test (b) of event triggering must hold before (b) can fire; 1 lets it
            fire on the step after a trigger, where σ = 0 and only the tolerance counts (SPEC §8 as written)
            [chosen: 10].
        keep_memory: a selection that re-selects the behaviour already running keeps the behaviours' per-robot
            memory (avoid obstacles' committed spin); False resets it at every selection (SPEC §6 as written)
            [chosen: True].
        event_test: beyond the paper: test (b) of event triggering measures the newest intensity's deviation
            from the record's mean ("mean", SPEC §8 as written) or from the record's least-squares linear trend
            extrapolated to this step, against α times the residuals' σ ("trend"), so that a steadily rising
            record (a starving robot's sadness) is expected and a dip against it is an event.
        death_penalty: beyond the paper: 0 for the paper's model (no learning update across a death, whose
            transition is not one of one world); p > 0: at a death, the learner's last (state, behaviour) is
            updated towards −p as a terminal transition (no successor), so that the end of starving is felt.
        reinforcement: beyond the paper, a switch of the learner-gap study (results/learner-gap): "controller" (each
            controller's own reinforcement of Table 3, the paper's) or "homeostatic" (Keramati & Gutkin 2014's
            drive reduction, with the battery the one internal variable and full its set point: the reinforcement
            of a trigger is the fall of the hunger sensation 1 − E since the robot's previous trigger, i.e. the
            energy gained net of what was spent over the behaviour's run). With `targets` "trigger" only.
        lamp_inputs: beyond the paper, a switch of the learner-gap study: the networks also take what the oracle
            reads and the state lacks, 2 × 3 + 1 inputs after the feelings or sensations: each lamp's lit state,
            each lamp's window-open state (1 or 0) and whether a lamp is in sight (a light reading above the
            behaviours' `light_threshold`). Privileged: a door whose observations carry no lamp states refuses it.

    The defaults of the four fields marked "chosen" above are the learner named "linear-replay" (`LEARNERS`), the
    learning study's; the learner named "paper-literal" is the paper's as printed.
    """

    hidden_units: int = 10
    beta: float = 0.25
    learning_rate: float = 0.3
    discount: float = 0.9
    temperature: float = 0.1
    init_output_scale: float = 0.1
    event_tolerance: float = 0.05
    event_sigmas: float = 2.0
    max_interval: int = 10_000
    fixed_interval: int = 35
    output_unit: str = "linear"
    targets: str = "trigger"
    step_discount: float = 0.998
    replay: int = 4
    replay_capacity: int = 2_000
    min_record: int = 10
    keep_memory: bool = True
    event_test: str = "mean"
    death_penalty: float = 0.0
    reinforcement: str = "controller"
    lamp_inputs: bool = False

    def __post_init__(self) -> None:
        _check(isinstance(self.lamp_inputs, bool), "lamp_inputs", self.lamp_inputs, "true or false")
        _check(
            self.reinforcement in LEARNER_REINFORCEMENTS,
            "reinforcement",
            self.reinforcement,
            f"one of {LEARNER_REINFORCEMENTS}",
        )
        _check(
            self.reinforcement == "controller" or self.targets == "trigger",
            "reinforcement",
            self.reinforcement,
            'targets "trigger" (the homeostatic reinforcement is a trigger-to-trigger drive reduction)',
        )
        _check(self.event_test in EVENT_TESTS, "event_test", self.event_test, f"one of {EVENT_TESTS}")
        _check(
            _is_number(self.death_penalty) and self.death_penalty >= 0,
            "death_penalty",
            self.death_penalty,
            "a number >= 0 (0: no update at a death, the paper's)",
        )
        for name, valid in (("output_unit", OUTPUT_UNITS), ("targets", TARGETS)):
            _check(getattr(self, name) in valid, name, getattr(self, name), f"one of {valid}")
        _check(isinstance(self.keep_memory, bool), "keep_memory", self.keep_memory, "true or false")
        _check(
            _is_number(self.step_discount) and 0 <= self.step_discount < 1,
            "step_discount",
            self.step_discount,
            "a number in [0, 1)",
        )
        _check(
            isinstance(self.replay, int) and not isinstance(self.replay, bool) and self.replay >= 0,
            "replay",
            self.replay,
            "an integer >= 0 (transitions replayed per trigger; 0 for none)",
        )
        for name in ("hidden_units", "max_interval", "fixed_interval", "replay_capacity", "min_record"):
            value = getattr(self, name)
            _check(
                isinstance(value, int) and not isinstance(value, bool) and value >= 1,
                name,
                value,
                "an integer >= 1",
            )
        for name in ("beta", "learning_rate", "temperature"):
            value = getattr(self, name)
            _check(_is_number(value) and value > 0, name, value, "a finite number > 0")
        _check(
            _is_number(self.discount) and 0 <= self.discount < 1,
            "discount",
            self.discount,
            "a number in [0, 1)",
        )
        for name in ("init_output_scale", "event_tolerance", "event_sigmas"):
            value = getattr(self, name)
            _check(_is_number(value) and value >= 0, name, value, "a finite number >= 0")


# The two named learners: the ControllerConfig fields that make each (the rest are the paper's values of §3.3). A
# learner is one flag away (`--learner NAME`, `ExperimentConfig.learner`); `--set controller.<field>` still changes
# a single field on top of it.
LEARNERS: dict[str, dict[str, Any]] = {
    # The paper as printed (§3.3, §3.4.3, SPEC §6–8): tanh output, one update per trigger, test (b) from the step
    # after a trigger, every selection resets the behaviours' memory. It learns nothing in this world
    # (results/paper/: last-half energy at random's).
    "paper-literal": {
        "output_unit": "tanh",
        "targets": "trigger",
        "replay": 0,
        "replay_capacity": 2_000,
        "min_record": 1,
        "keep_memory": False,
    },
    # The learning study's learner (results/superseded/learning-study*/): a linear output, Lin's replay of 4 stored
    # transitions per trigger (2,000 kept), test (b) from a record of 10 values, a re-selected behaviour keeps its
    # memory. It learns what the paper's reinforcement rewards (docs/departures.md).
    "linear-replay": {
        "output_unit": "linear",
        "targets": "trigger",
        "replay": 4,
        "replay_capacity": 2_000,
        "min_record": 10,
        "keep_memory": True,
    },
}
DEFAULT_LEARNER = "linear-replay"
LITERAL_LEARNER = "paper-literal"  # what a run recorded before learners had names ran


def check_learner(name: Any) -> str:
    """Returns a learner's name, or raises a ValueError listing the valid ones."""
    _check(isinstance(name, str) and name in LEARNERS, "learner", name, f"one of {', '.join(LEARNERS)}")
    return name


def learner_config(name: str = DEFAULT_LEARNER, **fields: Any) -> ControllerConfig:
    """The ControllerConfig of a named learner, with any single fields changed on top.

    Args:
        name: a key of `LEARNERS`.
        **fields: ControllerConfig fields that override the learner's.

    Raises:
        ValueError: an unknown learner or field, or a value out of range (named).
    """
    return replace_checked(ControllerConfig(), {**LEARNERS[check_learner(name)], **fields})


@dataclasses.dataclass(frozen=True)
class BehaviourConfig:
    """The three hand-made behaviours' thresholds and steering gains (SPEC §6; every value ours [chosen]).

    `behaviours.py` compiles them into the kernels' arguments; why each has its value is in the README's departures
    (item 13). Readings are normalised (proximity and light in [0, 1], SPEC §1); angles are degrees off the heading.

    Attributes:
        light_threshold: a light reading above this is a lamp (dark noise reads at most 0.056) [0.08].
        proximity_threshold: a proximity reading above this is an obstacle (IR noise reads at most 6/1023) [6/1023].
        spin_rate: avoid obstacles' committed spin, rad per step at full opposite wheel speeds [0.2].
        spin_lag: rad added to a spin's angle before it is cut into steps (servo lag) [0].
        flee_stop: avoid obstacles' flee stops when a front, diagonal or side sensor reads this [0.5].
        nearest_share: the nearest obstacle's bearing averages the sensors reading at least this share of the
            highest reading [0.5].
        lit_weight: … each weighted by 1 + lit_weight · light, so that a lit obstacle (a lamp) wins a tie [10].
        seek_spin_angle: seek light spins in place towards a light more than this far off the heading [45°] …
        seek_full_angle: … and drives at full speed when it is within this [0°].
        seek_turn: seek light's turn per unit sine of the light's bearing [4].
        seek_avoid: seek light's turn away from unlit obstacles, per unit of their readings' sines [2].
        seek_lit: a sensor reading this much light sees its obstacle lit (not avoided) [0.8].
        seek_tie: the turn towards a light straight behind (the rear sensors cannot tell the sides) [1].
        wall_target: the side reading wall following holds (about 32 mm from the side sensor) [0.5].
        wall_side: wall following's turn per unit of side reading off the target [1.5].
        wall_diagonal: … away from the wall per unit of diagonal reading [3].
        wall_front: … away from a wall ahead per unit of front reading [3].
        wall_slow: wall following slows by this per unit of front reading (stops at 0.67) [1.5].
        wall_tie: a wall seen by the front sensors only is kept on the left by this weight [1e-3].
        wall_speed: along a wall (one seen by the six front sensors), wall following's commands times this; with no
            wall in sight it goes at full speed, as §3.3 says [1: full speed along a wall too; the paper does not say,
            a free constant of the fitted world, docs/departures.md item 22].
        seek_lamp_stop: beyond the paper, a switch of the learner-gap study: seek light stops (both wheels 0) when a
            front sensor reads at least this proximity and at least `seek_lit` light, i.e. at a lit lamp; 0: it
            pushes on, as it always has [0; the paper's seek light "moves towards the light", what it does at the
            lamp is ours, docs/departures.md B6].
    """

    light_threshold: float = 0.08
    proximity_threshold: float = 6.0 / 1023.0
    spin_rate: float = 0.2
    spin_lag: float = 0.0
    flee_stop: float = 0.5
    nearest_share: float = 0.5
    lit_weight: float = 10.0
    seek_spin_angle: float = 45.0
    seek_full_angle: float = 0.0
    seek_turn: float = 4.0
    seek_avoid: float = 2.0
    seek_lit: float = 0.8
    seek_tie: float = 1.0
    wall_target: float = 0.5
    wall_side: float = 1.5
    wall_diagonal: float = 3.0
    wall_front: float = 3.0
    wall_slow: float = 1.5
    wall_tie: float = 1e-3
    wall_speed: float = 1.0
    seek_lamp_stop: float = 0.0

    def __post_init__(self) -> None:
        _check(
            _is_number(self.seek_lamp_stop) and 0 <= self.seek_lamp_stop <= 1,
            "seek_lamp_stop",
            self.seek_lamp_stop,
            "a proximity reading in [0, 1] (0: seek light pushes on at a lamp)",
        )
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            _check(_is_number(value) and value >= 0, field.name, value, "a finite number >= 0")
        for name in ("light_threshold", "proximity_threshold"):
            _check(getattr(self, name) < 1, name, getattr(self, name), "a reading in [0, 1)")
        for name in ("flee_stop", "nearest_share", "wall_target", "wall_speed"):
            _check(0 < getattr(self, name) <= 1, name, getattr(self, name), "a reading in (0, 1]")
        for name in ("spin_rate", "seek_lit"):
            _check(getattr(self, name) > 0, name, getattr(self, name), "a finite number > 0")
        _check(
            self.seek_full_angle < self.seek_spin_angle <= 180,
            "seek_spin_angle",
            self.seek_spin_angle,
            f"degrees in (seek_full_angle = {self.seek_full_angle}, 180]",
        )


def replace_checked(config: Any, overrides: Mapping[str, Any]) -> Any:
    """Returns a copy of a config dataclass with fields replaced, refusing unknown names.

    Args:
        config: a frozen config dataclass instance.
        overrides: field name → new value.

    Returns:
        The new, validated instance.

    Raises:
        ValueError: a name is not a field of the config (the message lists the valid ones), or a value is out
            of range.
    """
    fields = {f.name: f for f in dataclasses.fields(config)}
    unknown = sorted(set(overrides) - set(fields))
    if unknown:
        raise ValueError(f"unknown {type(config).__name__} parameter(s) {unknown}: expected one of {sorted(fields)}")
    return dataclasses.replace(config, **dict(overrides))


# Fields a batch's robots must share: each shapes what every robot of the batch runs (the physics model's substeps,
# the loop's respawn, the emotion model's number of emotions and their signs), so robots that differ in one run in
# batches of their own. Every other field of the world, emotion and behaviour configs may differ robot by robot.
BATCH_FIELDS = {
    WorldConfig: ("control_dt", "empty_battery"),
    EmotionConfig: ("valence",),
    BehaviourConfig: (),
}


@dataclasses.dataclass(frozen=True)
class RobotConfigs:
    """One config per robot of a batch, all of one class: the values a batch that mixes settings differs in.

    The world's kernels read a field per robot as a column (`column`); the emotion model steps each group of robots
    that share a config (`groups`). Fields that shape the whole batch (`BATCH_FIELDS`) must be equal.

    Attributes:
        configs: each robot's config, in the batch's row order.

    Raises:
        ValueError: no config, configs of several classes, or robots that differ in a field of `BATCH_FIELDS`.
    """

    configs: tuple

    def __post_init__(self) -> None:
        configs = tuple(self.configs)
        object.__setattr__(self, "configs", configs)
        if not configs:
            raise ValueError("configs=(): expected one config per robot")
        kinds = {type(c) for c in configs}
        if len(kinds) > 1 or not dataclasses.is_dataclass(configs[0]):
            raise ValueError(f"configs of {sorted(k.__name__ for k in kinds)}: expected one config class")
        for name in BATCH_FIELDS.get(type(configs[0]), ()):
            values = list(dict.fromkeys(getattr(c, name) for c in configs))
            if len(values) > 1:
                raise ValueError(
                    f"{type(configs[0]).__name__}.{name} of {values}: expected one value in a batch (robots that "
                    "differ in it run in batches of their own)"
                )
        # Derived values, built once per batch (not fields: checkpoints and equality see the configs alone).
        object.__setattr__(self, "_derived", {})

    @classmethod
    def of(cls, config: Any, n: int) -> RobotConfigs:
        """Each robot's config from one config (every robot's), a sequence of n configs, or a RobotConfigs of n.

        Raises:
            ValueError: a sequence or RobotConfigs of another length than n.
        """
        if isinstance(config, RobotConfigs):
            configs = config.configs
        elif isinstance(config, (list, tuple)):
            configs = tuple(config)
        else:
            configs = (config,) * n
        if len(configs) != n:
            raise ValueError(f"{len(configs)} configs: expected one per robot ({n})")
        return config if isinstance(config, RobotConfigs) else cls(configs)  # one given is kept, its derived values too

    def __len__(self) -> int:
        return len(self.configs)

    @property
    def first(self) -> Any:
        """The first robot's config: every robot's where the batch is `uniform`, and the batch's `BATCH_FIELDS`."""
        return self.configs[0]

    @property
    def uniform(self) -> bool:
        """Whether every robot has the same config."""
        return len(self.groups()) == 1

    def derived(self, key: Any, build: Any) -> Any:
        """`build()`, made once per batch and kept under `key` (hashable: the kernels' records, the behaviours'
        weights). Looked up every step, so the lookup is one dict access."""
        value = self._derived.get(key)
        if value is None:
            value = self._derived[key] = build()
        return value

    def column(self, name: str, dtype: Any = float) -> np.ndarray:
        """(N,) each robot's value of a field (or property) as `dtype` (a Python or numpy type), read-only."""

        def build() -> np.ndarray:
            values = np.array([dtype(getattr(c, name)) for c in self.configs], dtype=dtype)
            values.flags.writeable = False
            return values

        return self.derived((name, dtype), build)

    def groups(self) -> tuple[tuple[Any, np.ndarray], ...]:
        """(config, the rows of the robots that have it), one per distinct config, in order of first appearance."""

        def build() -> tuple:
            rows: dict[Any, list[int]] = {}
            for row, config in enumerate(self.configs):
                rows.setdefault(config, []).append(row)
            return tuple((config, np.array(r, dtype=np.intp)) for config, r in rows.items())

        return self.derived("groups", build)
