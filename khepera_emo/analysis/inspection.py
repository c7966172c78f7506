"""What a robot learned, and why (the learning issue, part 1): `khepera-emo inspect RUN`.

It runs robots for a while — a run directory's trained networks (learning on, as in the run), the scripted oracle
of SPEC §2, the ε-oracle (the oracle with a share ε of its choices uniform), or the `random` coordinator — and
measures, at every trigger, the situation the robot was in, what it chose, how far apart its networks' Q-values
were and why it was triggered. The situations come from privileged world state (`scripted.situations`: a window it
can smell, hungry with a lamp in sight, hungry in the dark, fed): they are for analysis only, and the learner never
sees them. From these it writes:

- per situation: triggers, triggers per 1,000 steps by cause, P(select) of each behaviour, the mean Q of each and
  their spread (max − min), the mean run length, the oracle's pick and how often the robot chose it;
- Monte Carlo returns by (situation, behaviour) under the robot's own policy, with the oracle's pick beside: the
  return per trigger as the paper's learner sees it (G = Σ_k γ^k R_{n+1+k}, R at the trigger steps) and per step as
  the SMDP learner does (G = (1 − γ_s) Σ_t γ_s^t R_t over the steps after the trigger), each cut at a death (the
  learner never learns the transition into a death) and left out within a horizon of the run's end;
- the mean trace of the 60 steps after a window opens: pain, triggers, the dominant emotion, R, the energy gained;
- the networks' Q over a grid of hunger × warmth with smell off and on (the other feelings at their median at the
  triggers), as a heat map.

Outputs in the directory given: `inspect.md`, `inspect.csv` (the situation table), `returns.csv`, `window.csv`,
`deaths.csv` (each death: the behaviour running and how long since its selection), `q_grid.npz`, and the figures
`inspect_window.png`, `inspect_q.png`.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pandas as pd

from khepera_emo import scripted
from khepera_emo.arena.world import BatchedWorld
from khepera_emo.behaviours import BEHAVIOURS
from khepera_emo.config import DOMINANT_NAMES, FEELING_NAMES
from khepera_emo.controller import Coordinator
from khepera_emo.run_setup import Setup
from khepera_emo.runs import results
from khepera_emo.runs.overrides import recorded_setup
from khepera_emo.runs.trial import control_step
from khepera_emo.triggering import TriggerCause

__all__ = [
    "Inspection",
    "InspectionPlan",
    "inspect_run",
    "prepare_inspection",
    "run_inspection",
    "write_inspection",
    "COORDINATORS",
]

COORDINATORS = ("oracle", "random", "eps-oracle")  # scripted coordinators `inspect` runs instead of a run directory
WINDOW_TRACE = 60  # steps traced after a window opens
GRID = 21  # points per axis of the Q heat map
# The returns of triggers this near the end of a robot's run are left out (what is cut off weighs at most γ^tail):
_TAIL = 50  # triggers, for the per-trigger return: 0.9^50 ≈ 0.005
_STEP_TAIL = 2_000  # steps, for the per-step return: 0.998^2000 ≈ 0.018


@dataclasses.dataclass
class Inspection:
    """What `inspect_run` measured.

    Attributes:
        source: what ran ("oracle", "random", "eps-oracle(0.25)", or a run directory and its controller).
        robots, steps: robots run, and control steps each.
        triggers: one row per trigger: robot, step, situation, behaviour, oracle's pick, cause, the dominant emotion
            before and at it (−1: none) and the highest intensity, Q of each behaviour (NaN for scripted choices),
            the energy, the run length until the next trigger, and the two returns.
        window: (WINDOW_TRACE, columns) the mean trace after a window opens (see `window_trace_columns`).
        windows: windows traced.
        deaths: deaths, all robots.
        death_runs: one row per death: robot, step, the behaviour that was running and the steps since it was
            selected (a death at the end of one long run is a death between triggers).
        energy: mean E over every step and robot.
        starving: the share of every step and robot spent at E = 0 (under the `stay` battery a death is a fall to
            0 and the robot goes on there, so this, not the deaths, says how long it starved).
        q_grid: {"hunger", "warmth": (GRID,), "q": (2 smell, GRID warmth, GRID hunger, 3)} mean Q over the
            robots' networks, or None for a scripted coordinator.
        discount, step_discount: the γ per trigger and γ_s per step of the returns.
        ith_s: the dominant emotion's selection threshold (Table 1), for the flicker count.
        emotion_sources: where the emotion statistic (mean R_e, Eq. 13) comes from: one row per dominant emotion
            (neutral last): its share of the steps, its mean intensity there, and its contribution to the mean,
            share × valence × intensity; the contributions add up to the statistic.
        checkpoint_steps: for an unfinished run, the steps of the batches' checkpoints its networks came from (as
            the checkpoints' own data give them, in order); empty for a finished run's or a scripted coordinator.
        planned_steps: the steps each robot of that run is to run (0 where `checkpoint_steps` is empty).
        finished_trials: of those networks, the trials' that came from finished batches instead (0 where
            `checkpoint_steps` is empty).
    """

    source: str
    robots: int
    steps: int
    triggers: pd.DataFrame
    window: pd.DataFrame
    windows: int
    deaths: int
    death_runs: pd.DataFrame
    energy: float
    starving: float
    q_grid: dict[str, np.ndarray] | None
    discount: float
    step_discount: float
    ith_s: float
    emotion_sources: pd.DataFrame | None = None
    checkpoint_steps: tuple[int, ...] = ()
    planned_steps: int = 0
    finished_trials: int = 0

    @property
    def named_triggers(self) -> pd.DataFrame:
        """`triggers` with names where it holds codes: situation (`scripted.SITUATIONS`), behaviour and the
        oracle's pick (`BEHAVIOURS`), cause (`TriggerCause`), the dominant emotion before and at the trigger
        (`DOMINANT_NAMES`, "neutral" for none)."""
        table = self.triggers.copy()
        if not len(table):
            return table
        names = {
            "situation": scripted.SITUATIONS,
            "behaviour": BEHAVIOURS,
            "oracle": BEHAVIOURS,
            "cause": tuple(cause.name.lower() for cause in sorted(TriggerCause)),
            "dominant": DOMINANT_NAMES,
            "previous_dominant": DOMINANT_NAMES,
        }
        for column, labels in names.items():
            table[column] = [labels[code] for code in table[column].to_numpy()]  # −1 (none) is the last: neutral
        return table

    @property
    def networks_from(self) -> str:
        """Where an unfinished run's networks came from, as a sentence; empty when not from checkpoints."""
        if not self.checkpoint_steps:
            return ""
        steps = [f"{step:,}" for step in self.checkpoint_steps]
        at = f"step {steps[0]}" if len(steps) == 1 else f"steps {', '.join(steps[:-1])} and {steps[-1]}"
        rest = f"; {self.finished_trials} trials' from finished batches" if self.finished_trials else ""
        return f"Networks from the checkpoints at {at} of {self.planned_steps:,} (unfinished run{rest})."


