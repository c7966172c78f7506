"""The `khepera-emo` command line: short commands over the library's modules."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator
from typing import Any

os.environ.setdefault("MUJOCO_GL", "disable")  # headless by default: no GLFW warning at import

import numpy as np  # noqa: E402
import typer  # noqa: E402

from khepera_emo.cli_errors import as_typed, fail  # noqa: E402
from khepera_emo.cli_options import (  # noqa: E402
    Address,
    AllowCodeChange,
    Backend,
    ExperimentWorkers,
    Force,
    Resume,
    Workers,
    check_backend_option,
    check_learner_option,
    check_workers_option,
    check_world_option,
)
from khepera_emo.compared_controllers import CONTROLLERS  # noqa: E402
from khepera_emo.config import DEFAULT_LEARNER, LEARNERS  # noqa: E402
from khepera_emo.worlds import DEFAULT_WORLD, WORLDS  # noqa: E402

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__, rich_markup_mode=None)


@app.callback()
def main() -> None:
    """Gadanho & Hallam (2001), Robot Learning Driven by Emotions, in MuJoCo and dm_control."""


CONTROLLER_NAMES = " | ".join(CONTROLLERS)
WORLD_HELP = (
    f"the world: {' | '.join(WORLDS)} (default: SPEC's rule for the values the paper does not give, "
    "docs/departures.md; a fitted world: item 22 there)"
)
LEARNER_HELP = (
    f"the learner: {' | '.join(LEARNERS)} (linear-replay: the learning study's; paper-literal: the paper's as "
    "printed); --set controller.<field> changes single fields on top"
)


# What the library raises for bad input or a run that cannot go on: each becomes one named line and exit code 2.
_RUN_ERRORS = (FileExistsError, FileNotFoundError, OSError, RuntimeError, ValueError)


@contextlib.contextmanager
def _needs_extra(command: str, extra: str) -> Iterator[None]:
    """Around the imports of a command that needs an optional extra: without it, one line naming the extra to install
    (`cli_errors.fail`, exit 2)."""
    try:
        yield
    except ImportError:
        fail(f'khepera-emo {command} needs the optional extra "{extra}": pip install "khepera-emo[{extra}]"')


def _run_then_point_to_report(start: Callable[[], Any], written: str = "", beside: str = "") -> None:
    """The tail the run commands share: run, a failure as one line (`cli_errors.fail`), then where the run went.

    Args:
        start: starts the run and returns its directory.
        written: what in the directory to name (e.g. "/periods.csv").
        beside: the rest of the suggested report command.
    """
    try:
        run = start()
    except _RUN_ERRORS as error:
        fail(str(error))
    typer.echo(f"finished: {run}{written}; next: khepera-emo report {run}{beside}")


@app.command(short_help="A few seconds' look: a scripted forager through make_env().")
def demo(
    steps: int = typer.Option(6000, help="control steps of 50 ms"),
    seed: int = typer.Option(0, help="seed of the robot's random streams"),
) -> None:
    """A viewer-free rollout of make_env() with a scripted forager touring the lamps; prints what happened."""
    from khepera_emo.scripted import demo_rollout

    try:
        rollout = demo_rollout(steps, seed)
    except ValueError as error:
        fail(str(error))
    energy = rollout.energy
    typer.echo(f"scripted forager, {len(energy)} steps of {rollout.control_dt * 1000:.0f} ms:")
    typer.echo(f"  energy: start 1.000, min {energy.min():.3f}, end {energy[-1]:.3f}")
    typer.echo(
        f"  lamp windows opened: {rollout.windows}; lamps lit at the end: {rollout.lamps_lit.astype(int).tolist()}"
    )
    typer.echo(f"  steps in collision: {rollout.collisions} ({100 * rollout.collisions / len(energy):.2f} %)")
    typer.echo(f"  alive: {rollout.alive}; final position {np.round(rollout.xy, 3).tolist()} m")


@app.command(short_help="Learning trials in one batch: periods.csv and the networks.")
def trial(
    controller: list[str] = typer.Option(  # noqa: B008
        ["emotional"], help=f"the controller: {CONTROLLER_NAMES}, or all (the five of Table 3); repeat for several"
    ),
    steps: int = typer.Option(200_000, help="control steps per trial (a multiple of 100)"),
    trials: int = typer.Option(1, help="trials per controller"),
    period: int = typer.Option(
        None,
        help="steps per statistics period, a multiple of 100 dividing --steps (default: the one closest to "
        "steps / 60, 4,000 for 200,000 steps)",
    ),
    seed: int = typer.Option(1, help="the seed every robot's streams are spawned from"),
    out: str = typer.Option("runs/trial", help="directory to write periods.csv, networks.npz, manifest.json"),
    learner: str = typer.Option(DEFAULT_LEARNER, help=LEARNER_HELP),
    world: str = typer.Option(DEFAULT_WORLD, help=WORLD_HELP),
) -> None:
    """Runs learning trials through the batched runner and writes per-period statistics and the networks."""
    from tqdm import tqdm

    from khepera_emo.analysis.report import last_half_means
    from khepera_emo.runs.trial import run_trials

    check_learner_option(learner)
    check_world_option(world)
    with tqdm(total=steps, unit="step", disable=None) as bar:
        try:
            result = run_trials(
                controller, steps, trials, period, seed, out, progress=bar.update, learner=learner, world=world
            )
        except (OSError, ValueError) as error:
            fail(str(error))
    table = last_half_means(result.periods)
    period = int(result.periods["period"].max())
    typer.echo(f"last-half means over {trials} trial(s) of {steps} steps ({period} periods of {steps // period}):")
    typer.echo(table.to_string(float_format=lambda v: f"{v:.3f}"))
    typer.echo(f"written to {out}/")


def _experiment_help() -> dict[str, str]:
    """The helps of experiment's long options, each on one line of its declaration: those that name each preset's
    value (`experiment_config.presets_have`), and --set's."""
    from khepera_emo.runs.experiment_config import presets_have

    return {
        "controllers": f"controllers to compare, repeat for several: {CONTROLLER_NAMES} (default: the preset's: "
        f"{presets_have('controllers')})",
        "trials": f"trials per controller (default: the preset's: {presets_have('trials')})",
        "steps": f"control steps per trial, a multiple of 100 (default: the preset's: {presets_have('steps')})",
        "period": f"steps per statistics period, a multiple of 100 dividing the steps (default: the preset's: "
        f"{presets_have('period')}; with --steps, the one closest to steps / 60: 20,000 for 1,000,000)",
        "seed": f"the seed every robot's streams are spawned from (default: {presets_have('seed')})",
        "max_batch": f"the most robots stepped together in one batch (default: {presets_have('max_batch')})",
        "set": "override a config field: section.field=value, the value JSON (a field name unique among the sections "
        "may stand alone: c_idle=2e-4); repeat for several",
    }


