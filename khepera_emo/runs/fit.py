"""The fit of the free constants to the paper's emotional row of Table 4 (issue 36, step 3), with Optuna.

Each Optuna trial is a candidate world: values for the constants fitted (`worlds.FreeConstant`s the screening kept),
every other value at the fit's base (`worlds.FIT_BASE` over the default world). A candidate is judged by running the
emotional controller (the default learner) in it — `trials` robots × `steps` steps, one batch — and its objective is
the distance of its five last-half statistics to the paper's emotional row:

    distance = sqrt( Σ_s ((ours_s − paper_s) / scale_s)² / 5 ),  scale_s = the paper's 95 % CI of s, or FLOORS[s]

where the paper prints a CI of 0 (events: 0.5 ± 0.0, a CI below the table's last digit). A candidate reports the
same distance at `prune_at` steps (over the last half of the periods it has closed), and Optuna's median pruner
stops it there when it is worse than the median of the candidates so far.

Before it runs, a candidate's food budget is measured (`budget.run_at_triggers`, the oracle and random at the
emotional triggers) and SPEC §2's two conditions are Optuna constraints: one lamp must not feed a robot standing by
it, three must feed one that moves. A candidate that breaks one is infeasible: it is rejected before its run (pruned,
with no value), TPE samples away from it, and the best fits reported are feasible ones.

The study lives in an SQLite file (`study.db`) in the fit's directory, so that a killed fit resumes where it stopped:
a candidate cut off mid-run is marked failed by Optuna's heartbeat and run again (`RetryHeartbeatStaleTrialCallback`).
Workers are processes on this machine (each its own `study.optimize` on the shared storage) or Ray tasks doing the
same on a cluster, in the pool of every long run (`pool.run_pool`); Optuna's sampler makes every choice — there is
no search of our own. With `FitSettings.pack` K > 1 a worker asks for K candidates at once instead (Optuna's ask and
tell, keeping their heartbeats) and runs those the food budget keeps in one batch of mixed settings (`evaluate_pack`):
each candidate's run is bit for bit what it is alone, and the batch K × fuller.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import pathlib
import socket
import warnings
from typing import Any

import numpy as np
import pandas as pd

from khepera_emo.compared_controllers import random_baseline
from khepera_emo.config import DEFAULT_LEARNER
from khepera_emo.run_setup import Setup
from khepera_emo.runs import paper_table as paper
from khepera_emo.runs import pool, results
from khepera_emo.runs.paper_table import PAPER_TABLE4
from khepera_emo.runs.periods import STATISTICS, default_period, last_half
from khepera_emo.runs.sweep import explicit_sweep_text
from khepera_emo.worlds import FIT_BASE, FreeConstant, free_constant

# The row fitted: the paper's emotional row of Table 4 (mean, 95 % CI), SPEC §10.
PAPER_ROW = PAPER_TABLE4["emotional"]
STUDY_NAME = "paper-fit"
SETTINGS_FILE = "fit.json"
PREDICTIONS_FILE = "predictions.toml"  # the sweep of the best fits' predictions (`predictions_sweep_text`)
PREDICTIONS_DIR = "predictions"  # where that sweep runs, beside the study
# The paper's five controllers (the rows of its Table 4), and a random chooser at each of their triggers: the baseline
# each learner's deaths are judged against at steady state (the fourth hypothesis of results/world-fit/README.md).
PREDICTED_CONTROLLERS = (*PAPER_TABLE4, *dict.fromkeys(random_baseline(name) for name in PAPER_TABLE4))
STUDY_TRIALS, STUDY_STEPS = 6, 1_000_000  # issue 36's least scale of a candidate (a smaller fit is a trial one)
WITHIN_CIS = 2.0  # the test of the fit: each statistic within twice the paper's 95 % CI (or floor)
POP_LOCK = "study.lock"  # the file the workers of one host lock to take a waiting candidate (`_pop_one_at_a_time`)
HEARTBEAT_S = 60  # a candidate's heartbeat; one silent for 4 of them was cut off, and runs again
# A fit stops at this many candidates the food budget rejected per candidate wanted: a sampler that keeps proposing
# worlds SPEC §2 rejects (its feasible region too small to find) would otherwise never end.
REJECTED_PER_CANDIDATE = 3
CHECKPOINT_STEPS = 50_000  # a candidate's run is saved this often (about a minute of one core at 6 robots)


def scales() -> dict[str, float]:
    """Each statistic's scale in the distance: the paper's 95 % CI, or its floor where the CI is printed as 0."""
    return paper.scales("emotional")


def distance(statistics: dict[str, float]) -> float:
    """The distance of five statistics (last-half means over trials) to the paper's emotional row (module docstring):
    the root mean square of each error over its scale; 1 is "one CI off" on average."""
    return paper.distance(statistics, "emotional")


def errors(statistics: dict[str, float]) -> dict[str, float]:
    """Each statistic's error over its scale, signed (ours − paper's)."""
    return paper.errors(statistics, "emotional")


@dataclasses.dataclass(frozen=True)
class FitSettings:
    """A fit's fixed choices, recorded in its directory's fit.json (a resume uses them, whatever it is given).

    Attributes:
        constants: the "section.field" keys fitted (free constants of `worlds.FREE_CONSTANTS`).
        trials: robots per candidate (issue 36: at least 6).
        steps: steps per candidate (at least 1,000,000).
        prune_at: the step of the intermediate report the pruner judges (500,000).
        seed: every candidate's robots' seed (their differences are the constants').
        sampler_seed: TPE's seed.
        budget_robots, budget_steps: the oracle's and random's robots and steps of each candidate's food budget.
        learner: the named learner.
        pack: candidates a worker asks for at once and runs in one batch of mixed settings (`evaluate_pack`): each
            candidate's run is bit for bit what it is alone, and its batch is `pack` × fuller. 1: one at a time, as
            every fit before packs ran (their fit.json has no pack).
    """

    constants: tuple[str, ...]
    trials: int = 6
    steps: int = 1_000_000
    prune_at: int = 500_000
    seed: int = 1
    sampler_seed: int = 36
    budget_robots: int = 10
    budget_steps: int = 30_000
    learner: str = DEFAULT_LEARNER
    pack: int = 1

    def __post_init__(self) -> None:
        for key in self.constants:
            free_constant(key)  # a ValueError lists the free constants
        if not self.constants:
            raise ValueError("constants=(): expected at least one free constant to fit")
        default_period(self.steps, option="steps")
        if not 0 < self.prune_at < self.steps or self.prune_at % default_period(self.steps):
            raise ValueError(
                f"prune_at={self.prune_at!r}: expected a step inside the run, at the end of a period of "
                f"{default_period(self.steps)}"
            )
        for name in ("trials", "budget_robots", "budget_steps", "pack"):
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 1:
                raise ValueError(f"{name}={getattr(self, name)!r}: expected an integer >= 1")
        for name in ("seed", "sampler_seed"):  # a negative seed failed inside the first candidate's run
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 0:
                raise ValueError(f"{name}={getattr(self, name)!r}: expected a non-negative integer")


def candidate_overrides(values: dict[str, float | int]) -> tuple[tuple[str, Any], ...]:
    """A candidate's overrides: the fit's base, then the fitted constants' values."""
    return (*FIT_BASE.items(), *values.items())


def candidate_setup(values: dict[str, float | int], settings: FitSettings) -> Setup:
    """The setup a candidate runs in: the fit's learner in the default world, with the candidate's overrides."""
    return Setup.resolve(candidate_overrides(values), settings.learner)


def _suggest(trial: Any, constant: FreeConstant) -> float | int:
    """Optuna's choice for one constant, in its range and on its scale."""
    if constant.integer:
        return trial.suggest_int(constant.key, int(constant.low), int(constant.high), log=constant.log)
    return trial.suggest_float(constant.key, constant.low, constant.high, log=constant.log)


def candidate_key(values: dict[str, float | int], settings: FitSettings) -> str:
    """A name for a candidate's run that a retried candidate (the same values, the same fit) shares: the first 16 hex
    digits of the SHA-256 of its overrides and its scale."""
    scale = {k: getattr(settings, k) for k in ("trials", "steps", "seed", "learner")}
    text = json.dumps([list(map(list, candidate_overrides(values))), scale], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def evaluate(
    values: dict[str, float | int],
    settings: FitSettings,
    report: Any = None,
    checkpoint_to: str | os.PathLike | None = None,
) -> tuple[dict[str, float], pd.DataFrame]:
    """Runs the emotional controller in a candidate world; its last-half statistics and its periods.

    Args:
        values: the fitted constants' values.
        settings: the fit's scale.
        report: called as report(distance, step) at `settings.prune_at`, with the distance over the last half of
            the periods closed by then; it may raise to stop the candidate (Optuna's TrialPruned).
        checkpoint_to: a file the run is saved to every `CHECKPOINT_STEPS` steps and resumed from when it is there
            (a candidate cut off by a killed fit runs again from where it was); removed when the run ends, finished
            or pruned. None: no checkpoints.
    """
    keep = None if report is None else (lambda _k, value, step: report(value, step) or True)
    return evaluate_pack([values], settings, keep, checkpoint_to)[0]


def evaluate_pack(
    candidates: list[dict[str, float | int]],
    settings: FitSettings,
    keep: Any = None,
    checkpoint_to: str | os.PathLike | None = None,
) -> list[tuple[dict[str, float], pd.DataFrame] | None]:
    """Runs the emotional controller in several candidate worlds at once, one batch of mixed settings (each
    candidate's robots bit for bit as alone: `run_setup.RobotSetups`); each one's statistics and periods.

    Args:
        candidates: each candidate's fitted constants' values (candidates of one controller config).
        settings: the fit's scale.
        keep: called as keep(k, distance, step) for each candidate k still running at `settings.prune_at`, with the
            distance over the last half of its periods closed by then; False drops it (its robots step on, unread),
            and an exception stops the whole run. None: every candidate runs to the end.
        checkpoint_to: as `evaluate`'s, for the pack: removed when the run ends, or when every candidate is dropped.

    Returns:
        Per candidate, its last-half statistics and its periods, or None where `keep` dropped it.
    """
    from khepera_emo.runs import checkpoint
    from khepera_emo.runs.packs import joined_batch, member_result

    period, n, k = default_period(settings.steps), settings.trials, len(candidates)
    robots = list(range(n))  # each candidate's emotional robots 0 … (its stream is 0)
    batch, rows = joined_batch(
        [
            {
                "controllers": ["emotional"] * n,
                "steps": settings.steps,
                "period": period,
                "seed": settings.seed,
                "robots": robots,
                "trials": robots,
                "setup": candidate_setup(values, settings),
            }
            for values in candidates
        ]
    )
    running = [True] * k
    saved = None if checkpoint_to is None else pathlib.Path(checkpoint_to)
    if saved is not None and saved.exists():
        checkpoint.restore(saved, batch)

    def each_periods() -> list[pd.DataFrame]:  # each candidate's periods so far, from one result of the batch
        result = batch.result()
        return [member_result(result, n * k, mine).periods for mine in rows]

    def judge() -> None:
        # The distance over the last half of the periods closed at prune_at; a pruned candidate never runs again.
        if keep is None:
            return
        try:
            periods = each_periods()
            for j in (j for j in range(k) if running[j]):
                early = periods[j]
                running[j] = bool(
                    keep(j, distance(_means(early[early.period <= settings.prune_at // period])), settings.prune_at)
                )
        except BaseException:
            if saved is not None:
                saved.unlink(missing_ok=True)
            raise
        if saved is not None and not any(running):
            saved.unlink(missing_ok=True)

    if batch.step >= settings.prune_at:  # resumed past it: the retried candidate is judged like the first
        judge()
    stops = sorted({settings.prune_at, *range(CHECKPOINT_STEPS, settings.steps, CHECKPOINT_STEPS), settings.steps})
    for stop in (s for s in stops if s > batch.step):
        if not any(running):
            break
        batch.run(until=stop)
        if saved is not None and stop < settings.steps:
            checkpoint.save(batch, saved)
        if stop == settings.prune_at:
            judge()
    outcomes = [(_means(p), p) if running[j] else None for j, p in enumerate(each_periods())]
    if saved is not None:
        saved.unlink(missing_ok=True)
    return outcomes


def _means(periods: pd.DataFrame) -> dict[str, float]:
    """The five statistics and deaths: each trial's last-half mean, then the mean over trials."""
    late = last_half(periods)
    return {name: float(late[name].mean()) for name in (*STATISTICS, "deaths")}


def food_budget(values: dict[str, float | int], settings: FitSettings) -> dict[str, float]:
    """SPEC §2's margins of a candidate world (`budget.budget_margins`): one_lamp_short > 0 and three_lamps_over > 0
    are its two conditions."""
    from khepera_emo.runs import budget

    setup = candidate_setup(values, settings)
    measured = budget.run_at_triggers(settings.budget_robots, settings.budget_robots, settings.budget_steps, 5, setup)
    return budget.budget_margins(measured, setup.world)


def constraints(margins: dict[str, float]) -> dict[str, float]:
    """Optuna's constraints of a candidate (feasible when each is ≤ 0): SPEC §2's two margins, which must be
    positive — one lamp short of feeding a robot that stands by it, three lamps over what a moving robot spends."""
    return {"one_lamp": -margins["one_lamp_short"], "three_lamps": -margins["three_lamps_over"]}


def open_study(
    directory: str | os.PathLike,
    settings: FitSettings | None = None,
    storage: str | None = None,
    worker: int | None = None,
) -> tuple[Any, FitSettings]:
    """The fit's study in `directory` (created with `settings`, or reopened with the settings it recorded).

    Args:
        directory: the fit's directory.
        settings: a new fit's settings (None: reopen the fit there).
        storage: a new fit's Optuna storage URL, recorded in fit.json and used by every later open (a database
            server that every node of a Ray cluster reaches, e.g. "postgresql://host/db"); None: the SQLite file
            `study.db` in the directory, which a shared filesystem serves to one machine's workers only.
        worker: the worker (0, 1, …) that samples candidates with this study: its sampler's seed is drawn from
            `sampler_seed`, the worker and the candidates the study holds (`sampler_seed_of`). None: `sampler_seed`
            itself (a study opened to read or report; every worker of `run_fit` passes its number).

    Raises:
        FileNotFoundError: no fit there and no settings to start one.
        ValueError: settings that differ from those the fit there recorded.
    """
    import optuna

    directory = pathlib.Path(directory)
    recorded = directory / SETTINGS_FILE
    if recorded.exists():
        data = json.loads(recorded.read_text())  # the settings, and the provenance beside them
        fields = {f.name for f in dataclasses.fields(FitSettings)}
        found = FitSettings(**{**{k: v for k, v in data.items() if k in fields}, "constants": tuple(data["constants"])})
        if settings is not None and settings != found:
            raise ValueError(f"{directory}: a fit with other settings is there ({found}); resume it without settings")
        settings = found
        storage = data.get("storage")
    elif settings is None:
        raise FileNotFoundError(f"{str(directory)!r}: no fit there (no {SETTINGS_FILE}): start one with its settings")
    else:
        directory.mkdir(parents=True, exist_ok=True)
        record = {**dataclasses.asdict(settings), **({"storage": storage} if storage else {}), **results.provenance()}
        results.write_atomic(recorded, json.dumps(record, indent=2).encode())
    with warnings.catch_warnings():
        # The retry of a stale candidate and multivariate TPE are marked experimental by Optuna; we chose them.
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        rdb = optuna.storages.RDBStorage(
            storage or f"sqlite:///{(directory / 'study.db').resolve()}",  # absolute: a worker's directory may differ
            heartbeat_interval=HEARTBEAT_S,
            grace_period=4 * HEARTBEAT_S,
            heartbeat_stale_trial_callback=optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=2),
        )
        sampler = optuna.samplers.TPESampler(seed=settings.sampler_seed, multivariate=True)
    pruner = optuna.pruners.MedianPruner(n_startup_trials=5)
    study = optuna.create_study(study_name=STUDY_NAME, storage=rdb, sampler=sampler, pruner=pruner, load_if_exists=True)
    if worker is not None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            seed = sampler_seed_of(settings, worker, len(study.trials))
            study.sampler = optuna.samplers.TPESampler(seed=seed, multivariate=True)
        _pop_one_at_a_time(study, directory / POP_LOCK)
    return study, settings


def _pop_one_at_a_time(study: Any, lock: pathlib.Path) -> None:
    """Makes the study's workers on this host take a waiting candidate (an enqueued start, or the retry of one cut
    off) one at a time, under an exclusive lock on `lock`.

    Optuna takes one by reading it WAITING and setting it RUNNING; on SQLite, whose transactions take no row lock
    (`SELECT ... FOR UPDATE` does nothing there), two workers can both read it WAITING and both run it, and the
    second to finish fails with "Cannot tell a COMPLETE trial" (optuna/optuna#4621). A fit killed mid-candidate and
    resumed with two workers met it: both took the one retry.
    """
    import fcntl

    take = study._pop_waiting_trial_id  # what Study.ask calls first (Optuna 5.1)

    def take_locked() -> int | None:
        with open(lock, "a") as handle:
            fcntl.flock(handle, fcntl.LOCK_EX)  # released when the file closes
            return take()

    study._pop_waiting_trial_id = take_locked


def sampler_seed_of(settings: FitSettings, worker: int, held: int) -> int:
    """A worker's sampler seed: drawn from the fit's `sampler_seed`, the worker's number and how many candidates the
    study held when it opened.

    Workers seeded alike draw the same candidates while TPE still samples at random (its first ten), so one
    candidate's values would run twice, once on each worker. Counting the candidates held moves a resumed fit's
    workers on from the values they drew before.
    """
    return int(np.random.SeedSequence([settings.sampler_seed, worker, held]).generate_state(1)[0])


def _prepared(trial: Any, settings: FitSettings) -> dict[str, float | int]:
    """A candidate's values, its runner and its food budget; raises TrialPruned where SPEC §2 rejects its world."""
    import optuna

    values = {key: _suggest(trial, free_constant(key)) for key in settings.constants}
    trial.set_user_attr("runner", _runner())  # who runs it: a resume on this host reclaims it if that process died
    # A retried candidate (Optuna's copy of one a killed fit cut off) carries its budget in its user attributes and
    # its constraints in its system attributes; setting them again would only warn. The constraints are set before
    # the budget, so a candidate that carries its budget carries its constraints too.
    margins = trial.user_attrs.get("budget")
    if margins is None:
        margins = food_budget(values, settings)
        for key, value in constraints(margins).items():  # TPE samples away from infeasible candidates
            trial.set_constraint(key, value)
        trial.set_user_attr("budget", margins)
    limits = constraints(margins)
    if any(value > 0 for value in limits.values()):
        # SPEC §2 rejects this world, so no run of it can be the fit: it ends here (pruned, with no value), not
        # after a candidate's run of some twenty minutes of a core.
        trial.set_user_attr("rejected", "SPEC §2's food budget")
        raise optuna.TrialPruned()
    return values


def _ran(trial: Any, directory: pathlib.Path, statistics: dict[str, float], periods: pd.DataFrame) -> float:
    """Keeps a candidate's statistics and periods (`candidates/NNNN.csv`); its distance, the study's value."""
    trial.set_user_attr("statistics", statistics)
    trial.set_user_attr("errors", errors(statistics))
    results.write_atomic(directory / "candidates" / f"{trial.number:04d}.csv", periods.to_csv(index=False).encode())
    return distance(statistics)


def objective(trial: Any, settings: FitSettings, directory: pathlib.Path) -> float:
    """One candidate: its food budget (constraints), its run, its distance; each candidate's periods are kept in
    `candidates/NNNN.csv` beside the study."""
    import optuna

    values = _prepared(trial, settings)

    def report(value: float, step: int) -> None:
        trial.report(value, step)
        if trial.should_prune():
            raise optuna.TrialPruned()

    (directory / "candidates").mkdir(exist_ok=True)
    running = directory / "candidates" / f"{candidate_key(values, settings)}.npz"  # shared by a retry
    statistics, periods = evaluate(values, settings, report, checkpoint_to=running)
    return _ran(trial, directory, statistics, periods)


def _optimize_packs(study: Any, settings: FitSettings, directory: pathlib.Path, candidates: int) -> None:
    """A worker's candidates `settings.pack` at a time (ask and tell): each asked, its food budget measured, and
    those the budget keeps run together (`_run_pack`), until the study holds `candidates` that ran (`_enough`)."""
    import optuna

    while not _enough(candidate_counts(study), candidates):
        with warnings.catch_warnings():  # marked experimental by Optuna; study.optimize calls it before each candidate
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            optuna.storages.fail_stale_trials(study)
        members = []
        while len(members) < settings.pack and not _enough(candidate_counts(study), candidates):
            with warnings.catch_warnings():  # the pack keeps its candidates' heartbeats itself (`_run_pack`)
                warnings.filterwarnings("ignore", "Heartbeat of storage is supposed to be used with Study.optimize")
                trial = study.ask()
            try:
                members.append((trial, _prepared(trial, settings)))
            except optuna.TrialPruned:
                study.tell(trial, state=optuna.trial.TrialState.PRUNED)
        groups: dict[Any, list] = {}  # candidates of one controller config share a batch (`run_setup.RobotSetups`)
        for member in members:
            groups.setdefault(candidate_setup(member[1], settings).controller, []).append(member)
        for group in groups.values():
            _run_pack(study, group, settings, directory)


def _run_pack(study: Any, members: list, settings: FitSettings, directory: pathlib.Path) -> None:
    """Runs candidates (trial, values) in one batch (`evaluate_pack`), reporting each at prune_at and telling the
    study each one's end; their heartbeats are kept while they run. A cut-off pack resumes from its checkpoint when
    its candidates are asked again together."""
    import threading

    import optuna

    def keep(k: int, value: float, step: int) -> bool:
        trial = members[k][0]
        trial.report(value, step)
        if trial.should_prune():
            study.tell(trial, state=optuna.trial.TrialState.PRUNED)
            return False
        return True

    (directory / "candidates").mkdir(exist_ok=True)
    keys = "-".join(candidate_key(values, settings) for _, values in members)
    saved = directory / "candidates" / f"pack-{hashlib.sha256(keys.encode()).hexdigest()[:16]}.npz"
    done = threading.Event()

    def beat() -> None:  # what study.optimize's heartbeat thread does for one candidate, for each of the pack's
        while True:
            for trial, _ in members:
                study._storage.record_heartbeat(trial._trial_id)
            if done.wait(HEARTBEAT_S):
                return

    heart = threading.Thread(target=beat, daemon=True)
    heart.start()
    try:
        outcomes = evaluate_pack([values for _, values in members], settings, keep, checkpoint_to=saved)
    finally:
        done.set()
        heart.join()
    for (trial, _), outcome in zip(members, outcomes, strict=True):
        if outcome is not None:
            study.tell(trial, _ran(trial, directory, *outcome))


def screening_starts(screening: str | os.PathLike, constants: tuple[str, ...], count: int) -> list[dict[str, Any]]:
    """The `count` points of a screening nearest the paper's emotional row (`distance`, at the screening's scale),
    as starting candidates of a fit: each point's values of the fitted constants (the others stay at the fit's base).

    Args:
        screening: a screening's directory, with its points.csv (`khepera-emo screen --report`).
        constants: the fit's constants.
        count: how many points.

    Returns:
        [{"point": name, "distance": at the screening's scale, "values": {constant: value}}], nearest first.

    Raises:
        FileNotFoundError: no points.csv there.
    """
    path = pathlib.Path(screening) / "points.csv"
    if not path.exists():
        raise FileNotFoundError(f"{str(path)!r} does not exist: run khepera-emo screen --out {screening} --report")
    points = pd.read_csv(path)
    points["distance"] = [distance(row) for row in points[list(STATISTICS)].to_dict("records")]
    starts = []
    for row in points.sort_values("distance").head(count).to_dict("records"):
        values = {key: free_constant(key).value(float(row[f"unit:{key}"])) for key in constants}
        starts.append({"point": row["point"], "distance": float(row["distance"]), "values": values})
    return starts


def run_fit(
    directory: str | os.PathLike,
    candidates: int,
    settings: FitSettings | None = None,
    workers: int = 1,
    backend: str = "local",
    address: str | None = None,
    starts: list[dict[str, Any]] = (),
    storage: str | None = None,
) -> Any:
    """Runs (or resumes) the fit until it holds `candidates` candidates that ran (complete, or pruned by the median
    rule): a candidate the food budget rejects costs its budget's run (≈ 80 s) and does not count. It also stops at
    `REJECTED_PER_CANDIDATE` × `candidates` rejected ones, a sampler that does not find the feasible worlds.

    Args:
        directory: the fit's directory (study.db, fit.json, candidates/).
        candidates: how many candidates that ran the study should hold when this returns (a worker's candidate
            a worker stops once those that ran and those running make the count; a running one the food budget
            then rejects leaves its worker sampling on).
        settings: a new fit's settings (None: resume the one there).
        workers: processes (local) or Ray tasks, each running candidates on the shared storage.
        backend: "local" or "ray".
        address: the Ray cluster's address (ray only).
        starts: a new fit's first candidates (`screening_starts`), enqueued before TPE samples any and recorded in
            fit.json; ignored by a fit that has candidates already.
        storage: a new fit's Optuna storage URL (`open_study`; None: study.db in the directory).

    Returns:
        The study.

    Raises:
        ValueError: candidates or workers not an integer >= 1, an unknown backend, settings that differ from the
            fit's (`open_study`).
        RuntimeError: the Ray backend without Ray installed.
    """

    if not (isinstance(candidates, int) and candidates >= 1):
        raise ValueError(f"candidates={candidates!r}: expected an integer >= 1 (the candidates the fit should run)")
    if not (isinstance(workers, int) and not isinstance(workers, bool) and workers >= 1):
        raise ValueError(f"workers={workers!r}: expected an integer >= 1 (optimisers: processes or Ray tasks)")
    pool.check_backend(backend)  # before a new fit's files are written
    directory = pathlib.Path(directory)
    study, settings = open_study(directory, settings, storage)
    reclaim_dead_candidates(study)
    if starts and not study.trials:
        for start in starts:
            study.enqueue_trial(start["values"], user_attrs={"start": start["point"]})
        record = json.loads((directory / SETTINGS_FILE).read_text())
        record["starts"] = list(starts)
        results.write_atomic(directory / SETTINGS_FILE, json.dumps(record, indent=2).encode())
    counts = candidate_counts(study)
    if _enough(counts, candidates):
        return study
    workers = min(workers, candidates - counts["ran"])
    # One job per worker, each an optimiser of its own on the shared study; one local worker runs in this process.
    jobs = [pool.Job(_optimize, (str(directory), candidates, k)) for k in range(workers)]
    pool.run_pool(jobs, workers, backend=backend, address=address, inline=backend == "local" and workers == 1)
    return open_study(directory)[0]


# The fields of FitSettings a new fit takes from the `fit` command's options (`fit_from_options`).
NEW_FIT_FIELDS = ("constants", "trials", "steps", "prune_at", "seed", "pack")


def fit_from_options(
    directory: str | os.PathLike,
    candidates: int,
    *,
    workers: int = 1,
    backend: str = "local",
    address: str | None = None,
    start_from: str | os.PathLike | None = None,
    starts: int = 3,
    storage: str | None = None,
    **new_fit: Any,
) -> Any:
    """The `fit` command's run: a new fit of the constants given when `directory` holds none (no fit.json), started
    from a screening's nearest points with `start_from`; else the fit there resumed with its own settings (the new
    fit's are then ignored). Either runs until the study holds `candidates` candidates that ran (`run_fit`).

    Args:
        directory: the fit's directory (study.db, fit.json, candidates/).
        candidates: how many candidates that ran the study should hold (`run_fit`).
        workers: processes (local) or Ray tasks, each running candidates.
        backend: "local" or "ray".
        address: the Ray cluster's address (ray only).
        start_from: a screening's directory whose points nearest the paper's row are a new fit's first candidates
            (`screening_starts`).
        starts: how many of those points (with `start_from`).
        storage: a new fit's Optuna storage URL (None: study.db in the directory).
        **new_fit: a new fit's settings, fields of FitSettings (NEW_FIT_FIELDS): constants (the free constants,
            "section.field", `worlds.FREE_CONSTANTS`), trials (robots of the emotional controller per candidate),
            steps (control steps of 50 ms per candidate), prune_at (the step at which a candidate reports and may be
            pruned), seed (of every candidate's robots), pack (candidates a worker runs together in one batch); the
            others at FitSettings' defaults.

    Returns:
        The study.

    Raises:
        ValueError: a new fit without constants (named `--constants`, as the command line's user gives them),
            `starts` below 1 with `start_from`, a bad setting (`FitSettings`, named as its field), and what
            `run_fit` raises.
        FileNotFoundError: `start_from` without a screening's points.csv.
        RuntimeError: the Ray backend without Ray installed.
        TypeError: a new fit's field not in NEW_FIT_FIELDS.
    """
    unknown = sorted(set(new_fit) - set(NEW_FIT_FIELDS))
    if unknown:
        raise TypeError(f"fit_from_options() takes a new fit's {', '.join(NEW_FIT_FIELDS)}, not {', '.join(unknown)}")
    directory = pathlib.Path(directory)
    settings, first = None, []
    if not (directory / SETTINGS_FILE).exists():
        constants = new_fit.pop("constants", None)
        if not constants:
            raise ValueError("--constants: a new fit needs the constants it fits (repeat the option)")
        settings = FitSettings(tuple(constants), **new_fit)
        if start_from is not None:
            if not isinstance(starts, int) or starts < 1:
                raise ValueError(f"starts={starts!r}: expected an integer >= 1")
            first = screening_starts(start_from, settings.constants, starts)
    return run_fit(
        directory,
        candidates,
        settings,
        workers=workers,
        backend=backend,
        address=address,
        starts=first,
        storage=storage,
    )


def _runner() -> dict[str, Any]:
    """This process, as a candidate's runner: its host and process id."""
    return {"host": socket.gethostname(), "pid": os.getpid()}


def _alive(pid: int) -> bool:
    """Whether process `pid` runs: it exists and, where /proc says so (Linux), is not a zombie."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # a process of another user holds the id: alive
        return True
    # A zombie has exited but is not reaped yet: a killed fit's worker, whose parent is gone, stays one until init
    # reaps it, which some inits (a container's) do late or never; os.kill finds it all the same.
    try:
        # "pid (command) state ...": the command may hold spaces and parentheses, so split after the last ")".
        return pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):  # no /proc (not Linux), or the process has just gone: os.kill's answer
        return True


def reclaim_dead_candidates(study: Any) -> list[int]:
    """Candidates left RUNNING by a process of this host that is gone (a fit killed mid-candidate), each marked
    failed and retried with its values by the heartbeat's own callback, as Optuna does for a stale one (its
    checkpoint resumes it). Without this a fit resumed within the heartbeat's grace counts a dead candidate as
    running and can end one short, never running it. A candidate of another host, or a live process, is left to
    the heartbeat.

    Returns:
        The numbers of the candidates reclaimed.
    """
    import optuna

    states = optuna.trial.TrialState
    here = socket.gethostname()
    reclaimed = []
    storage = study._storage  # as optuna.storages.fail_stale_trials does: the study's storage fails a trial
    retry = storage.get_heartbeat_stale_trial_callback()
    for trial in study.get_trials(deepcopy=False, states=(states.RUNNING,)):
        runner = trial.user_attrs.get("runner")
        if not runner or runner.get("host") != here or _alive(int(runner["pid"])):
            continue
        try:
            failed = storage.set_trial_state_values(trial._trial_id, state=states.FAIL)
        except optuna.exceptions.UpdateFinishedTrialError:  # another process got there first
            continue
        if failed:
            reclaimed.append(trial.number)
            if retry is not None:  # the heartbeat's own retry (at most its max_retry times)
                retry(study, storage.get_trial(trial._trial_id))
    return reclaimed


def candidate_counts(study: Any) -> dict[str, int]:
    """The study's candidates: "ran" (complete, or pruned by the median rule after running), "rejected" (ended by
    the food budget before their run), "running"."""
    import optuna

    states = optuna.trial.TrialState
    counts = {"ran": 0, "rejected": 0, "running": 0}
    for trial in study.get_trials(deepcopy=False, states=(states.COMPLETE, states.PRUNED, states.RUNNING)):
        if trial.state == states.RUNNING:
            counts["running"] += 1
        else:
            counts["rejected" if "rejected" in trial.user_attrs else "ran"] += 1
    return counts


def _enough(counts: dict[str, int], candidates: int) -> bool:
    """Whether a fit that wants `candidates` candidates run has them, counting those running, or has met
    `REJECTED_PER_CANDIDATE` × as many rejected (a food budget its sampler does not leave)."""
    return counts["ran"] + counts["running"] >= candidates or counts["rejected"] >= REJECTED_PER_CANDIDATE * candidates


def _optimize(directory: str, candidates: int, worker: int) -> None:
    """One worker (a process of its own, or a Ray task): candidates on the shared study, until it holds
    `candidates` that ran (`_enough`)."""
    import optuna

    os.environ.setdefault("MUJOCO_GL", "disable")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study, settings = open_study(directory, worker=worker)

    def stop_when_enough(study: Any, _trial: Any) -> None:
        if _enough(candidate_counts(study), candidates):
            study.stop()

    if settings.pack > 1:
        _optimize_packs(study, settings, pathlib.Path(directory), candidates)
    elif not _enough(candidate_counts(study), candidates):
        study.optimize(lambda trial: objective(trial, settings, pathlib.Path(directory)), callbacks=[stop_when_enough])


def best_fits(study: Any, count: int = 5) -> pd.DataFrame:
    """The best feasible candidates, best first: their constants, five statistics, distance and food margins."""
    import optuna

    rows = []
    for trial in study.get_trials(states=(optuna.trial.TrialState.COMPLETE,)):
        margins = trial.user_attrs.get("budget", {})
        feasible = margins.get("one_lamp_short", -1) > 0 and margins.get("three_lamps_over", -1) > 0
        rows.append(
            {
                "candidate": trial.number,
                "distance": trial.value,
                "feasible": feasible,
                **trial.params,
                **{f"ours:{k}": v for k, v in trial.user_attrs.get("statistics", {}).items()},
                "one_lamp_short": margins.get("one_lamp_short", np.nan),
                "three_lamps_over": margins.get("three_lamps_over", np.nan),
                "oracle_energy": margins.get("oracle_energy", np.nan),
                "random_energy": margins.get("random_energy", np.nan),
                "oracle_deaths_per_100k": margins.get("oracle_deaths_per_100k", np.nan),
                "random_deaths_per_100k": margins.get("random_deaths_per_100k", np.nan),
            }
        )
    table = pd.DataFrame(rows)
    if not len(table):
        return table
    return table[table.feasible].sort_values("distance").head(count).reset_index(drop=True)


def fitted_world(directory: str | os.PathLike, candidate: int | None = None) -> dict[str, Any]:
    """The world a fit found, as an entry of `worlds.WORLDS` ("section.field" → value): the fit's base and the best
    feasible candidate's constants (or the numbered `candidate`'s), to be written into worlds.py by hand, with the
    fit's directory and candidate named beside it.

    Raises:
        ValueError: no feasible candidate finished (or no candidate of that number).
    """
    study, _ = open_study(directory)
    best = best_fits(study, count=len(study.trials))
    if candidate is not None:
        best = best[best.candidate == candidate]
    if not len(best):
        raise ValueError(f"{directory}: no feasible finished candidate{'' if candidate is None else f' {candidate}'}")
    trial = study.trials[int(best.candidate.iloc[0])]
    return dict(candidate_overrides(dict(trial.params)))


def predictions_sweep_text(directory: str | os.PathLike, count: int = 3) -> str:
    """The sweep file of the best fits' predictions: the paper's five controllers and the two random choosers
    (`PREDICTED_CONTROLLERS`) in each of the `count` best feasible candidates' worlds (settings `candidate-NNNN`) and in
    the fit's base alone (the sweep's baseline: today's world), at the fit's scale (trials × steps, the default
    learner) on the next seed, robots the fit never ran.

    The emotional row is then measured again on new robots (a best fit is partly chosen for its robots' luck), and
    the four rows the fit did not see are each fit's predictions: do fits that score alike predict alike?

    Raises:
        ValueError: `count` below 1, or no feasible finished candidate.
    """
    if not isinstance(count, int) or count < 1:
        raise ValueError(f"count={count!r}: expected an integer >= 1 (how many of the best fits predict)")
    study, settings = open_study(directory)
    best = best_fits(study, count)
    if not len(best):
        raise ValueError(f"{directory}: no feasible finished candidate to predict from: run the fit first")
    # Each candidate's values as Optuna chose them (integers stay integers).
    candidates = [
        (f"candidate-{int(n):04d}", {key: study.trials[int(n)].params[key] for key in settings.constants})
        for n in best.candidate
    ]
    comment = (
        "The best fits' predictions (khepera_emo/runs/fit.py, predictions_sweep_text): the paper's five controllers "
        "and the two random choosers in each fit's world, at the fit's scale on robots it never ran "
        f"(seed {settings.seed + 1})."
    )
    return explicit_sweep_text(
        comment,
        PREDICTED_CONTROLLERS,
        settings.trials,
        settings.steps,
        settings.seed + 1,
        settings.learner,
        FIT_BASE,
        candidates,
    )


def write_predictions_sweep(directory: str | os.PathLike, count: int = 3) -> pathlib.Path:
    """Writes `predictions_sweep_text` to the fit's directory (PREDICTIONS_FILE); returns its path."""
    path = pathlib.Path(directory) / PREDICTIONS_FILE
    results.write_atomic(path, predictions_sweep_text(directory, count).encode())
    return path


def prepare_predictions(directory: str | os.PathLike, predictions: int) -> str:
    """The `fit --predictions` step: writes the sweep of the `predictions` best fits' predictions into the fit's
    directory (`write_predictions_sweep`) and says what to run next.

    Args:
        directory: the fit's directory.
        predictions: how many of the best feasible fits predict.

    Returns:
        The lines to print: the file written, the command that runs its sweep, the one that reports it.

    Raises:
        ValueError: `predictions` below 1, or no feasible finished candidate.
        FileNotFoundError: no fit in `directory`.
    """
    if not isinstance(predictions, int) or predictions < 1:
        raise ValueError(f"predictions={predictions!r}: expected an integer >= 1 (how many of the best fits predict)")
    directory = pathlib.Path(directory)
    path = write_predictions_sweep(directory, predictions)
    return "\n".join(
        [
            f"written: {path}; run it, then report it with:",
            f"  khepera-emo sweep {path} --out {directory / PREDICTIONS_DIR} --workers 2",
            f"  khepera-emo fit --out {directory} --report",
        ]
    )
