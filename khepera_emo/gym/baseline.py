"""A standard agent beside the paper's: Stable-Baselines3 (DQN or PPO) trained on `khepera-emo/Coordinate-v0`.

Each trial trains one fresh agent on one `gym.CoordinateEnv` — the paper's decision problem (choose a behaviour
at each emotion event, SPEC §8) — for a budget of simulator (control) steps, and keeps the trial's per-period
statistics exactly as the batched runner does (SPEC §10; `CoordinateEnv(period=...)`), so a baseline's
`periods.csv` has the runner's columns and `khepera-emo report` can put it beside the five controllers
(`khepera-emo report DIR --beside OTHER_RUN`). As in the paper's trials, a death respawns the robot with the
lamps as they were and the trial (and the learning) goes on: for the agent a death ends an episode.

A trial stops when its simulator-step budget is spent; the decision running at that moment finishes (it is at
most `max_interval` steps), and only the periods that closed within the budget are kept.

Hyper-parameters are scaled to the budget (`scaled_hyperparameters`): SB3's defaults are sized for millions
of agent steps, and 500,000 simulator steps are only ≈ 5,000 decisions (≈ 1 % of steps trigger, as the
emotional controller's `events_pct` in `results/superseded/learning-500k`). They are recorded in the run's manifest.

Run directory: `manifest.json` (settings, the resolved hyper-parameters, each trial's seed, provenance, state),
`parts/trial-K.csv` (each finished trial's periods, written atomically: a killed run resumes with the trials
not yet finished), `models/trial-K.zip` (the trained agents, SB3's format), and, when every trial is done,
`periods.csv`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
from typing import Any

import pandas as pd

from khepera_emo.config import DEFAULT_LEARNER, LITERAL_LEARNER, PERCEPTIONS, REINFORCEMENTS, check_learner
from khepera_emo.gym.common import trial_seed
from khepera_emo.run_setup import Setup
from khepera_emo.runs import pool, results
from khepera_emo.runs.periods import check_period
from khepera_emo.worlds import DEFAULT_WORLD, check_world

ALGORITHMS = ("dqn", "ppo")
# What the agent chooses: a behaviour at each emotion event (Coordinate-v0, the paper's problem) or the wheel speeds
# every step (Survival-v0 through the batched world, `gym.wheels`; PPO only).
LEVELS = ("decisions", "wheels")
DECISIONS_PER_STEP = 0.01  # expected decisions per simulator step (emotional controller: 0.8–1.3 % of steps)
EXPLORATION_SHARE = 0.2  # DQN's ε falls from 1 to its final value over this share of the expected decisions


def controller_name(algo: str, level: str = "decisions") -> str:
    """The controller column of a baseline's periods: "sb3-dqn", "sb3-ppo" or, at the wheels, "sb3-ppo-wheels"."""
    return f"sb3-{algo}" if level == "decisions" else f"sb3-{algo}-{level}"


def _check_choice(name: str, value: Any, valid: tuple[str, ...]) -> None:
    if value not in valid:
        raise ValueError(f"{name}={value!r}: expected one of {', '.join(valid)}")