EXPERIMENT_HELP = _experiment_help()
# The fields of ExperimentConfig that experiment's options set: an error about one names the option (`--steps=-5`).
EXPERIMENT_OPTIONS = ("controllers", "trials", "steps", "period", "seed", "workers", "max_batch", "learner", "world")


@app.command(short_help="The paper's experiment, or a preset of it; resumable.")
def experiment(
    preset: str = typer.Option("quick", help="paper | quick | quick-all | claims | smoke | tiny"),
    controllers: list[str] = typer.Option(None, "--controllers", help=EXPERIMENT_HELP["controllers"]),  # noqa: B008
    trials: int = typer.Option(None, help=EXPERIMENT_HELP["trials"]),
    steps: int = typer.Option(None, help=EXPERIMENT_HELP["steps"]),
    period: int = typer.Option(None, help=EXPERIMENT_HELP["period"]),
    seed: int = typer.Option(None, help=EXPERIMENT_HELP["seed"]),
    out: str = typer.Option(None, help="run directory (default: runs/<preset>)"),
    backend: Backend = "local",
    address: Address = None,
    workers: ExperimentWorkers = None,
    max_batch: int = typer.Option(None, help=EXPERIMENT_HELP["max_batch"]),
    learner: str = typer.Option(None, help=LEARNER_HELP + f" (default: {DEFAULT_LEARNER})"),
    world: str = typer.Option(None, help=WORLD_HELP + f" (default: {DEFAULT_WORLD})"),
    set_: list[str] = typer.Option(None, "--set", help=EXPERIMENT_HELP["set"]),  # noqa: B008
    resume: Resume = None,
    force: Force = False,
    allow_code_change: AllowCodeChange = False,
) -> None:
    """Runs the paper's experiment (or a preset of it): every controller × trial, checkpointed, resumable."""
    from khepera_emo.runs import experiment as experiment_lib
    from khepera_emo.runs.experiment_config import preset_config

    check_backend_option(backend)
    try:
        config = preset_config(
            preset,
            controllers=controllers,
            trials=trials,
            steps=steps,
            period=period,
            seed=seed,
            workers=workers,
            max_batch=max_batch,
            learner=learner,
            world=world,
            overrides=set_,
        )
    except ValueError as error:
        fail(as_typed(error, EXPERIMENT_OPTIONS))
    directory = resume or out or f"runs/{preset}"
    _run_then_point_to_report(
        lambda: experiment_lib.run_experiment(
            config,
            directory,
            resume=resume is not None,
            force=force,
            backend=backend,
            address=address,
            allow_code_change=allow_code_change,
        ),
        "/periods.csv",
    )


