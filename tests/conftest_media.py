"""Fixtures shared by the recording, replay and notebook tests: one small trained run and one small log.

Import the fixtures into a test module (`from conftest_media import small_log, trained_run`). Each is built
once per test process (a module-level cache: a fixture imported into several modules would otherwise be set
up once per module) and reused, so that the three test files together stay fast.
"""

from __future__ import annotations

import dataclasses
import os
import pathlib

os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from khepera_emo.media import recording
from khepera_emo.runs import results  # noqa: E402
from khepera_emo.runs.experiment import run_experiment  # noqa: E402
from khepera_emo.runs.experiment_config import ExperimentConfig  # noqa: E402

TRAINED_CONTROLLERS = ("emotional", "nonemotional")
TRAINED_TRIALS = 2
TRAINED_STEPS = 2000
TRAINED_PERIOD = 500
LOG_TRIAL = 1  # the trial of "emotional" whose networks the log starts from
LOG_STEPS = 1000
LOG_SEED = 3

_cache: dict[str, object] = {}


@dataclasses.dataclass
class SmallLog:
    """A recorded run and what its on_step hook saw, step by step (arrays of leading axis LOG_STEPS)."""

    path: pathlib.Path
    expected: dict[str, np.ndarray]
    periods: object


def _build_trained_run(directory: pathlib.Path) -> pathlib.Path:
    """A tiny experiment through the real runner (one worker: in this process)."""
    config = ExperimentConfig(
        controllers=TRAINED_CONTROLLERS,
        trials=TRAINED_TRIALS,
        steps=TRAINED_STEPS,
        period=TRAINED_PERIOD,
        seed=1,
        workers=1,
    )
    return run_experiment(config, directory)


class _Capture:
    """An on_step hook that keeps copies of robot 0's values."""

    FIELDS = {
        "xy": ("observation", "xy"),
        "heading": ("observation", "heading"),
        "collision": ("observation", "collision"),
        "sensations": ("observation", "sensations"),
        "energy": ("observation", "energy"),
        "gained": ("observation", "gained"),
        "dead": ("observation", "dead"),
        "motor_usage": ("observation", "motor_usage"),
        "lamp_lit": ("observation", "lamp_lit"),
        "window_open": ("observation", "window_open"),
        "bumped": ("observation", "bumped"),
        "feelings": ("decision", "feelings"),
        "hormones": ("decision", "hormones"),
        "intensities": ("decision", "intensities"),
        "dominant": ("decision", "dominant"),
        "emotion_reward": ("decision", "emotion_reward"),
        "reward": ("decision", "reward"),
        "behaviour": ("decision", "behaviour"),
        "triggered": ("decision", "triggered"),
        "cause": ("decision", "cause"),
    }

    def __init__(self):
        self.rows: dict[str, list] = {name: [] for name in self.FIELDS}
        self.rows["step"] = []

    def __call__(self, step, observation, decision, actions):
        self.rows["step"].append(step)
        self.rows.setdefault("wheels", []).append(np.array(actions[0], copy=True))
        sources = {"observation": observation, "decision": decision}
        for name, (source, field) in self.FIELDS.items():
            self.rows[name].append(np.array(getattr(sources[source], field)[0], copy=True))

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: np.array(values) for name, values in self.rows.items()}


@pytest.fixture(scope="session")
def trained_run(tmp_path_factory) -> pathlib.Path:
    """An experiment directory: emotional and nonemotional, 2 trials each, 2,000 steps in periods of 500."""
    if "trained_run" not in _cache:
        _cache["trained_run"] = _build_trained_run(tmp_path_factory.mktemp("media") / "trained")
    return _cache["trained_run"]


@pytest.fixture(scope="session")
def small_log(trained_run, tmp_path_factory) -> SmallLog:
    """1,000 recorded steps of the emotional controller, from trial 1's trained networks."""
    if "small_log" not in _cache:
        path = tmp_path_factory.mktemp("media") / "small.mcap"
        weights = results.trained_weights(trained_run, "emotional", LOG_TRIAL)
        capture = _Capture()
        periods = recording.record(
            path,
            "emotional",
            LOG_STEPS,
            LOG_SEED,
            initial_weights=weights,
            source={"from_run": str(trained_run), "trial": LOG_TRIAL},
            on_step=capture,
        )
        _cache["small_log"] = SmallLog(path=path, expected=capture.arrays(), periods=periods)
    return _cache["small_log"]


def truncated_copy(source: pathlib.Path, target: pathlib.Path, fraction: float) -> pathlib.Path:
    """The first `fraction` of a file's bytes: what a writer killed mid-run leaves."""
    data = source.read_bytes()
    target.write_bytes(data[: int(len(data) * fraction)])
    return target
