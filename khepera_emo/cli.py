"""The `khepera-emo` command line: short commands over the library's modules."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "disable")  # headless by default: no GLFW warning at import

import numpy as np  # noqa: E402
import typer  # noqa: E402

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__)


@app.callback()
def main() -> None:
    """Gadanho & Hallam (2001), Robot Learning Driven by Emotions, in MuJoCo and dm_control."""


@app.command()
def demo(
    steps: int = typer.Option(6000, help="control steps of 50 ms"),
    seed: int = typer.Option(0, help="seed of the robot's random streams"),
) -> None:
    """A viewer-free rollout of make_env() with a scripted forager touring the lamps; prints what happened."""
    if steps <= 0:
        raise typer.BadParameter(f"--steps={steps}: expected a positive number of steps")
    from khepera_emo.scripted import Forager
    from khepera_emo.task import make_env

    env = make_env(seed=seed)
    timestep = env.reset()
    readings = env.task.robot.readings
    forager = Forager(lamps=(0, 1, 2), eat_below=0.9)
    layout = env.task.core.layout
    collisions = windows = 0
    energy = []
    for _ in range(steps):
        timestep = env.step(forager.act(readings, 0, layout))
        before, readings = readings, env.task.robot.readings
        collisions += int(readings.collision[0])
        windows += int((readings.window_open[0] & ~before.window_open[0]).sum())
        energy.append(readings.energy[0])
        if timestep.last():
            break
    energy = np.asarray(energy)
    typer.echo(f"scripted forager, {len(energy)} steps of {env.task.config.control_dt * 1000:.0f} ms:")
    typer.echo(f"  energy: start 1.000, min {energy.min():.3f}, end {energy[-1]:.3f}")
    typer.echo(f"  lamp windows opened: {windows}; lamps lit at the end: {readings.lamp_lit[0].astype(int).tolist()}")
    typer.echo(f"  steps in collision: {collisions} ({100 * collisions / len(energy):.2f} %)")
    typer.echo(f"  alive: {not readings.dead[0]}; final position {np.round(readings.xy[0], 3).tolist()} m")


def _fail(message: str) -> None:
    """Prints a clear message and exits with code 2 (bad usage), as typer does for bad options."""
    typer.echo(f"Error: {message}", err=True)
    raise typer.Exit(code=2)


@app.command()
def trial(
    controller: list[str] = typer.Option(  # noqa: B008
        ["emotional"], help="controller name(s), or 'all' for the five of Table 3; repeat for several"
    ),
    steps: int = typer.Option(200_000, help="control steps per trial"),
    trials: int = typer.Option(1, help="trials per controller"),
    period: int = typer.Option(50_000, help="steps per statistics period (a multiple of 100 dividing --steps)"),
    seed: int = typer.Option(1, help="the seed every robot's streams are spawned from"),
    out: str = typer.Option("runs/trial", help="directory to write periods.csv, networks.npz, manifest.json"),
) -> None:
    """Runs learning trials through the batched runner and writes per-period statistics and the networks."""
    from khepera_emo import results
    from khepera_emo.controller import CONTROLLERS, PAPER_CONTROLLERS
    from khepera_emo.trial import last_half_means, run_batch

    names = list(PAPER_CONTROLLERS) if controller == ["all"] else controller
    unknown = [name for name in names if name not in CONTROLLERS]
    if unknown:
        _fail(f"unknown controller {unknown[0]!r}: expected one of {', '.join(CONTROLLERS)} (or 'all')")
    if steps <= 0:
        _fail(f"--steps={steps}: expected a positive number of steps")
    if trials <= 0:
        _fail(f"--trials={trials}: expected a positive number of trials")
    period = min(period, steps)
    if period % 100 or steps % period:
        _fail(f"--period={period}: expected a multiple of 100 that divides --steps={steps}")
    try:
        staging = results.staging_dir(out)
    except OSError as error:
        _fail(f"--out={out!r} is not writable: {error}")
    robots_controllers = [name for name in names for _ in range(trials)]
    trial_numbers = [k for _ in names for k in range(trials)]
    from tqdm import tqdm

    with tqdm(total=steps, unit="step", desc=f"{len(robots_controllers)} robots", disable=None) as bar:
        result = run_batch(robots_controllers, steps, period, seed, trials=trial_numbers, progress=bar.update)
    results.write_trial(staging, result, {"controllers": names, "trials": trials, "steps": steps, "seed": seed})
    results.publish(staging, out)
    table = last_half_means(result.periods)
    typer.echo(f"last-half means over {trials} trial(s) of {steps} steps (periods of {period}):")
    typer.echo(table.to_string(float_format=lambda v: f"{v:.3f}"))
    typer.echo(f"written to {out}/")


if __name__ == "__main__":
    app()