@app.command(short_help="A Stable-Baselines3 agent on Coordinate-v0.")
def baseline(
    algo: str = typer.Option(..., help="the Stable-Baselines3 agent: dqn | ppo"),
    steps: int = typer.Option(500_000, help="simulator (control) steps per trial"),
    seed: int = typer.Option(1, help="the seed each trial's agent and world seeds are spawned from"),
    out: str = typer.Option(None, help="run directory (default: runs/sb3-<algo>)"),
    trials: int = typer.Option(5, help="agents trained, each its own trial"),
    period: int = typer.Option(None, help="steps per statistics period (default: steps / 20, a multiple of 100)"),
    perception: str = typer.Option("feelings", help="Coordinate-v0's state: feelings | sensations"),
    reinforcement: str = typer.Option(
        "emotion", help="the reward: emotion (R_e) | sensation (R_s), and at the wheels also homeostatic (ΔE)"
    ),
    level: str = typer.Option(
        "decisions", help="decisions (Coordinate-v0: a behaviour per emotion event) | wheels (PPO drives the wheels)"
    ),
    robots: int = typer.Option(None, help="at the wheels: robots per agent, stepped in one batched world (default 32)"),
    workers: Workers = 0,
    learner: str = typer.Option(
        DEFAULT_LEARNER, help=f"Coordinate-v0's triggering and behaviour memory: {' | '.join(LEARNERS)}"
    ),
    world: str = typer.Option(DEFAULT_WORLD, help=WORLD_HELP),
    resume: Resume = None,
    force: Force = False,
    allow_code_change: AllowCodeChange = False,
) -> None:
    """Trains a Stable-Baselines3 agent on Coordinate-v0 (the paper's decision problem), per-period statistics."""
    with _needs_extra("baseline", "gym"):  # the baseline is a door of gym/: gymnasium, shimmy, stable-baselines3
        import stable_baselines3  # noqa: F401

        from khepera_emo.gym import baseline as baseline_lib
    if algo not in baseline_lib.ALGORITHMS:
        fail(f"--algo={algo!r}: expected one of {', '.join(baseline_lib.ALGORITHMS)}")
    check_workers_option(workers)
    directory = resume or out or f"runs/sb3-{algo}"
    check_learner_option(learner)
    check_world_option(world)
    _run_then_point_to_report(
        lambda: baseline_lib.run_baseline(
            baseline_lib.BaselineSettings(
                algo, steps, seed, trials, period, perception, reinforcement, learner, world, level, robots
            ),
            directory,
            workers=workers,
            resume=resume is not None,
            force=force,
            allow_code_change=allow_code_change,
        ),
        "/periods.csv",
        " --beside <an experiment run>",
    )