def _load_run(run: pathlib.Path, controller: str) -> tuple[Setup, dict[str, np.ndarray], np.ndarray, int]:
    """The run's setup (its manifest's, never today's defaults) and its controller's networks, one row per trial:
    the final ones from networks.npz, or, in a run not yet finished, those of its finished batches' parts (the same
    layout) and of its other batches' latest checkpoints (the networks as they were there).

    Also returns, per trial, the step its networks were at when they came from a checkpoint (the restored batch's
    step, from the checkpoint's data; −1 for a finished batch's), and the steps the run plans per robot (0 when no
    checkpoint was read).
    """
    manifest_path = run / "manifest.json"
    finished = (run / "networks.npz").is_file()
    sources = [run / "networks.npz"] if finished else sorted((run / "parts").glob("*.npz"))
    saved = (
        []
        if finished
        else [c for c in sorted((run / "checkpoints").glob("*.npz")) if c.stem not in {p.stem for p in sources}]
    )
    if not manifest_path.is_file() or not (sources or saved):
        raise ValueError(
            f"{str(run)!r}: expected a run directory with manifest.json and networks.npz (or finished batches' parts, "
            "or checkpoints)"
        )
    manifest = json.loads(manifest_path.read_text())
    setup = recorded_setup(manifest)
    tables = []
    planned = 0
    for path in sources:
        with np.load(path, allow_pickle=False) as networks:
            table = {key: networks[key] for key in ("hidden", "output", "controller", "trial")}
        tables.append({**table, "step": np.full(len(table["trial"]), -1)})  # -1: a finished batch's
    if saved:
        from khepera_emo.runs.experiment import load_batch  # here: only an unfinished run needs the runner

        for path in saved:
            batch = load_batch(run, manifest, int(path.stem))
            weights = batch.coordinator.networks.get_weights()
            step = np.full(len(batch.trials), batch.step)  # where the checkpoint left the batch
            tables.append(
                {**weights, "controller": np.array(batch.controllers), "trial": np.array(batch.trials), "step": step}
            )
            planned = batch.steps
    joined = {key: np.concatenate([t[key] for t in tables]) for key in tables[0]}
    rows = np.flatnonzero(joined["controller"] == controller)
    if not len(rows):
        found = sorted(set(joined["controller"].tolist()))
        raise ValueError(f"controller={controller!r}: {str(run)!r} holds networks of {found}")
    order = rows[np.argsort(joined["trial"][rows])]
    return (
        setup,
        {"hidden": joined["hidden"][order], "output": joined["output"][order]},
        joined["step"][order],
        planned,
    )