def scaled_hyperparameters(algo: str, steps: int) -> dict[str, Any]:
    """SB3 keyword arguments for `algo`, scaled to a budget of `steps` simulator steps.

    With D = `DECISIONS_PER_STEP` × steps expected decisions (≈ 5,000 for 500,000 steps):
    - both: γ = 0.9 (the paper's Q-learning discount, §3.3), SB3's default MLP (two layers of 64).
    - DQN: a replay buffer that holds the whole trial (max(D, 1,000)); learning starts after max(32, D/50)
      decisions and updates every decision (SB3's default waits 100 and updates every 4); the target network
      is copied every max(10, D/50) decisions (default 10,000, twice the whole budget); ε falls from 1 to
      0.05 over `EXPLORATION_SHARE` × D decisions; learning rate 1e-3 (default 1e-4).
    - PPO: rollouts of n_steps = a power of two near D/80, within 16 … 2,048 (default 2,048, more than a
      third of the budget), minibatches of min(32, n_steps), 10 epochs, entropy bonus 0.01 (default 0),
      learning rate 3e-4.

    Args:
        algo: "dqn" or "ppo".
        steps: simulator steps per trial.

    Returns:
        The keyword arguments for the SB3 class; DQN's `exploration_fraction` is relative to the decision cap
        the trainer passes as `total_timesteps` (= steps, since every decision lasts at least one step).
    """
    _check_choice("algo", algo, ALGORITHMS)
    decisions = max(1.0, DECISIONS_PER_STEP * steps)
    common = {"gamma": 0.9}
    if algo == "dqn":
        return {
            **common,
            "learning_rate": 1e-3,
            "buffer_size": int(max(decisions, 1_000)),
            "learning_starts": int(max(32, decisions // 50)),
            "batch_size": 32,
            "train_freq": 1,
            "gradient_steps": 1,
            "target_update_interval": int(max(10, decisions // 50)),
            "exploration_initial_eps": 1.0,
            "exploration_final_eps": 0.05,
            "exploration_fraction": min(1.0, EXPLORATION_SHARE * decisions / steps),
        }
    n_steps = int(min(2048, max(16, 2 ** round(math.log2(max(decisions / 80, 1.0))))))
    return {
        **common,
        "learning_rate": 3e-4,
        "n_steps": n_steps,
        "batch_size": min(32, n_steps),
        "n_epochs": 10,
        "gae_lambda": 0.95,
        "ent_coef": 0.01,
        "clip_range": 0.2,
    }


def baseline_command(settings: dict[str, Any], workers: int, out: str | os.PathLike) -> str:
    """The command line that makes a baseline run of these settings, every value written out (for its manifest)."""
    import shlex

    options = {k: settings[k] for k in ("algo", "steps", "seed", "trials", "period", "perception", "reinforcement")}
    options |= {"workers": workers, "out": out}
    if settings.get("level", "decisions") != "decisions":  # a decisions run's command reads as it did
        options |= {"level": settings["level"], "robots": settings["robots"]}
    options |= {"learner": settings["learner"], "world": settings["world"]}
    words = (f"--{k}={v}" for k, v in options.items() if v is not None)
    return shlex.join(["khepera-emo", "baseline", *words])


def train_trial(
    algo: str,
    steps: int,
    period: int,
    seed: int,
    trial: int,
    perception: str = "feelings",
    reinforcement: str = "emotion",
    hyperparameters: dict[str, Any] | None = None,
    model_path: str | os.PathLike | None = None,
    setup: Setup | None = None,
) -> pd.DataFrame:
    """Trains one agent for `steps` simulator steps and returns the trial's periods (the runner's columns).

    Args:
        algo: "dqn" or "ppo".
        steps: simulator steps (a multiple of `period`).
        period: steps per statistics period (a multiple of 100).
        seed, trial: the run's seed and this trial's number (`trial_seed`).
        perception, reinforcement: Coordinate-v0's options (the paper's emotional controller: feelings, R_e).
        hyperparameters: SB3 keyword arguments (default: `scaled_hyperparameters(algo, steps)`).
        model_path: where to save the trained agent (SB3's zip), or None.
        setup: the run's configs (`overrides.recorded_setup`); default today's default learner's in the default
            world.
    """
    import torch
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.callbacks import BaseCallback

    from khepera_emo.gym import CoordinateEnv

    torch.set_num_threads(1)  # one trial per core: worker processes run side by side
    env = CoordinateEnv(perception=perception, reinforcement=reinforcement, period=period, setup=setup)

    class StopAtBudget(BaseCallback):
        """Ends training once the trial has run its simulator steps."""

        def _on_step(self) -> bool:
            return env.trial_steps < steps

    kwargs = scaled_hyperparameters(algo, steps) if hyperparameters is None else hyperparameters
    agent_class = DQN if algo == "dqn" else PPO
    # SB3 seeds torch, NumPy and the action space with it, and passes it to the env's first reset (the world).
    agent = agent_class("MlpPolicy", env, seed=trial_seed(seed, trial), device="cpu", verbose=0, **kwargs)
    agent.learn(total_timesteps=steps, callback=StopAtBudget())
    if env.trial_steps < steps:  # not reachable: each decision is at least one step and the cap is `steps`
        raise RuntimeError(f"trial {trial} stopped after {env.trial_steps} of {steps} steps")
    if model_path is not None:
        agent.save(model_path)
    rows = [
        {"controller": controller_name(algo), "trial": trial, "robot": trial, "period": number, **values}
        for number, values in enumerate(env.trial_periods[: steps // period], start=1)
    ]
    return pd.DataFrame(rows)


def _trial_job(run_dir: str, trial: int) -> int:
    """One trial of a run directory (a worker's job): trains it and writes its part and model."""
    from khepera_emo.runs.overrides import recorded_setup

    run = pathlib.Path(run_dir)
    manifest = json.loads((run / "manifest.json").read_text())
    settings = manifest["settings"]
    setup = recorded_setup(manifest)  # the run's own configs, never today's defaults
    model_path = run / "models" / f"trial-{trial}.zip"
    if settings.get("level", "decisions") == "wheels":
        from khepera_emo.gym.wheels import train_wheels_trial

        periods = train_wheels_trial(
            settings["reinforcement"],
            settings["steps"],
            settings["period"],
            settings["seed"],
            trial,
            robots=settings["robots"],
            hyperparameters=manifest["hyperparameters"],
            model_path=model_path,
            setup=setup,
            controller=controller_name(settings["algo"], "wheels"),
        )
    else:
        periods = train_trial(
            settings["algo"],
            settings["steps"],
            settings["period"],
            settings["seed"],
            trial,
            settings["perception"],
            settings["reinforcement"],
            manifest["hyperparameters"],
            model_path=model_path,
            setup=setup,
        )
    results.write_atomic(run / "parts" / f"trial-{trial}.csv", periods.to_csv(index=False).encode())
    return trial


@dataclasses.dataclass(frozen=True)
class BaselineSettings:
    """What a baseline run trains: its agent, its scale, and the problem it learns.

    Attributes:
        algo: "dqn" or "ppo".
        steps: simulator steps per trial.
        seed: the run's seed (`trial_seed`).
        trials: agents trained, each its own trial.
        period: steps per statistics period (a multiple of 100 dividing steps; default steps / 20 rounded down to a
            multiple of 100, at least 100).
        perception, reinforcement: Coordinate-v0's options.
        learner: whose triggering and behaviour memory Coordinate-v0 uses (`config.LEARNERS`), recorded in the
            manifest's settings; a run that recorded none used the paper-literal's.
        world: the named world Coordinate-v0 runs in (`worlds.WORLDS`), recorded in the manifest's settings and its
            resolved configs; a run that recorded none ran in the default world.
        level: `LEVELS`: "decisions" (Coordinate-v0) or "wheels" (PPO driving the wheels every step, `gym.wheels`,
            reinforcement one of `vector.REWARDS`, perception unused: the agent sees Survival-v0's observations).
        robots: at the wheels, robots per agent (default `wheels.ROBOTS`); unused at the decisions.
    """

    algo: str
    steps: int
    seed: int
    trials: int = 5
    period: int | None = None
    perception: str = "feelings"
    reinforcement: str = "emotion"
    learner: str = DEFAULT_LEARNER
    world: str = DEFAULT_WORLD
    level: str = "decisions"
    robots: int | None = None

    def manifest_settings(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """The settings as a manifest records them (defaults resolved) and the agent's hyper-parameters.

        Raises:
            ValueError: a bad value (named, with what was expected).
        """
        learner, world = check_learner(self.learner), check_world(self.world)
        algo, steps, period, robots, perception = self.algo, self.steps, self.period, self.robots, self.perception
        _check_choice("algo", algo, ALGORITHMS)
        _check_choice("level", self.level, LEVELS)
        if period is None:
            period = max(100, steps // 20 // 100 * 100) if isinstance(steps, int) else period
        wheels = self.level == "wheels"
        if wheels:
            from khepera_emo.gym import wheels as wheels_lib
            from khepera_emo.gym.vector import REWARDS

            if algo != "ppo":
                raise ValueError(f"algo={algo!r} at level='wheels': expected 'ppo' (DQN chooses discrete actions)")
            _check_choice("reinforcement", self.reinforcement, REWARDS)
            robots = wheels_lib.ROBOTS if robots is None else robots
            hyperparameters = wheels_lib.wheel_hyperparameters()
        else:
            _check_choice("perception", perception, PERCEPTIONS)
            _check_choice("reinforcement", self.reinforcement, REINFORCEMENTS)
            hyperparameters = scaled_hyperparameters(algo, steps)
        counts = (
            ("steps", steps),
            ("trials", self.trials),
            ("period", period),
            *((("robots", robots),) if wheels else ()),
        )
        for name, value in counts:
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"{name}={value!r}: expected an integer >= 1")
        check_period(period, steps)
        if wheels and steps % hyperparameters["n_steps"]:
            rollout = hyperparameters["n_steps"]
            raise ValueError(f"steps={steps!r}: expected a multiple of PPO's rollout ({rollout} steps)")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ValueError(f"seed={self.seed!r}: expected a non-negative integer")
        settings = {
            "algo": algo,
            "steps": steps,
            "seed": self.seed,
            "trials": self.trials,
            "period": period,
            "perception": perception,
            "reinforcement": self.reinforcement,
            "learner": learner,  # Coordinate-v0's triggering (test (b)'s record) and behaviour memory
            "world": world,  # its name; the values are in "resolved", which the trials run with
        }
        if wheels:  # keys only a wheel-level run has: a decisions run's manifest is as it was
            settings |= {"level": self.level, "robots": robots, "perception": None}
        return settings, hyperparameters


def run_baseline(
    settings: BaselineSettings | None,
    out: str | os.PathLike,
    *,
    workers: int = 0,
    resume: bool = False,
    force: bool = False,
    command: str | None = None,
    allow_code_change: bool = False,
) -> pathlib.Path:
    """Trains `settings.trials` agents (in worker processes) into a run directory; returns its path.

    Args:
        settings: what to train; ignored (may be None) with `resume`, which continues with the manifest's.
        out: the run directory.
        workers: processes (0: one per CPU, at most one per trial).
        resume: continue the unfinished run in `out` with its manifest's settings.
        force: replace an existing `out`.
        command: the command line that made the run, for the manifest (default: `baseline_command` of the run's
            settings, every value resolved).
        allow_code_change: resume although the code or today's configs differ from the manifest's (as
            `experiment.run_experiment`); the trials still use the manifest's configs.

    Raises:
        ValueError: a bad value (named, with what was expected).
        FileExistsError: `out` exists and neither resume nor force was given, or its run is finished.
        FileNotFoundError: resume without a run in `out`.
        RuntimeError: a resume whose code or configs changed (named), without allow_code_change.
    """
    from khepera_emo.runs.overrides import resolved_configs

    run = pathlib.Path(out)
    manifest_path = run / "manifest.json"
    if resume:
        manifest = results.resume_manifest(run, force, kind="baseline")
        # The environment's triggering and behaviour memory are a learner's (a run made before learners had names:
        # the paper-literal's).
        learner = manifest["settings"].get("learner", LITERAL_LEARNER)
        world = manifest["settings"].get("world", DEFAULT_WORLD)
        results.check_resumable(run, manifest, resolved_configs(learner=learner, world=world), allow_code_change)
    else:
        if settings is None:
            raise ValueError("settings=None: expected BaselineSettings for a new run (None only with resume)")
        recorded, hyperparameters = settings.manifest_settings()
        results.fresh_out(run, force)
        manifest = {
            "kind": "baseline",
            "command": command or baseline_command(recorded, workers, run),
            "settings": recorded,
            "hyperparameters": hyperparameters,
            "trial_seeds": [trial_seed(recorded["seed"], k) for k in range(recorded["trials"])],
            "resolved": resolved_configs(learner=recorded["learner"], world=recorded["world"]),
            "state": "running",
            "wall_seconds": 0.0,
            **results.provenance(),
        }
        for sub in ("parts", "models"):
            (run / sub).mkdir(parents=True, exist_ok=True)
        results.write_atomic(manifest_path, json.dumps(manifest, indent=2).encode())
    n_trials = manifest["settings"]["trials"]
    pending = [k for k in range(n_trials) if not (run / "parts" / f"trial-{k}.csv").exists()]
    n_workers = max(1, min(workers or os.cpu_count() or 1, len(pending) or 1))
    # Spawned workers even for one trial: a fresh interpreter each, as the experiment's (no forked torch or MuJoCo
    # state, and torch's threads set in the worker, not in the caller). The manifest's wall_seconds is written every
    # minute while a trial is in a worker: a killed session loses at most that.
    pool.run_pool([pool.Job(_trial_job, (str(run), k), run) for k in pending], n_workers)
    parts = [pd.read_csv(run / "parts" / f"trial-{k}.csv") for k in range(n_trials)]
    periods = pd.concat(parts, ignore_index=True)
    results.write_atomic(run / "periods.csv", periods.to_csv(index=False).encode())
    manifest = json.loads(manifest_path.read_text())  # as the pool left it: with the wall time it wrote
    manifest["state"] = "finished"
    results.write_atomic(manifest_path, json.dumps(manifest, indent=2).encode())
    return run