@app.command(short_help="Table 4 beside the paper's, the verdicts, Figure 11.")
def report(
    run_dir: str = typer.Argument(..., help="a finished run directory"),
    beside: list[str] = typer.Option(  # noqa: B008
        None, help="another run directory whose controllers join the table (e.g. a baseline beside an experiment)"
    ),
    against: list[str] = typer.Option(  # noqa: B008
        None, help="another run (another world's) set beside this one and the paper in worlds.md, with errors"
    ),
) -> None:
    """Table 4 beside the paper's, Figure 11 and the verdicts, from a run directory (and any --beside runs)."""
    from khepera_emo.analysis.report import write_report
    from khepera_emo.runs.sweep import is_sweep

    if is_sweep(run_dir):
        from khepera_emo.analysis.sweep_report import write_sweep_report

        if beside or against:
            fail("--beside and --against join runs to an experiment's table, not to a sweep's")
        try:
            text = write_sweep_report(run_dir)
        except (FileNotFoundError, ValueError) as error:
            fail(str(error))
        typer.echo(text)
        typer.echo(f"\nwritten: {run_dir}/sweep.md, {run_dir}/sweep.csv, {run_dir}/sweep.png")
        return
    try:
        text = write_report(run_dir, beside=beside or (), against=against or ())
    except (FileNotFoundError, ValueError) as error:
        fail(str(error))
    typer.echo(text)
    typer.echo(
        f"\nwritten: {run_dir}/table4.md, table4.csv, claims.csv (the ledger), figure11.png (and figure11_all.png)"
    )


@app.command(short_help="Every setting of a sweep file, in one worker pool.")
def sweep(
    sweep_file: str = typer.Argument(None, help="the sweep file (TOML; see khepera_emo/runs/sweep.py)"),
    out: str = typer.Option(None, help="the sweep directory (default: runs/sweep)"),
    backend: Backend = "local",
    address: Address = None,
    workers: ExperimentWorkers = None,
    resume: Resume = None,
    force: Force = False,
    allow_code_change: AllowCodeChange = False,
) -> None:
    """Runs every setting of a sweep file as an experiment, all in one worker pool; `report DIR` tabulates it."""
    import shlex

    from khepera_emo.runs import sweep as sweep_lib

    if (sweep_file is None) == (resume is None):
        fail("expected a sweep file, or --resume DIR (not both)")
    check_workers_option(workers)
    check_backend_option(backend)
    try:
        spec = None if resume is not None else sweep_lib.load_sweep(sweep_file)
    except _RUN_ERRORS as error:
        fail(str(error))
    directory = resume or out or "runs/sweep"
    options = {"out": directory, "backend": backend, "workers": workers}
    given = [f"--{key}={value}" for key, value in options.items() if value is not None]
    command = shlex.join(["khepera-emo", "sweep", str(sweep_file), *given]) if resume is None else None
    _run_then_point_to_report(
        lambda: sweep_lib.run_sweep(
            spec,
            directory,
            resume=resume is not None,
            force=force,
            backend=backend,
            address=address,
            workers=workers,
            allow_code_change=allow_code_change,
            command=command,
        )
    )


@app.command(short_help="Morris screening of the free constants (the fitted world).")
def screen(
    out: str = typer.Option(..., help="the study's directory: morris.json, screening.toml, the sweep in OUT/sweep"),
    trajectories: int = typer.Option(5, help="Morris trajectories, each of (free constants + 1) points"),
    levels: int = typer.Option(4, help="Morris grid levels per constant"),
    trials: int = typer.Option(4, help="trials of the emotional controller per point"),
    steps: int = typer.Option(500_000, help="control steps per trial (a multiple of 100)"),
    seed: int = typer.Option(1, help="the seed of every point's robots"),
    workers: Workers = 0,
    report_only: bool = typer.Option(
        False, "--report", help="only analyse what OUT's sweep has finished (whole trajectories): screening.md"
    ),
) -> None:
    """Screens every free constant's effect on the emotional controller's five statistics (docs/departures.md, item
    22): a Morris sample run as a sweep (resume: `khepera-emo sweep --resume OUT/sweep`), then SALib's indices."""
    import pathlib

    with _needs_extra("screen", "fit"):
        from khepera_emo.runs import screening
        from khepera_emo.runs import sweep as sweep_lib
    check_workers_option(workers)
    study = pathlib.Path(out)
    if not report_only:
        try:
            path = screening.write_screening(study, trajectories, levels, trials, steps, seed)
        except ValueError as error:
            fail(as_typed(error, ("trajectories", "levels", "trials", "steps")))
        command = f"khepera-emo screen --out {out} --trajectories {trajectories} --levels {levels} --trials {trials}"
        command += f" --steps {steps} --seed {seed}"
        _run_then_point_to_report(
            lambda: sweep_lib.run_sweep(sweep_lib.load_sweep(path), study / "sweep", workers=workers, command=command),
            beside=f"; khepera-emo screen --out {out} --report",
        )
    try:
        typer.echo(screening.write_screening_report(study))
    except (FileNotFoundError, ValueError) as error:
        fail(str(error))
    typer.echo(f"written: {study}/screening.md, screening.csv, points.csv")