def check_sources_options(source: str | pathlib.Path, overrides: bool, learner: bool, world: bool) -> bool:
    """Whether `source` is a scripted coordinator (one of COORDINATORS) rather than a run directory; raises a
    ValueError when a run directory comes with options only a scripted coordinator takes (a run's own configs,
    learner and world are always used for it).

    Args:
        source: a run directory or a scripted coordinator's name.
        overrides, learner, world: whether config overrides, a learner, a world were given.
    """
    scripted = isinstance(source, str) and source in COORDINATORS
    given = [name for name, on in (("set", overrides), ("learner", learner), ("world", world)) if on]
    if given and not scripted:
        raise ValueError(
            f"{', '.join(given)}: a run directory's own configs, learner and world are used; these are for a "
            f"scripted coordinator ({' | '.join(COORDINATORS)})"
        )
    return scripted


@dataclasses.dataclass(frozen=True)
class InspectionPlan:
    """An inspection's source, robots and configs, checked, and the directory it writes (`prepare_inspection`).

    Attributes:
        source: a scripted coordinator's name (one of COORDINATORS), or a run directory's path.
        name: the coordinator's name, or the run directory's own (resolved): NAME of runs/inspect-NAME.
        out: the directory to write; empty or absent (what was there is gone, with force).
        robots: robots run side by side.
        steps: control steps (of 50 ms) each.
        seed: the seed of every robot's streams.
        setup: a scripted coordinator's setup (`run_setup.Setup.resolve`); a run directory's own is always used
            for it.
    """

    source: str | pathlib.Path
    name: str
    out: pathlib.Path
    robots: int
    steps: int
    seed: int
    setup: Setup


def prepare_inspection(
    source: str | pathlib.Path,
    out: str | pathlib.Path | None = None,
    *,
    robots: int = 20,
    steps: int = 30_000,
    seed: int = 77,
    overrides: Sequence[str] | None = None,
    learner: str | None = None,
    world: str | None = None,
    force: bool = False,
) -> InspectionPlan:
    """The `inspect` command's checks and choices, before any robot runs: the counts, which options the source takes
    (`check_sources_options`), the learner and world, the directory written (never the source: a run directory is
    committed work) and a scripted coordinator's configs.

    Args:
        source: a run directory, or a scripted coordinator's name (COORDINATORS).
        out: the directory to write (default: runs/inspect-NAME, NAME the coordinator's or the run directory's).
        robots: robots run side by side (at least 1).
        steps: control steps (of 50 ms) each (at least 1).
        seed: the seed of every robot's streams (at least 0).
        overrides: a scripted coordinator's "section.field=value" texts (`overrides.parse_override`).
        learner: a scripted coordinator's learner (`config.LEARNERS`; default the default learner).
        world: a scripted coordinator's named world (`worlds.WORLDS`; default the default world).
        force: replace what `out` holds.

    Returns:
        The plan, for `run_inspection`.

    Raises:
        ValueError: a bad count (named as the command line's options), a run directory given overrides, a learner
            or a world (`check_sources_options`: `set, learner: …`), an unknown learner or world, an override that
            does not parse.
        FileExistsError: `out` holds something and `force` is False.
    """
    from khepera_emo.config import DEFAULT_LEARNER, check_learner
    from khepera_emo.runs.overrides import parse_override
    from khepera_emo.worlds import DEFAULT_WORLD, check_world

    if robots < 1 or steps < 1 or seed < 0:
        raise ValueError(
            f"--robots={robots} --steps={steps} --seed={seed}: expected robots and steps >= 1, a seed >= 0"
        )
    scripted_source = check_sources_options(source, bool(overrides), learner is not None, world is not None)
    world = check_world(world or DEFAULT_WORLD)
    learner = check_learner(learner or DEFAULT_LEARNER)
    name = str(source) if scripted_source else pathlib.Path(source).resolve().name
    directory = pathlib.Path(out) if out is not None else pathlib.Path("runs") / f"inspect-{name}"
    if directory.exists():  # refused, or with force cleared, before the robots run
        results.fresh_out(directory, force, resumable=False)
    setup = Setup.resolve(tuple(parse_override(text) for text in overrides or ()), learner, world)
    return InspectionPlan(
        source if scripted_source else pathlib.Path(source), name, directory, robots, steps, seed, setup
    )


def run_inspection(
    plan: InspectionPlan,
    *,
    controller: str = "emotional",
    epsilon: float = 0.25,
    learn: bool = True,
    command: str = "",
    progress: Callable[[int], None] | None = None,
) -> pathlib.Path:
    """Runs a prepared inspection (`inspect_run`) and writes it into its directory (`write_inspection`).

    Args:
        plan: `prepare_inspection`'s.
        controller, epsilon, learn, progress: as `inspect_run`.
        command: the command line, for inspect.md.

    Returns:
        The directory written.

    Raises:
        ValueError: as `inspect_run` (a bad epsilon, a run directory without that controller).
    """
    result = inspect_run(
        plan.source,
        robots=plan.robots,
        steps=plan.steps,
        seed=plan.seed,
        controller=controller,
        epsilon=epsilon,
        learn=learn,
        setup=plan.setup,
        progress=progress,
    )
    return write_inspection(result, plan.out, command)


