"""The `record` and `replay` commands of `khepera-emo`: MCAP logs of a run and their meshcat replay.

`cli.py` adds them with `register(app)`. Bad usage (an unknown controller, a missing or unreadable file, a
value out of range) prints one line naming the problem and exits with code 2, as typer does for bad options.
"""

from __future__ import annotations

import pathlib
import signal
import time
import warnings

import typer

from khepera_emo.cli_errors import fail
from khepera_emo.cli_options import check_learner_option, check_world_option
from khepera_emo.compared_controllers import CONTROLLERS
from khepera_emo.config import DEFAULT_LEARNER, LEARNERS
from khepera_emo.run_setup import Setup
from khepera_emo.worlds import DEFAULT_WORLD, WORLDS


def record(
    controller: str = typer.Option("emotional", help=f"the controller: {' | '.join(CONTROLLERS)}"),
    from_run: str | None = typer.Option(
        None, "--from-run", help="start from a trained trial's networks: a run directory (`khepera-emo trial --out`)"
    ),
    trial: int = typer.Option(0, help="with --from-run: the trial K of the controller whose networks to use"),
    steps: int = typer.Option(10_000, help="control steps of 50 ms (a multiple of 100)"),
    seed: int = typer.Option(1, help="seed of the robot's random streams"),
    out: str = typer.Option("runs/run.mcap", help="the MCAP file to write"),
    learner: str = typer.Option(
        None, help=f"the learner: {' | '.join(LEARNERS)} (default: {DEFAULT_LEARNER}; with --from-run, the run's)"
    ),
    world: str = typer.Option(
        None, help=f"the world: {' | '.join(WORLDS)} (default: {DEFAULT_WORLD}; with --from-run, the run's)"
    ),
) -> None:
    """Runs one robot and writes every step to an MCAP log that Foxglove opens (pose, lamps, emotions, ...)."""
    from khepera_emo.analysis.worlds_compared import run_world
    from khepera_emo.media import recording
    from khepera_emo.runs import overrides, results

    if controller not in CONTROLLERS:
        fail(f"unknown controller {controller!r}: expected one of {', '.join(CONTROLLERS)}")
    if steps <= 0 or steps % 100:
        fail(f"--steps={steps}: expected a positive multiple of 100")
    if seed < 0:
        fail(f"--seed={seed}: expected a non-negative integer")
    if learner is not None:
        check_learner_option(learner)
    if world is not None:
        check_world_option(world)
    weights = None
    if from_run is not None:
        if learner is not None or world is not None:
            fail("--learner, --world: with --from-run the run's own learner, world and configs are used")
        try:
            weights = results.trained_weights(from_run, controller, trial)
            setup = overrides.directory_setup(from_run)
            learner = setup.learner
        except (OSError, ValueError) as error:
            fail(str(error))
        source = {"from_run": str(pathlib.Path(from_run).resolve()), "controller": controller, "trial": trial}
        source["world"] = run_world(pathlib.Path(from_run))
        typer.echo(f"networks of {controller!r} trial {trial} from {from_run} (learner {learner}, the run's configs)")
    elif trial != 0:
        fail(f"--trial={trial} needs --from-run DIR (the run whose trial K to replay)")
    else:
        learner = learner or DEFAULT_LEARNER
        setup = Setup.resolve((), learner, world or DEFAULT_WORLD)
        source = {"networks": "fresh", "world": world or DEFAULT_WORLD}
    from tqdm import tqdm

    try:
        with tqdm(total=steps, unit="step", desc=f"recording {controller}", disable=None) as bar:
            periods = recording.record(
                out,
                controller,
                steps,
                seed,
                initial_weights=weights,
                source={**source, "learner": learner},
                setup=setup,
                progress=bar.update,
            )
    except OSError as error:
        fail(f"--out={out!r} cannot be written: {error}")
    size = pathlib.Path(out).stat().st_size
    last = periods.iloc[-1]
    typer.echo(
        f"{steps} steps of {controller!r} (seed {seed}) written to {out} ({size / 1e6:.1f} MB); last period: "
        f"energy {last['energy']:.3f}, collisions {last['collisions_pct']:.1f} %, events {last['events_pct']:.2f} %"
    )


def replay(
    log: str = typer.Argument(..., help="an MCAP log written by `khepera-emo record`"),
    html: str | None = typer.Option(None, "--html", help="write one standalone HTML file here instead of serving"),
    max_frames: int = typer.Option(10_000, help="down-sample the animation to at most this many frames"),
    speed: float = typer.Option(10.0, help="playback speed, × simulated time"),
) -> None:
    """Replays a log in meshcat: served live (prints the URL), or as a standalone HTML file with --html."""
    from khepera_emo.media import log_reader
    from khepera_emo.media import replay as replay_lib

    if max_frames < 2:
        fail(f"--max-frames={max_frames}: expected at least 2")
    if not speed > 0:
        fail(f"--speed={speed}: expected a positive multiple of simulated time")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", log_reader.TruncatedRecordingWarning)
            if html is not None:
                written = replay_lib.write_html(log, html, max_frames, speed)
            else:
                vis = replay_lib.serve(log, max_frames, speed)
    except (OSError, log_reader.RecordingError) as error:
        fail(str(error))
    for warning in caught:
        if issubclass(warning.category, log_reader.TruncatedRecordingWarning):
            typer.echo(f"Warning: {warning.message}", err=True)
        else:  # not ours to swallow
            warnings.warn_explicit(warning.message, warning.category, warning.filename, warning.lineno)
    if html is not None:
        typer.echo(f"replay written to {written} ({written.stat().st_size / 1e6:.1f} MB); open it in a browser")
        return
    typer.echo(f"replay of {log} served at {vis.url()} (Ctrl-C to stop)")

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    # A terminal closed or a `kill` must not leave meshcat's server process behind (it runs in its own session).
    for signum in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, interrupt)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        typer.echo("stopped")
    finally:
        replay_lib.stop(vis)


def register(app: typer.Typer) -> None:
    """Adds the `record` and `replay` commands to the `khepera-emo` app."""
    app.command(short_help="One robot's run, every step, to an MCAP log for Foxglove.")(record)
    app.command(short_help="A log replayed in meshcat: live, or one HTML page.")(replay)