# The fields of a fit's settings and steps that fit's options set: an error about one names the option.
FIT_OPTIONS = ("constants", "trials", "steps", "prune_at", "seed", "pack", "workers", "starts", "predictions")


@app.command(short_help="The fit of the free constants to the paper's emotional row.")
def fit(
    out: str = typer.Option(..., help="the fit's directory: fit.json, study.db (Optuna's storage), candidates/"),
    constants: list[str] = typer.Option(  # noqa: B008
        None, "--constants", help="a free constant to fit (section.field; repeat); a resume uses the fit's own"
    ),
    candidates: int = typer.Option(
        40, help="how many candidates that ran the study should hold (rejected: not counted)"
    ),
    trials: int = typer.Option(6, help="robots of the emotional controller per candidate"),
    steps: int = typer.Option(1_000_000, help="control steps per candidate"),
    prune_at: int = typer.Option(500_000, help="the step at which a candidate reports and may be pruned"),
    seed: int = typer.Option(1, help="the seed of every candidate's robots"),
    pack: int = typer.Option(1, help="candidates a worker runs together in one batch (a new fit; 1: one at a time)"),
    workers: int = typer.Option(1, help="worker processes (local) or Ray tasks, each running candidates"),
    backend: Backend = "local",
    address: Address = None,
    start_from: str = typer.Option(
        None, help="a screening's directory: a new fit's first candidates are its points nearest the paper's row"
    ),
    starts: int = typer.Option(3, help="how many of the screening's points start a new fit (with --start-from)"),
    storage: str = typer.Option(None, help="a new fit's Optuna storage URL, for a Ray cluster (default: OUT/study.db)"),
    report_only: bool = typer.Option(
        False, "--report", help="only write fit.md (the best feasible candidates), and predictions.md once they ran"
    ),
    predictions: int = typer.Option(
        None,
        help="only write predictions.toml: a sweep of the paper's five controllers and the two random "
        "choosers in this many best fits",
    ),
) -> None:
    """Fits the free constants (docs/departures.md, item 22) to the paper's emotional row of Table 4 with Optuna;
    resumable: the study is kept in OUT/study.db, and a rerun goes on to --candidates."""
    with _needs_extra("fit", "fit"):
        from khepera_emo.analysis import fit_report
        from khepera_emo.runs import fit as fit_lib
    check_backend_option(backend)
    try:
        if predictions is not None:
            return typer.echo(fit_lib.prepare_predictions(out, predictions))
        if not report_only:
            fit_lib.fit_from_options(
                out,
                candidates,
                constants=constants,
                trials=trials,
                steps=steps,
                prune_at=prune_at,
                seed=seed,
                pack=pack,
                workers=workers,
                backend=backend,
                address=address,
                start_from=start_from,
                starts=starts,
                storage=storage,
            )
        fit_report.report_fit(out, say=typer.echo)
    except (FileNotFoundError, ValueError) as error:
        fail(as_typed(error, FIT_OPTIONS))