def inspect_run(
    source: str | pathlib.Path,
    robots: int = 20,
    steps: int = 30_000,
    seed: int = 77,
    controller: str = "emotional",
    epsilon: float = 0.25,
    learn: bool = True,
    setup: Setup | None = None,
    progress: Callable[[int], None] | None = None,
) -> Inspection:
    """Runs robots and measures every trigger (see the module docstring).

    Args:
        source: a run directory (its `controller`'s trained networks; robot i starts from trial i mod trials), or
            one of COORDINATORS: "oracle" (SPEC §2's privileged coordinator at the emotional controller's
            triggers), "random" (uniform choices there) or "eps-oracle" (the oracle, with each choice uniform with
            probability `epsilon`).
        robots: robots run side by side.
        steps: control steps each.
        seed: the seed of every robot's streams (and of the ε-oracle's coin).
        controller: whose networks a run directory gives.
        epsilon: the ε-oracle's share of uniform choices, in [0, 1].
        learn: a run directory's networks go on learning (as in the run); False freezes them.
        setup: the configs of a scripted coordinator's run (`run_setup.Setup`; default each config's defaults); a
            run directory's own are always used for it.
        progress: called with the steps done since its last call, every 1,000 steps (a progress bar's update).

    Returns:
        The Inspection.

    Raises:
        ValueError: an unknown source, a bad count, or a run directory without that controller.
    """
    if robots < 1 or steps < 1:
        raise ValueError(f"robots={robots}, steps={steps}: expected at least 1 of each")
    if not 0 <= epsilon <= 1:
        raise ValueError(f"epsilon={epsilon!r}: expected a share in [0, 1]")
    name = str(source)
    scripted_source = name in COORDINATORS
    weights = None
    checkpoint_steps, planned_steps, finished_trials = (), 0, 0
    if scripted_source:
        setup = setup or Setup()
        label = f"eps-oracle({epsilon:g})" if name == "eps-oracle" else name
        controllers = ["random"] * robots
    else:
        run = pathlib.Path(source)
        if not run.is_dir():
            raise ValueError(f"source={name!r}: expected a run directory or one of {', '.join(COORDINATORS)}")
        setup, trained, trial_steps, planned_steps = _load_run(run, controller)
        checkpoint_steps = tuple(int(step) for step in np.unique(trial_steps[trial_steps >= 0]))
        finished_trials = int(np.count_nonzero(trial_steps < 0)) if checkpoint_steps else 0
        planned_steps = planned_steps if checkpoint_steps else 0
        picks = np.arange(robots) % len(trained["output"])
        weights = {key: value[picks] for key, value in trained.items()}
        label = f"{run} ({controller}, {len(trained['output'])} trials)"
        controllers = [controller if learn else "random"] * robots  # "random": the same networks, never learning
    world = BatchedWorld(robots, seed=seed, config=setup.world)
    coordinator = Coordinator(controllers, seed=seed, setup=setup)
    if weights is not None:
        coordinator.networks.set_weights(weights)
    coin = np.random.default_rng([seed, 0xE5])  # the ε-oracle's, apart from every robot's own streams
    oracle = scripted.Oracle()
    rows: list[dict[str, Any]] = []
    n_steps, n_triggers = robots * steps, 0
    rewards = np.zeros((steps, robots))
    died = np.zeros((steps, robots), dtype=bool)
    traces = _WindowTraces(robots)
    selected_at = np.zeros(robots, dtype=int)
    previous_dominant = np.full(robots, -1)
    death_rows: list[dict[str, int]] = []
    energy_sum = 0.0
    starving_steps = 0
    sources = np.zeros((len(DOMINANT_NAMES), 2))  # per dominant emotion (−1, neutral, last): steps, Σ R_e
    observation = world.reset()
    reported = 0  # steps passed to `progress` so far
    for step in range(steps):
        last = observation
        choose = None
        if scripted_source and name != "random":

            def choose(triggered, chosen, last=last):
                picks = oracle.choose(last, triggered)
                if name == "eps-oracle":
                    picks = np.where(coin.random(len(triggered)) < epsilon, chosen, picks)
                return picks

        observation, decision, _ = control_step(coordinator, world, observation, choose)
        triggered = np.flatnonzero(decision.triggered)
        selected_at[triggered] = step
        if len(triggered):
            n_triggers += len(triggered)
            q = (
                coordinator.networks.values(coordinator.last_states[triggered], triggered)
                if weights is not None
                else np.full((len(triggered), len(BEHAVIOURS)), np.nan)
            )
            situation = scripted.situations(last, triggered)
            for k, r in enumerate(triggered.tolist()):
                rows.append(
                    {
                        "robot": r,
                        "step": step,
                        "situation": int(situation[k]),
                        "behaviour": int(decision.behaviour[r]),
                        "oracle": int(scripted.ORACLE_PICKS[situation[k]]),
                        "cause": int(decision.cause[r]),
                        "dominant": int(decision.dominant[r]),
                        "previous_dominant": int(previous_dominant[r]),
                        "intensity": float(decision.intensities[r].max()),
                        "energy": float(last.energy[r]),
                        **{f"q_{b}": float(q[k, j]) for j, b in enumerate(BEHAVIOURS)},
                    }
                )
        rewards[step] = decision.reward
        previous_dominant = decision.dominant.copy()
        opened = observation.opened.any(axis=1)
        traces.record(step, opened, observation, decision)
        energy_sum += float(observation.energy.sum())
        np.add.at(sources, (decision.dominant, 0), 1.0)  # index −1 is the last row, neutral
        np.add.at(sources, (decision.dominant, 1), decision.emotion_reward)
        starving_steps += int(np.count_nonzero(observation.energy <= 0.0))
        dead = observation.dead.copy()
        died[step] = dead
        for r in np.flatnonzero(dead).tolist():
            behaviour = BEHAVIOURS[int(decision.behaviour[r])]
            death_rows.append({"robot": r, "step": step, "behaviour": behaviour, "run": step - selected_at[r] + 1})
        if dead.any() and world.config.empty_battery == "recharge":
            observation = world.respawn(dead)
            coordinator.restart(dead, death=True)
        if progress is not None and ((step + 1) % 1000 == 0 or step + 1 == steps):
            progress(step + 1 - reported)
            reported = step + 1
    discount, step_discount = setup.controller.discount, setup.controller.step_discount
    table = pd.DataFrame(rows)
    if len(table):
        table = _with_returns(table, rewards, died, discount, step_discount)
    q_grid = _q_grid(coordinator, table) if weights is not None and len(table) else None
    return Inspection(
        source=label,
        robots=robots,
        steps=steps,
        triggers=table,
        window=traces.mean(),
        windows=traces.count,
        deaths=int(died.sum()),
        death_runs=pd.DataFrame(death_rows, columns=["robot", "step", "behaviour", "run"]),
        energy=energy_sum / n_steps,
        starving=starving_steps / n_steps,
        q_grid=q_grid,
        discount=discount,
        step_discount=step_discount,
        ith_s=setup.emotion.ith_s,
        emotion_sources=_emotion_sources(sources, n_steps),
        checkpoint_steps=checkpoint_steps,
        planned_steps=planned_steps,
        finished_trials=finished_trials,
    )


