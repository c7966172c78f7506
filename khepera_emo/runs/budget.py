"""The food budget of a world (SPEC §2, conditions (4) and (5)), measured with scripted coordinators.

`run_at_triggers` runs the privileged oracle (`scripted.Oracle`) and the `random` controller at the emotional
controller's triggers through the runner's own loop (`trial.control_step`) and counts what they eat, spend and die
of (`Budget`); `write_budget` writes `khepera-emo budget`'s files; `budget_margins` turns a measured budget into
SPEC §2's two margins (a sweep's per-setting budget, `sweep.write_budgets`). It lives with the runs, not beside
`scripted`: it drives the runner's loop and writes run files, and the scripted coordinators are agent-level tools
that import nothing of `runs/`.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import types
from collections.abc import Sequence
from typing import Any

import numpy as np

from khepera_emo import behaviours
from khepera_emo.arena import world as world_lib
from khepera_emo.arena import world_step
from khepera_emo.controller import Coordinator
from khepera_emo.run_setup import Setup
from khepera_emo.runs.results import write_atomic
from khepera_emo.runs.trial import control_step
from khepera_emo.scripted import Oracle, spent_windows


@dataclasses.dataclass
class Budget:
    """The food budget measured over a run of coordinators (SPEC §2), per coordinator.

    Attributes:
        robots: robots run with it; steps: control steps each.
        mean_energy: mean E over all steps and robots.
        deaths_per_100k: deaths per robot per 100,000 steps.
        windows: release windows opened, all robots.
        yield_per_window: ȳ, energy gained per window opened (all gain / windows).
        windows_spent: windows of the lamps' K spent, all robots: `windows` in the default reading of the lamps'
            rules, the eaten ones with "eaten-windows", 0 with "energy-taken"; None in a budget.json written
            before the readings (the default's).
        motor_usage: ū, mean motor usage.
        contact_pct: % of steps in contact with an obstacle.
        behaviour_share: {behaviour: share of steps it drove the robot}.
        spend_per_10k: {behaviour: energy spent per 10,000 steps driven by it}.
        period: steps per period of `deaths_by_period`.
        deaths_by_period: deaths per robot per 100,000 steps in each period, in order.
        energy_by_period: mean E in each period.
        emotion: mean R_e (Eq. 12–13) over all steps and robots, the learner's emotion statistic for this
            coordinator (the emotions run whoever chooses); None in a budget.json written before it was recorded.
        emotion_by_period: mean R_e in each period; None likewise.
    """

    robots: int
    steps: int
    mean_energy: float
    deaths_per_100k: float
    windows: int
    yield_per_window: float
    motor_usage: float
    contact_pct: float
    behaviour_share: dict[str, float]
    spend_per_10k: dict[str, float]
    period: int = 0
    deaths_by_period: tuple[float, ...] = ()
    energy_by_period: tuple[float, ...] = ()
    windows_spent: int | None = None
    emotion: float | None = None
    emotion_by_period: tuple[float, ...] | None = None


def check_overrides(overrides) -> tuple:
    """A budget's `--set` overrides, or a ValueError naming those that are not world fields: the budget measures a
    world's food (SPEC §2), at the triggers of a named learner and world, so only `world.*` keys may change."""
    overrides = tuple(overrides)  # any iterable, a generator too: it is read twice
    others = [key for key, _ in overrides if not key.startswith("world.")]
    if others:
        raise ValueError(f"set={others}: expected world.<field> keys only (a budget measures the world's food)")
    return overrides


def _check_period(period: int, steps: int) -> None:
    """A budget's period: a positive divisor of its steps, or a ValueError naming it."""
    if not isinstance(period, int) or period < 1 or steps % period:
        raise ValueError(f"period={period!r}: expected a positive divisor of steps={steps}")


def run_at_triggers(
    oracle_robots: int,
    random_robots: int,
    steps: int,
    seed: int,
    setup: Setup | None = None,
    oracle: Oracle | None = None,
    every_step: bool = False,
    period: int | None = None,
    progress=None,
) -> dict[str, Budget]:
    """Runs the oracle and a random coordinator at the emotional controller's triggers, in one batch (SPEC §2).

    The random coordinator is the `random` controller (`compared_controllers.CONTROLLERS`): the same triggers,
    uniform choices.
    A robot that dies is recharged and respawned as in a learning trial (SPEC §2), and the death counted.

    Args:
        oracle_robots, random_robots: how many robots each coordinator drives (robots 0 … are the oracle's).
        steps: control steps.
        seed: the seed of every robot's streams.
        setup: the configs (`run_setup.Setup`): the world's, the controller's (the triggering, test (b)'s record, and
            the behaviours' memory: a learner's), the emotion model's (its events are the triggers) and the
            behaviours' tuning (a world may set the last two: `worlds.WORLDS`); default each config's defaults.
        oracle: the oracle's rules (default `Oracle()`).
        every_step: the oracle also chooses on every step between triggers (its robots select whenever its choice
            differs from the running behaviour, so a run is never reset by a selection of itself), instead of only
            at the emotional controller's triggers; the random coordinator still chooses at triggers only.
        period: steps per period of the budgets' per-period deaths and energy (default: the whole run).
        progress: called with 1,000 after every 1,000 steps (a progress bar's update), or None.

    Returns:
        {"oracle": Budget, "random": Budget} (a coordinator with no robots is left out).
    """
    n = oracle_robots + random_robots
    if oracle_robots < 0 or random_robots < 0 or n == 0:
        raise ValueError(
            f"oracle_robots={oracle_robots}, random_robots={random_robots}: expected counts >= 0, not both 0"
        )
    oracle = oracle or Oracle()
    period = steps if period is None else int(period)
    _check_period(period, steps)
    n_periods = steps // period
    deaths_in = np.zeros((n, n_periods))
    energy_in = np.zeros((n, n_periods))
    emotion_in = np.zeros((n, n_periods))
    oracle_rows = np.flatnonzero(np.arange(n) < oracle_robots)
    setup = setup or Setup()
    world = world_lib.BatchedWorld(n, seed=seed, config=setup.world)
    coordinator = Coordinator(["random"] * n, seed=seed, setup=setup)
    is_oracle = np.arange(n) < oracle_robots
    cfg = world.config
    energy = np.zeros(n)
    deaths = np.zeros(n)
    gained = np.zeros(n)
    windows = np.zeros(n)
    windows_spent = np.zeros(n)
    usage = np.zeros(n)
    contact = np.zeros(n)
    by_behaviour = np.zeros((n, len(behaviours.BEHAVIOURS)))
    spent = np.zeros((n, len(behaviours.BEHAVIOURS)))
    observation = world.reset()
    rows = np.arange(n)
    for step in range(steps):
        last = observation
        force = None
        if every_step:
            force = np.zeros(n, dtype=bool)
            force[oracle_rows] = oracle.choose(last, oracle_rows) != coordinator.behaviour[oracle_rows]

        def choose(robots: np.ndarray, chosen: np.ndarray, last=last) -> np.ndarray:
            return np.where(is_oracle[robots], oracle.choose(last, robots), chosen)

        windows_left = world.core.state.windows_left.copy()
        observation, decision, _ = control_step(coordinator, world, observation, choose, force)
        energy += observation.energy
        gained += observation.gained
        windows += observation.opened.sum(axis=1)
        windows_spent += spent_windows(windows_left, world.core.state.windows_left)
        usage += observation.motor_usage
        contact += observation.collision
        by_behaviour[rows, decision.behaviour] += 1
        spent[rows, decision.behaviour] += world_step.energy_spent(cfg.c_idle, cfg.c_motor, observation.motor_usage)
        dead = observation.dead.copy()
        deaths += dead
        deaths_in[:, step // period] += dead
        energy_in[:, step // period] += observation.energy
        emotion_in[:, step // period] += decision.emotion_reward
        if progress is not None and (step + 1) % 1000 == 0:
            progress(1000)
        if dead.any() and cfg.empty_battery == "recharge":
            observation = world.respawn(dead)
            coordinator.restart(dead, death=True)
    budgets = {}
    for name, mask in (("oracle", is_oracle), ("random", ~is_oracle)):
        if not mask.any():
            continue
        total = steps * mask.sum()
        driven = by_behaviour[mask].sum(axis=0)
        budgets[name] = Budget(
            robots=int(mask.sum()),
            steps=steps,
            mean_energy=float(energy[mask].sum() / total),
            deaths_per_100k=float(deaths[mask].sum() / total * 100_000),
            windows=int(windows[mask].sum()),
            yield_per_window=float(gained[mask].sum() / max(windows[mask].sum(), 1)),
            motor_usage=float(usage[mask].sum() / total),
            contact_pct=float(100 * contact[mask].sum() / total),
            behaviour_share={b: float(driven[i] / total) for i, b in enumerate(behaviours.BEHAVIOURS)},
            spend_per_10k={
                b: float(spent[mask, i].sum() / max(driven[i], 1) * 10_000) for i, b in enumerate(behaviours.BEHAVIOURS)
            },
            period=period,
            deaths_by_period=tuple(float(v) for v in deaths_in[mask].sum(axis=0) / (period * mask.sum()) * 100_000),
            energy_by_period=tuple(float(v) for v in energy_in[mask].sum(axis=0) / (period * mask.sum())),
            windows_spent=int(windows_spent[mask].sum()),
            emotion=float(emotion_in[mask].sum() / total),
            emotion_by_period=tuple(float(v) for v in emotion_in[mask].sum(axis=0) / (period * mask.sum())),
        )
    return budgets


@dataclasses.dataclass(frozen=True)
class BudgetRun:
    """What a budget measures: the robots of each coordinator, for how long, and the oracle's rules.

    Attributes:
        oracle_robots, random_robots, steps, seed, every_step: as `run_at_triggers`.
        period: steps per period of the budgets' per-period numbers (a positive divisor of steps).
        eat_below, search_below: the oracle's rules (`scripted.Oracle`).

    Raises:
        ValueError: a bad count, period or seed (named).
    """

    oracle_robots: int = 30
    random_robots: int = 10
    steps: int = 150_000
    period: int = 25_000
    seed: int = 5
    every_step: bool = False
    eat_below: float = 0.9
    search_below: float | None = None

    def __post_init__(self) -> None:
        counts = {"oracle_robots": self.oracle_robots, "random_robots": self.random_robots, "seed": self.seed}
        for name, value in counts.items():
            if not isinstance(value, int) or value < 0:
                raise ValueError(f"{name}={value!r}: expected an integer >= 0")
        if not isinstance(self.steps, int) or self.steps < 1:
            raise ValueError(f"steps={self.steps!r}: expected an integer >= 1")
        _check_period(self.period, self.steps)

    @property
    def oracle(self) -> Oracle:
        """The oracle's rules."""
        return Oracle(self.eat_below, self.search_below)


def budget_setup(overrides: Sequence[tuple[str, Any]] = (), learner: str | None = None, world: str | None = None):
    """The setup a budget runs in: a named learner's triggers in a named world, with `world.*` overrides only
    (`check_overrides`).

    Raises:
        ValueError: an override of another section, an unknown learner or world, a bad value (named).
    """
    from khepera_emo.config import DEFAULT_LEARNER
    from khepera_emo.worlds import DEFAULT_WORLD

    # Setup.resolve checks the learner's and the world's names (config.check_learner, worlds.check_world).
    return Setup.resolve(check_overrides(overrides), learner or DEFAULT_LEARNER, world or DEFAULT_WORLD)


def measure_budget(out, run: BudgetRun, setup: Setup, command: str | None = None, progress=None) -> pathlib.Path:
    """The `budget` command's run: the oracle and random at a learner's triggers in a named world (SPEC §2's
    conditions (4) and (5)), written as `budget.json` and `budget.md` into `out` (`write_budget`).

    Args:
        out: the directory written.
        run: the robots, steps, period, seed and the oracle's rules.
        setup: the configs (`budget_setup`).
        command: the command line, for the record.
        progress: as `run_at_triggers`.

    Returns:
        `out` as a path.
    """
    budgets = run_at_triggers(
        run.oracle_robots,
        run.random_robots,
        run.steps,
        run.seed,
        setup,
        oracle=run.oracle,
        every_step=run.every_step,
        period=run.period,
        progress=progress,
    )
    directory = pathlib.Path(out)
    oracle = {"eat_below": run.eat_below, "search_below": run.search_below, "every_step": run.every_step}
    write_budget(directory, budgets, command=command, oracle=oracle, seed=run.seed, setup=setup)
    return directory


def write_budget(
    directory,
    budgets: dict[str, Budget],
    command: str,
    oracle: dict,
    seed: int,
    setup: Setup,
) -> None:
    """Writes `budget.json` (every number, the world config, the oracle's rules {"eat_below", "search_below",
    "every_step"}, the learner whose triggering it used, the named world, every section's config the triggers ran with
    and the command) and `budget.md` (the tables) into `directory`, atomically; SPEC §2's condition (4) is judged on
    the oracle's numbers. A budget.json without a learner was measured at the paper-literal learner's triggers."""
    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    data = {
        "command": command,
        "seed": seed,
        "oracle_chooses": "every step" if oracle["every_step"] else "at the emotional controller's triggers",
        "oracle": oracle,
        "learner": setup.learner,
        "world": dataclasses.asdict(setup.world),
        "named_world": setup.world_name,
        "configs": {name: dataclasses.asdict(c) for name, c in setup.sections().items()},
        "budgets": {name: dataclasses.asdict(b) for name, b in budgets.items()},
    }
    write_atomic(directory / "budget.json", json.dumps(data, indent=2).encode())
    write_atomic(directory / "budget.md", budget_markdown(data).encode())


def rewrite_markdown(directory) -> str:
    """Rewrites `budget.md` from the `budget.json` beside it (`khepera-emo budget --out DIR --report`), and returns it.

    Raises:
        FileNotFoundError: no budget.json in `directory`.
    """
    path = pathlib.Path(directory) / "budget.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no budget.json (`khepera-emo budget --out {directory}` measures one)")
    text = budget_markdown(json.loads(path.read_text()))
    write_atomic(path.with_name("budget.md"), text.encode())
    return text


def budget_markdown(data: dict) -> str:
    """budget.md's text from budget.json's data: the coordinators' budgets, by period, condition (4) on the oracle's
    numbers, and SPEC §2's two margins from its ȳ and ū (`lamp_margins`) where the oracle ran."""
    budgets = {name: Budget(**b) for name, b in data["budgets"].items()}
    lines = [
        f"# SPEC §2 conditions (4) and (5): the oracle choosing {data['oracle_chooses']}",
        "",
        f"    {data['command']}",
        "",
    ]
    if rules := data.get("oracle"):  # a budget.json from before the oracle's rules were recorded has none
        search = rules["eat_below"] if rules["search_below"] is None else rules["search_below"]
        lines += [
            f"The oracle seeks a lamp it sees at E ≤ {rules['eat_below']} and searches in the dark (wall following) "
            f"at E ≤ {search}.",
            "",
        ]
    lines += [
        "| coordinator | robots × steps | mean E | deaths per 100,000 steps | windows | ȳ | ū | contact % |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, b in budgets.items():
        lines.append(
            f"| {name} | {b.robots} × {b.steps:,} | {b.mean_energy:.3f} | {b.deaths_per_100k:.2f} | {b.windows:,} "
            f"| {b.yield_per_window:.3f} | {b.motor_usage:.3f} | {b.contact_pct:.2f} |"
        )
    if budgets:
        first = next(iter(budgets.values()))
        n = len(first.deaths_by_period)
        lines += ["", f"By period of {first.period:,} steps: deaths per 100,000 steps (mean E)", ""]
        lines.append("| coordinator | " + " | ".join(str(k + 1) for k in range(n)) + " |")
        lines.append("|---|" + "---|" * n)
        for name, b in budgets.items():
            cells = [f"{d:.2f} ({e:.2f})" for d, e in zip(b.deaths_by_period, b.energy_by_period, strict=True)]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    if "oracle" in budgets:
        b = budgets["oracle"]
        holds = b.mean_energy >= 0.6 and b.deaths_per_100k < 1.0
        lines += [
            "",
            f"Condition (4) (mean E ≥ 0.6, fewer than 1 death per 100,000 steps): {'HOLDS' if holds else 'FAILS'}.",
        ]
    if "oracle" in budgets:
        world = types.SimpleNamespace(**data["world"])  # the config the budget ran with, as recorded
        one, three = lamp_margins(budgets["oracle"], world)
        b = budgets["oracle"]
        lines += [
            "",
            f"SPEC §2's two margins, from the oracle's ȳ {b.yield_per_window:.3f} and ū {b.motor_usage:.3f} (K = "
            f"{world.windows_per_lamp}, R = {world.recovery_steps:,}): one lamp falls short of feeding a robot "
            f"standing by it by {one:+.1%} (1 − K ȳ / (c_idle R); must be > 0), and three lamps feed a moving robot "
            f"with {three:+.1%} to spare (3 K ȳ / ((c_idle + c_motor ū) R) − 1; must be > 0): "
            f"{'both HOLD' if one > 0 and three > 0 else 'FAIL'}.",
        ]
    return "\n".join(lines) + "\n"


def lamp_yield(oracle: Budget, world: Any) -> float:
    """What one lamp gives the oracle between two recoveries, energy units: K ȳ, with ȳ the oracle's yield per window
    spent (per window opened in the default reading of the lamps' rules); K · lamp_energy_per_window where a lamp
    holds energy (`lamp_spent_by` "energy-taken"). `world` is a WorldConfig or a budget.json's recorded world
    (which, written before the readings, has the default's)."""
    spent_by = getattr(world, "lamp_spent_by", "opened-windows")
    if spent_by == "energy-taken":
        return world.windows_per_lamp * world.lamp_energy_per_window
    spent = oracle.windows if oracle.windows_spent is None else oracle.windows_spent
    per_window = oracle.yield_per_window * oracle.windows / max(spent, 1)
    return world.windows_per_lamp * per_window


def lamp_margins(oracle: Budget, world: Any) -> tuple[float, float]:
    """SPEC §2's two margins from the oracle's budget, as fractions, with Y a lamp's yield (`lamp_yield`, K ȳ):
    one_lamp_short = 1 − Y / (c_idle R) (> 0: one lamp cannot feed a robot standing by it) and three_lamps_over =
    3 Y / ((c_idle + c_motor ū) R) − 1 (> 0: three lamps feed one that moves)."""
    y, u, r = lamp_yield(oracle, world), oracle.motor_usage, world.recovery_steps
    return 1 - y / (world.c_idle * r), 3 * y / (world_step.energy_spent(world.c_idle, world.c_motor, u) * r) - 1


def budget_margins(measured: dict, world: Any) -> dict[str, float]:
    """SPEC §2's two margins from a measured budget: one lamp must not feed a robot standing by it
    (K · ȳ < c_idle · R) and three must feed one that moves (3 K ȳ > (c_idle + c_motor ū) R).

    Returns:
        ȳ, ū (the oracle's), the oracle's and random's mean energy and deaths per 100,000 steps, and the two
        margins as fractions: one_lamp_short = 1 − K ȳ / (c_idle R) (> 0: one lamp cannot feed), three_lamps_over
        = 3 K ȳ / ((c_idle + c_motor ū) R) − 1 (> 0: three lamps feed a moving robot).
    """
    oracle, random = measured["oracle"], measured["random"]
    one_lamp_short, three_lamps_over = lamp_margins(oracle, world)
    return {
        "y_bar": oracle.yield_per_window,
        "u_bar": oracle.motor_usage,
        "oracle_energy": oracle.mean_energy,
        "oracle_deaths_per_100k": oracle.deaths_per_100k,
        "random_energy": random.mean_energy,
        "random_deaths_per_100k": random.deaths_per_100k,
        "one_lamp_short": one_lamp_short,
        "three_lamps_over": three_lamps_over,
    }