@app.command(short_help="The food budget: the oracle and random at the triggers.")
def budget(
    oracle_robots: int = typer.Option(
        30, help="robots driven by the oracle (condition (4) of docs/model.md §2: at least 30)"
    ),
    random_robots: int = typer.Option(10, help="robots driven by the random coordinator at the same triggers"),
    steps: int = typer.Option(150_000, help="control steps per robot (condition (4): at least 150,000)"),
    period: int = typer.Option(25_000, help="steps per period of the deaths and energy by period"),
    seed: int = typer.Option(5, help="the seed of every robot's streams"),
    every_step: bool = typer.Option(
        False, "--every-step", help="the oracle chooses at every step, not only at the triggers"
    ),
    eat_below: float = typer.Option(0.9, help="the oracle seeks a lamp it sees at or below this energy"),
    search_below: float = typer.Option(None, help="... and searches in the dark at or below this (default: eat-below)"),
    out: str = typer.Option(..., help="directory for budget.json and budget.md"),
    set_: list[str] = typer.Option(None, "--set", help="world.field=value overrides (JSON value)"),  # noqa: B008
    learner: str = typer.Option(DEFAULT_LEARNER, help=f"whose triggering and behaviour memory: {' | '.join(LEARNERS)}"),
    world: str = typer.Option(DEFAULT_WORLD, help=WORLD_HELP),
    report_only: bool = typer.Option(
        False, "--report", help="only rewrite OUT's budget.md from its budget.json (runs nothing)"
    ),
) -> None:
    """The food budget's conditions (4) and (5) (docs/model.md §2): the privileged oracle and the random coordinator."""
    import shlex
    import sys

    from tqdm import tqdm

    from khepera_emo.runs import budget as budget_lib
    from khepera_emo.runs.overrides import parse_override

    if report_only:
        try:
            typer.echo(budget_lib.rewrite_markdown(out))
        except FileNotFoundError as error:
            fail(str(error))
        return
    try:
        with tqdm(total=steps, unit="step", disable=not sys.stderr.isatty()) as bar:
            run = budget_lib.BudgetRun(
                oracle_robots, random_robots, steps, period, seed, every_step, eat_below, search_below
            )
            setup = budget_lib.budget_setup(tuple(parse_override(text) for text in set_ or ()), learner, world)
            command = shlex.join(["khepera-emo", "budget", *sys.argv[2:]])
            directory = budget_lib.measure_budget(out, run, setup, command, progress=bar.update)
    except ValueError as error:
        fail(as_typed(error, ("set", "oracle_robots", "random_robots", "steps", "period", "seed", "learner", "world")))
    typer.echo((directory / "budget.md").read_text())


# What inspect's options set: an error about one names the option (`--epsilon=2`, `--set, --learner: …`).
INSPECT_OPTIONS = ("robots", "steps", "seed", "controller", "epsilon", "set", "learner", "world")


@app.command(short_help="What a robot learned: choices and values per situation.")
def inspect(
    source: str = typer.Argument(..., help="a run directory, or a scripted coordinator: oracle | random | eps-oracle"),
    out: str = typer.Option(
        None, help="directory for inspect.md and the rest (default: runs/inspect-NAME, NAME the run's or coordinator's)"
    ),
    robots: int = typer.Option(20, help="robots run side by side"),
    steps: int = typer.Option(30_000, help="control steps each"),
    seed: int = typer.Option(77, help="the seed of every robot's streams"),
    controller: str = typer.Option("emotional", help="whose networks a run directory gives"),
    epsilon: float = typer.Option(0.25, help="eps-oracle: the share of its choices made uniformly at random"),
    frozen: bool = typer.Option(
        False, "--frozen", help="the run's networks stop learning (default: they learn, as in the run)"
    ),
    learner: str = typer.Option(
        None,
        help=f"a scripted coordinator's triggering and behaviour memory: {' | '.join(LEARNERS)} (default: "
        f"{DEFAULT_LEARNER}; a run directory's own is always used)",
    ),
    set_: list[str] = typer.Option(None, "--set", help="a scripted coordinator's configs: section.field=value"),  # noqa: B008
    world: str = typer.Option(
        None,
        help=f"a scripted coordinator's world: {' | '.join(WORLDS)} (default: {DEFAULT_WORLD}; a run's is its own)",
    ),
    force: bool = typer.Option(False, help="replace an existing --out"),
) -> None:
    """What the robot learned and why: per situation its choices, Q-values, triggers and returns (inspect.md)."""
    import shlex
    import sys

    from tqdm import tqdm

    from khepera_emo.analysis import inspection

    try:
        plan = inspection.prepare_inspection(
            source,
            out,
            robots=robots,
            steps=steps,
            seed=seed,
            overrides=set_,
            learner=learner,
            world=world,
            force=force,
        )
        with tqdm(total=steps, unit="step", desc=f"inspect {plan.name}", disable=None) as bar:
            directory = inspection.run_inspection(
                plan,
                controller=controller,
                epsilon=epsilon,
                learn=not frozen,
                command=shlex.join(["khepera-emo", "inspect", *sys.argv[2:]]),
                progress=bar.update,
            )
    except (FileExistsError, FileNotFoundError, ValueError) as error:
        fail(as_typed(error, INSPECT_OPTIONS, listed=True))
    typer.echo((directory / "inspect.md").read_text())
    typer.echo(f"written: {directory}/inspect.md and the tables and figures beside it")


def _register_media_commands() -> None:
    from khepera_emo import cli_media

    cli_media.register(app)


_register_media_commands()

if __name__ == "__main__":
    app()