def _emotion_sources(sources: np.ndarray, n_steps: int) -> pd.DataFrame:
    """`Inspection.emotion_sources` from the steps and the summed R_e per dominant emotion."""
    steps, total = sources[:, 0], sources[:, 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        signed = np.where(steps > 0, total / steps, np.nan)  # valence × the mean intensity while dominant
    return pd.DataFrame(
        {
            "dominant": list(DOMINANT_NAMES),
            "share": steps / n_steps,
            "intensity": np.abs(signed),
            "contribution": total / n_steps,
        }
    )


class _WindowTraces:
    """Sums of the steps after each window opening (pain, triggers, dominant emotion, R, gain), for the mean trace."""

    def __init__(self, robots: int):
        self.since = np.full(robots, -1)  # steps since the robot's last window opened; −1 when not tracing
        self.columns = ["pain", "triggered", "reward", "gained"] + [f"dominant_{n}" for n in DOMINANT_NAMES]
        self.sums = np.zeros((WINDOW_TRACE, len(self.columns)))
        self.counts = np.zeros(WINDOW_TRACE)
        self.count = 0

    def record(self, step: int, opened: np.ndarray, observation, decision) -> None:
        del step  # Unused.
        self.since[opened] = 0
        self.count += int(opened.sum())
        tracing = np.flatnonzero(self.since >= 0)
        for r in tracing.tolist():
            t = self.since[r]
            values = [
                observation.sensations[r, 1],
                float(decision.triggered[r]),
                decision.reward[r],
                observation.gained[r],
            ]
            dominant = np.zeros(len(DOMINANT_NAMES))
            dominant[int(decision.dominant[r])] = 1.0  # −1 (none) is the last, "neutral"
            self.sums[t] += np.concatenate([values, dominant])
            self.counts[t] += 1
        self.since[tracing] += 1
        self.since[self.since >= WINDOW_TRACE] = -1

    def mean(self) -> pd.DataFrame:
        with np.errstate(invalid="ignore", divide="ignore"):
            frame = pd.DataFrame(self.sums / self.counts[:, None], columns=self.columns)
        frame.insert(0, "step", np.arange(1, WINDOW_TRACE + 1))
        return frame


def _with_returns(
    table: pd.DataFrame, rewards: np.ndarray, died: np.ndarray, discount: float, step_discount: float
) -> pd.DataFrame:
    """Adds each trigger's run length and its two Monte Carlo returns (see the module docstring)."""
    table = table.sort_values(["robot", "step"], kind="stable").reset_index(drop=True)
    steps = len(rewards)
    run_length = np.full(len(table), np.nan)
    per_trigger = np.full(len(table), np.nan)
    per_step = np.full(len(table), np.nan)
    for robot, group in table.groupby("robot").groups.items():
        index = np.asarray(group)
        at = table.loc[index, "step"].to_numpy()
        deaths = np.flatnonzero(died[:, robot])
        segment = np.searchsorted(deaths, at)  # triggers between the same two deaths share a segment
        run_length[index[:-1]] = np.diff(at)
        # Per trigger: G_n = R_{n+1} + γ G_{n+1} within a segment; the last trigger of a segment has no successor.
        # A death between two triggers cuts the chain: the learner never learns the transition into a death.
        g = np.nan  # the return of trigger k + 1
        for k in range(len(at) - 2, -1, -1):
            if segment[k + 1] != segment[k]:
                g = np.nan
                continue
            g = rewards[at[k + 1], robot] + discount * (0.0 if np.isnan(g) else g)
            if k < len(at) - _TAIL:
                per_trigger[index[k]] = g
        # Per step: (1 − γ_s) Σ_{t > step} γ_s^(t − step − 1) R_t up to the next death, by a backward recursion.
        g_step = np.zeros(steps + 1)
        for t in range(steps - 1, -1, -1):
            g_step[t] = rewards[t, robot] + step_discount * (0.0 if died[t, robot] else g_step[t + 1])
        usable = at + 1 < steps - _STEP_TAIL
        per_step[index[usable]] = (1 - step_discount) * g_step[at[usable] + 1]
    return table.assign(run_length=run_length, return_trigger=per_trigger, return_step=per_step)


def _q_grid(coordinator: Coordinator, table: pd.DataFrame) -> dict[str, np.ndarray]:
    """Mean Q of each behaviour over the robots' networks on a grid of hunger × warmth, smell off and on, the other
    feelings at their medians at the triggers (the states the networks were asked about)."""
    median = np.median(coordinator.last_states, axis=0)
    hunger = np.linspace(0, 1, GRID)
    warmth = np.linspace(0, 1, GRID)
    n = coordinator.n_robots
    q = np.zeros((2, GRID, GRID, len(BEHAVIOURS)))
    for smell in (0, 1):
        states = np.tile(median, (GRID, GRID, 1))
        states[..., FEELING_NAMES.index("hunger")] = hunger[None, :]
        states[..., FEELING_NAMES.index("warmth")] = warmth[:, None]
        states[..., FEELING_NAMES.index("smell")] = float(smell)
        flat = states.reshape(-1, len(FEELING_NAMES))
        for r in range(n):
            q[smell] += coordinator.networks.values(flat, np.full(len(flat), r)).reshape(GRID, GRID, -1)
    return {"hunger": hunger, "warmth": warmth, "q": q / n, "median_state": median}


# --- the tables ------------------------------------------------------------------------------------------------


def situation_table(inspection: Inspection) -> pd.DataFrame:
    """One row per situation: triggers, per 1,000 steps by cause, P(select), Q, run length, the oracle's pick."""
    table = inspection.triggers
    total_steps = inspection.robots * inspection.steps
    out = []
    for code, name in enumerate(scripted.SITUATIONS):
        rows = table[table.situation == code] if len(table) else table
        row: dict[str, Any] = {"situation": name, "triggers": len(rows)}
        row["per_1000_steps"] = 1000 * len(rows) / total_steps
        for cause in TriggerCause:
            if cause is not TriggerCause.NONE:
                row[f"per_1000_{cause.name.lower()}"] = 1000 * int((rows.cause == cause).sum()) / total_steps
        for j, b in enumerate(BEHAVIOURS):
            row[f"p_{b}"] = float((rows.behaviour == j).mean()) if len(rows) else np.nan
        q = rows[[f"q_{b}" for b in BEHAVIOURS]].to_numpy() if len(rows) else np.zeros((0, 3))
        for j, b in enumerate(BEHAVIOURS):
            row[f"q_{b}"] = float(np.mean(q[:, j])) if len(q) else np.nan
        row["q_spread"] = float(np.mean(q.max(axis=1) - q.min(axis=1))) if len(q) else np.nan
        row["run_length"] = float(rows.run_length.mean()) if len(rows) else np.nan
        row["oracle_pick"] = BEHAVIOURS[scripted.ORACLE_PICKS[code]]
        row["agrees_with_oracle"] = float((rows.behaviour == rows.oracle).mean()) if len(rows) else np.nan
        out.append(row)
    return pd.DataFrame(out)


def return_table(inspection: Inspection) -> pd.DataFrame:
    """Monte Carlo returns by (situation, behaviour): count and mean of both returns, the oracle's pick flagged."""
    table = inspection.triggers
    out = []
    for code, name in enumerate(scripted.SITUATIONS):
        for j, b in enumerate(BEHAVIOURS):
            rows = table[(table.situation == code) & (table.behaviour == j)] if len(table) else table
            out.append(
                {
                    "situation": name,
                    "behaviour": b,
                    "oracle_pick": bool(scripted.ORACLE_PICKS[code] == j),
                    "n": len(rows),
                    "return_trigger": float(rows.return_trigger.mean()) if len(rows) else np.nan,
                    "return_step": float(rows.return_step.mean()) if len(rows) else np.nan,
                }
            )
    return pd.DataFrame(out)


def write_inspection(inspection: Inspection, out: str | pathlib.Path, command: str = "") -> pathlib.Path:
    """Writes inspect.md, inspect.csv, returns.csv, window.csv, q_grid.npz and the figures into `out`."""
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    situations, returns = situation_table(inspection), return_table(inspection)
    frames = {"inspect.csv": situations, "returns.csv": returns, "window.csv": inspection.window}
    frames["deaths.csv"] = inspection.death_runs
    if inspection.emotion_sources is not None:
        frames["emotion_sources.csv"] = inspection.emotion_sources
    for name, frame in frames.items():
        results.write_atomic(out / name, frame.to_csv(index=False, float_format="%.6g").encode())
    if inspection.q_grid is not None:
        np.savez(out / "q_grid.npz", **inspection.q_grid)
    _figures(inspection, out)
    results.write_atomic(out / "inspect.md", markdown(inspection, situations, returns, command).encode())
    return out


def _sources_lines(inspection: Inspection) -> list[str]:
    """The emotion statistic's breakdown by dominant emotion, as Markdown lines (none without it)."""
    sources = inspection.emotion_sources
    if sources is None:
        return []
    lines = [
        f"The emotion statistic (mean R_e, Eq. 13) is {sources.contribution.sum():+.3f}: share of steps × valence × "
        "mean intensity, by dominant emotion:",
        "",
        "| dominant | share of steps | mean intensity | contribution |",
        "|---|---|---|---|",
    ]
    for row in sources.itertuples():
        lines.append(f"| {row.dominant} | {row.share:.3f} | {_num(row.intensity)} | {row.contribution:+.3f} |")
    return [*lines, ""]


def markdown(inspection: Inspection, situations: pd.DataFrame, returns: pd.DataFrame, command: str = "") -> str:
    """The report: the situation table, the returns, the trace after a window opens, in Markdown."""
    total = inspection.robots * inspection.steps
    lines = [f"# What the robot learned: {inspection.source}", ""]
    if command:
        lines += [f"    {command}", ""]
    if inspection.networks_from:
        lines += [inspection.networks_from, ""]
    lines += [
        f"{inspection.robots} robots × {inspection.steps:,} steps: mean E {inspection.energy:.3f}, "
        f"{inspection.starving * 100:.1f} % of steps at E = 0, "
        f"{inspection.deaths / total * 100_000:.2f} deaths per 100,000 steps, "
        f"{len(inspection.triggers) / total * 1000:.1f} triggers per 1,000 steps, {inspection.windows} windows "
        f"opened ({inspection.windows / total * 100_000:.1f} per 100,000 steps).",
        "",
        *_sources_lines(inspection),
        "Situations are privileged world state (analysis only): smell = a window open within the odour radius; "
        "hungry = E ≤ 0.9, with a lamp's light seen (light) or not (dark); fed = E > 0.9.",
        "",
        "| situation | triggers | per 1,000 steps (dominant / intensity / start+forced+limit) | P(select) avoid / seek"
        " / wall | mean Q avoid / seek / wall | Q spread | run length | oracle picks | agrees |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in situations.iterrows():
        other = r.per_1000_start + r.per_1000_forced + r.per_1000_limit
        lines.append(
            f"| {r.situation} | {r.triggers:,} | {r.per_1000_steps:.2f} ({r.per_1000_dominant:.2f} / "
            f"{r.per_1000_intensity:.2f} / {other:.2f}) | {_num(r.p_avoid_obstacles)} / {_num(r.p_seek_light)} / "
            f"{_num(r.p_wall_following)} | {_num(r.q_avoid_obstacles)} / {_num(r.q_seek_light)} / "
            f"{_num(r.q_wall_following)} | {_num(r.q_spread)} | {_num(r.run_length, 0)} | "
            f"{r.oracle_pick.split('_')[0]} | {_num(r.agrees_with_oracle)} |"
        )
    lines += [
        "",
        f"Monte Carlo returns by (situation, behaviour) under this policy: per trigger as the paper's learner sees "
        f"them (γ = {inspection.discount:g} per trigger, R at the trigger steps) and per step as the SMDP learner "
        f"does (γ_s = {inspection.step_discount:g}, × (1 − γ_s)); each cut at a death. * = the oracle's pick.",
        "",
        "| situation | avoid | seek | wall |",
        "|---|---|---|---|",
    ]
    for name in scripted.SITUATIONS:
        cells = []
        for b in BEHAVIOURS:
            r = returns[(returns.situation == name) & (returns.behaviour == b)].iloc[0]
            star = "*" if r.oracle_pick else ""
            cells.append(f"{star}{_num(r.return_trigger)} / {_num(r.return_step, 3)} (n {r.n:,})")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    table = inspection.triggers
    if len(table):
        changes = table[table.cause == int(TriggerCause.DOMINANT)]
        flicker = changes[
            ((changes.dominant == -1) | (changes.previous_dominant == -1))
            & ((changes.intensity - inspection.ith_s).abs() < 0.02)
        ]
        lines += [
            "",
            f"Changes of the dominant emotion (cause (a)): {len(changes):,} of {len(table):,} triggers; "
            f"{len(flicker) / max(len(changes), 1):.0%} of them between neutral and an emotion within 0.02 of "
            f"Ith_s = {inspection.ith_s} (flicker at the selection threshold).",
        ]
    w = inspection.window
    if inspection.windows:
        first, settle = w.iloc[:5], w.iloc[5:WINDOW_TRACE]
        lines += [
            "",
            f"After a window opens ({inspection.windows} windows; `window.csv`, `inspect_window.png`): triggers in "
            f"the first 5 steps {first.triggered.sum():.2f}, in steps 6–60 {settle.triggered.sum():.2f}; pain in "
            f"the first 5 steps {first.pain.mean():.2f}; energy gained over the 60 steps {w.gained.sum():.3f}.",
        ]
    runs = inspection.death_runs
    if len(runs):
        by = runs.groupby("behaviour").run
        lines += [
            "",
            f"Deaths ({len(runs)}), by the behaviour running: "
            + "; ".join(f"{b} {len(g)} (median run {g.median():,.0f} steps)" for b, g in by)
            + f". Of all deaths, {(runs.run > 1000).mean():.0%} came more than 1,000 steps after the last selection.",
        ]
    lines.append("")
    return "\n".join(lines)


def _num(value: float, digits: int = 2) -> str:
    return "—" if value is None or not np.isfinite(value) else f"{value:.{digits}f}"


def _figures(inspection: Inspection, out: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    greedy_colours = ListedColormap(["tab:orange", "gold", "teal"])  # the replay's behaviour colours

    w = inspection.window
    fig, axes = plt.subplots(4, 1, figsize=(7, 8), sharex=True)
    axes[0].plot(w.step, w.pain, label="pain")
    axes[0].plot(w.step, w.triggered, label="P(trigger)")
    axes[0].legend(loc="upper right")
    for name in DOMINANT_NAMES:
        axes[1].plot(w.step, w[f"dominant_{name}"], label=name)
    axes[1].set_ylabel("dominant share")
    axes[1].legend(loc="upper right", fontsize=7)
    axes[2].plot(w.step, w.reward)
    axes[2].set_ylabel("R")
    axes[3].plot(w.step, w.gained)
    axes[3].set_ylabel("energy gained")
    axes[3].set_xlabel("steps after a window opens")
    fig.suptitle(f"{inspection.source}: {inspection.windows} windows", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "inspect_window.png", dpi=110)
    plt.close(fig)
    if inspection.q_grid is None:
        return
    grid = inspection.q_grid
    fig, axes = plt.subplots(2, 4, figsize=(13, 6), constrained_layout=True)
    extent = (0, 1, 0, 1)
    q = grid["q"]
    for smell in (0, 1):
        for j, b in enumerate(BEHAVIOURS):
            image = axes[smell, j].imshow(
                q[smell, :, :, j], origin="lower", extent=extent, vmin=q.min(), vmax=q.max(), cmap="viridis"
            )
            axes[smell, j].set_title(f"Q {b}, smell {'on' if smell else 'off'}", fontsize=9)
            axes[smell, j].set_xlabel("hunger")
            axes[smell, j].set_ylabel("warmth")
        greedy = q[smell].argmax(axis=-1)
        axes[smell, 3].imshow(greedy, origin="lower", extent=extent, vmin=0, vmax=2, cmap=greedy_colours)
        axes[smell, 3].set_title("greedy: avoid orange, seek gold, wall teal", fontsize=9)
        axes[smell, 3].set_xlabel("hunger")
    fig.colorbar(image, ax=axes[:, :3], shrink=0.8)
    fig.suptitle(f"{inspection.source}: mean Q over the networks (other feelings at their median at triggers)")
    fig.savefig(out / "inspect_q.png", dpi=100)
    plt.close(fig)
