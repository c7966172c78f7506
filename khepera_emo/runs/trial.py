"""Learning trials through the batched runner: world + coordinator + behaviours, per-period statistics.

`run_batch` steps a batch of robots — each its own trial, possibly of different controllers — for a number of
steps and returns the per-period statistics (SPEC §10) and the final networks. The experiment (issue 5)
schedules such batches; the `khepera-emo trial` command runs one.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd

from khepera_emo.action_control import ActionCoordinator
from khepera_emo.arena.world import BatchedWorld, Observation
from khepera_emo.compared_controllers import controller_spec
from khepera_emo.config import DEFAULT_LEARNER
from khepera_emo.controller import Coordinator, Decision
from khepera_emo.run_setup import RobotSetups, Setup
from khepera_emo.runs.statistics import ActionPeriodStatistics, PeriodStatistics
from khepera_emo.worlds import DEFAULT_WORLD


def level_classes(controllers: Sequence[str]) -> tuple[type[Coordinator], type[PeriodStatistics]]:
    """The coordinator and the statistics of a batch: behaviour-level controllers (the paper's) or action-level ones
    (`action_control`); a batch runs one level (`experiment.plan_batches` deals the levels apart).

    Raises:
        ValueError: controllers of both levels, or an unknown one (named).
    """
    levels = {controller_spec(name).level for name in controllers}
    if len(levels) > 1:
        raise ValueError(f"controllers={list(controllers)!r}: expected one level per batch, not {sorted(levels)}")
    if levels == {"action"}:
        return ActionCoordinator, ActionPeriodStatistics
    return Coordinator, PeriodStatistics


def control_step(
    coordinator: Coordinator,
    world: BatchedWorld,
    observation: Observation,
    choose: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
    force: np.ndarray | None = None,
) -> tuple[Observation, Decision, np.ndarray]:
    """One step of the loop (SPEC §7) for every robot: the coordinator decides on `observation` and its
    behaviours give wheel commands, the world learns which robots selected (their restlessness resets, SPEC §3)
    and steps with the commands. The runner, the scripted robots, the recorder and the tests all step this way.

    Args:
        coordinator: the robots' controllers.
        world: their world.
        observation: the world's observation at this step.
        choose, force: see `Coordinator.step`.

    Returns:
        The observation after the step (dead robots not yet respawned), the decision that drove it and the
        (N, 2) wheel commands.
    """
    actions, decision = coordinator.step(observation, choose, force)
    world.behaviour_selected(decision.triggered)
    return world.step(actions), decision, actions


@dataclasses.dataclass
class BatchResult:
    """What a batch of trials produced.

    Attributes:
        periods: one row per (robot, period): controller, trial, robot, period (1-based) and the statistics
            of `statistics.PeriodStatistics.close`.
        weights: the final networks, {"hidden": (N, 3, 10, 9), "output": (N, 3, 10)}.
    """

    periods: pd.DataFrame
    weights: dict[str, np.ndarray]


class TrialBatch:
    """A batch of trials, one per robot, all stepped together from a fresh start; resumable.

    Between steps its whole state (world, coordinator, statistics, random streams, tables so far) is data:
    `checkpoint.save` writes it as arrays and JSON, and `checkpoint.restore` into a TrialBatch built with the
    same arguments continues bit for bit (the experiment's checkpoints).

    Args:
        controllers: the controller of each robot (names of `compared_controllers.CONTROLLERS`).
        steps: control steps per trial (a multiple of `period`).
        period: steps per statistics period (a multiple of 100).
        seed: the experiment's seed.
        robots: each robot's global index (its random streams); default 0 … N − 1.
        trials: each robot's trial number within its controller, for the table; default = robots.
        setup: the configs (`run_setup.Setup`; default: each config's defaults), or one setup per robot (a sequence,
            or `run_setup.RobotSetups`): a batch that mixes settings, each robot's trial bit for bit what it is in a
            batch of its own setting (the robots share the learner's config and `config.BATCH_FIELDS`).
        initial_weights: networks to start from (`QNetworks.get_weights()` layout, one row per robot), e.g. a
            trained trial's; default fresh networks.

    Raises:
        ValueError: steps or period out of range, an unknown controller.
    """

    def __init__(
        self,
        controllers: Sequence[str],
        steps: int,
        period: int,
        seed: int,
        robots: Sequence[int] | None = None,
        trials: Sequence[int] | None = None,
        setup: Setup | Sequence[Setup] | RobotSetups | None = None,
        initial_weights: dict[str, np.ndarray] | None = None,
    ):
        if not isinstance(steps, (int, np.integer)) or steps <= 0:
            raise ValueError(f"steps={steps!r}: expected a positive number of steps")
        if not isinstance(period, (int, np.integer)) or period <= 0 or steps % period:
            raise ValueError(f"period={period!r}: expected a positive divisor of steps={steps}")
        n = len(controllers)
        self.controllers = list(controllers)
        self.robots = list(range(n)) if robots is None else [int(r) for r in robots]
        self.trials = self.robots if trials is None else [int(t) for t in trials]
        self.steps, self.period = int(steps), int(period)
        coordinator_class, statistics_class = level_classes(controllers)
        setups = RobotSetups.of(setup, n)
        self.coordinator = coordinator_class(controllers, seed, self.robots, setups)
        if initial_weights is not None:
            self.coordinator.networks.set_weights(initial_weights)
        self.world = BatchedWorld(n, seed=seed, robots=self.robots, config=setups.world)
        self.statistics = statistics_class(n, period)
        self.observation = self.world.reset()
        self.step = 0
        self.tables: list[pd.DataFrame] = []

    @property
    def done(self) -> bool:
        """Whether every robot has run all `steps` of its trial."""
        return self.step >= self.steps

    def run(
        self,
        until: int | None = None,
        progress: Callable[[int], None] | None = None,
        on_step: Callable[[int, Observation, Decision, np.ndarray], None] | None = None,
    ) -> None:
        """Steps every robot up to step `until` (default: the end of the trials).

        Args:
            until: the step to stop after (clipped to `steps`).
            progress: called with the number of steps done since the last call (a progress bar's update).
            on_step: called after every step with (step, the observation after it, the decision that drove
                it, the (N, 2) wheel commands of the behaviours), before a dead robot is respawned — a recorder's
                hook. The observation's arrays are reused: a hook that keeps them must copy them.
        """
        until = self.steps if until is None else min(int(until), self.steps)
        coordinator, world, statistics = self.coordinator, self.world, self.statistics
        observation = self.observation
        reported = self.step
        recharge = world.config.empty_battery == "recharge"
        while self.step < until:
            self.step += 1
            observation, decision, actions = control_step(coordinator, world, observation)
            dead = observation.dead.copy()
            if on_step is not None:
                on_step(self.step, observation, decision, actions)
            statistics.record(
                observation.xy,
                observation.energy,
                observation.collision,
                decision.emotion_reward,
                decision.triggered,
                decision.cause,
                decision.behaviour,
                decision.dominant,
                dead,
            )
            if recharge and dead.any():  # SPEC §2: recharged at a random free pose, emotions restart, networks kept
                observation = world.respawn(dead)
                coordinator.restart(dead, death=True)
            if self.step % self.period == 0:
                table = pd.DataFrame({"controller": self.controllers, "trial": self.trials, "robot": self.robots})
                table["period"] = self.step // self.period
                self.tables.append(table.assign(**statistics.close()))
            if progress is not None and (self.step % 1000 == 0 or self.step == until):
                progress(self.step - reported)
                reported = self.step
        self.observation = observation

    def result(self) -> BatchResult:
        """The periods closed so far and the networks as they are."""
        periods = pd.concat(self.tables, ignore_index=True) if self.tables else pd.DataFrame()
        return BatchResult(periods=periods, weights=self.coordinator.networks.get_weights())


def run_batch(
    controllers: Sequence[str],
    steps: int,
    period: int,
    seed: int,
    robots: Sequence[int] | None = None,
    trials: Sequence[int] | None = None,
    setup: Setup | None = None,
    progress: Callable[[int], None] | None = None,
    initial_weights: dict[str, np.ndarray] | None = None,
    on_step: Callable[[int, Observation, Decision, np.ndarray], None] | None = None,
) -> BatchResult:
    """Runs one trial per robot, all stepped together, from a fresh start, to the end (see `TrialBatch`).

    Args:
        controllers: one controller name per robot (`compared_controllers.CONTROLLERS`).
        steps: control steps per trial.
        period: steps per statistics period (`config.check_period`).
        seed: the seed every robot's streams are spawned from (SPEC §2).
        robots: the robots' global indices (their random streams); default 0 … N − 1.
        trials: each robot's trial number, for the statistics' rows; default 0 … N − 1.
        setup: the configs (`run_setup.Setup`); each config's defaults when None.
        progress: called with the steps done since its last call.
        initial_weights: networks to start from instead of fresh ones (`QNetworks.get_weights()` layout).
        on_step: called after every step with (step, observation, decision, the behaviours' (N, 2) wheel
            commands); see `TrialBatch.run`.

    Returns:
        The per-period statistics and final networks (`BatchResult`).
    """
    batch = TrialBatch(controllers, steps, period, seed, robots, trials, setup, initial_weights)
    batch.run(progress=progress, on_step=on_step)
    return batch.result()


def run_trials(
    controllers: Sequence[str],
    steps: int,
    trials: int,
    period: int | None,
    seed: int,
    out: str | os.PathLike,
    progress: Callable[[int], None] | None = None,
    learner: str = DEFAULT_LEARNER,
    world: str = DEFAULT_WORLD,
) -> BatchResult:
    """`khepera-emo trial`: runs `trials` trials of each controller in one batch and writes the trial directory
    (periods.csv, networks.npz, manifest.json), whole, at `out` (`results.write_trial`, published at once).

    Args:
        controllers: controller names (`compared_controllers.CONTROLLERS`), or ["all"] for the paper's five.
        steps: control steps per trial.
        trials: trials per controller.
        period: steps per statistics period (`periods.check_period`), or None for the one closest to 60 periods
            (`periods.default_period`).
        seed: the seed every robot's streams are spawned from.
        out: the directory to write (replaced whole).
        progress: called with the steps done since its last call.
        learner: the named learner (`config.LEARNERS`), recorded in the manifest's settings.
        world: the named world (`worlds.WORLDS`), recorded there too.

    Returns:
        The batch's result.

    Raises:
        ValueError: an unknown controller or learner or a bad count, naming the option (--steps=0: ...).
        OSError: `out` is not writable (named).
    """
    from khepera_emo.compared_controllers import CONTROLLERS, PAPER_CONTROLLERS
    from khepera_emo.runs import results
    from khepera_emo.runs.periods import check_period, default_period

    names = list(PAPER_CONTROLLERS) if list(controllers) == ["all"] else list(controllers)
    unknown = [name for name in names if name not in CONTROLLERS]
    if unknown:
        raise ValueError(f"unknown controller {unknown[0]!r}: expected one of {', '.join(CONTROLLERS)} (or 'all')")
    if trials <= 0:
        raise ValueError(f"--trials={trials}: expected a positive number of trials")
    if seed < 0:
        raise ValueError(f"--seed={seed}: expected a non-negative integer")
    if period is None:
        period = default_period(steps)  # names --steps if they are not a multiple of 100
    else:
        default_period(steps)
        try:
            check_period(period, steps)
        except ValueError as error:
            raise ValueError(f"--{error}") from None
    try:
        staging = results.staging_dir(out)
    except OSError as error:
        raise OSError(f"--out={str(out)!r} is not writable: {error}") from None
    robots_controllers = [name for name in names for _ in range(trials)]
    trial_numbers = [k for _ in names for k in range(trials)]
    setup = Setup.resolve((), learner, world)
    result = run_batch(robots_controllers, steps, period, seed, trials=trial_numbers, setup=setup, progress=progress)
    settings = {"controllers": names, "trials": trials, "steps": steps, "period": period, "seed": seed}
    settings |= {"learner": learner, "controller_config": dataclasses.asdict(setup.controller)}
    if world != DEFAULT_WORLD:  # a trial directory of the default world reads as it did before worlds had names
        settings["world"] = world
    results.write_trial(staging, result, settings, robots_controllers, trial_numbers)
    results.publish(staging, out)
    return result
