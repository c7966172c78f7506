"""The `record` and `replay` commands of `khepera-emo`: MCAP logs of a run and their meshcat replay.

`cli.py` adds them with `register(app)`. Bad usage (an unknown controller, a missing or unreadable file, a
value out of range) prints one line naming the problem and exits with code 2, as typer does for bad options.
"""

from __future__ import annotations

import signal
import time
import warnings

import typer

from khepera_emo.cli_errors import as_typed, fail
from khepera_emo.compared_controllers import CONTROLLERS
from khepera_emo.config import DEFAULT_LEARNER, LEARNERS
from khepera_emo.worlds import DEFAULT_WORLD, WORLDS

# What record's options set: an error about one names the option (`--steps=250`, `--learner, --world: …`).
RECORD_OPTIONS = ("steps", "seed", "trial", "out", "learner", "world")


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
    from tqdm import tqdm

    from khepera_emo.media import recording

    try:
        plan = recording.prepare_recording(
            out, controller, steps, seed, from_run=from_run, trial=trial, learner=learner, world=world
        )
        if plan.note:
            typer.echo(plan.note)
        with tqdm(total=steps, unit="step", desc=f"recording {controller}", disable=None) as bar:
            written = recording.run_recording(plan, progress=bar.update)
    except (OSError, ValueError) as error:
        fail(as_typed(error, RECORD_OPTIONS, listed=True))
    typer.echo(written)  # after the bar is closed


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
