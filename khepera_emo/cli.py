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


if __name__ == "__main__":
    app()
