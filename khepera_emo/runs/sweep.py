"""Sweeps (issue 13): many experiments that differ in `--set` overrides, run in one worker pool, resumable.

A sweep file (TOML) states the scale every setting runs at, the overrides they share, and what varies::

    [experiment]                   # ExperimentConfig fields; `preset` starts from one of experiment_config.PRESETS
    preset = "quick"
    controllers = ["emotional", "nonemotional-perception", "nonemotional-reinforcement",
                   "nonemotional-triggering", "nonemotional", "random"]
    trials = 6

    [base]                         # overrides every setting shares ("section.field" = value), and its learner
    learner = "linear-replay"      # (config.LEARNERS; default: the experiment's, "linear-replay")
    "world.c_motor" = 1e-4

    [vary]                         # one at a time (mode "one-at-a-time", the default) or every combination
    mode = "one-at-a-time"         # (mode "grid"); each value of each key is a setting, the others at base
    "controller.event_tolerance" = [0.02, 0.1]
    "emotion.dependencies[0][1]" = [0.3]     # one element of a tuple field: here a Table 2 sign flipped

    [[setting]]                    # explicit settings, beside the varied ones
    name = "no-odour"
    set = { "world.odour_radius" = 0.0 }
    learner = "paper-literal"      # optional: this setting's learner (default: the base's)
    world = "default"              # optional: this setting's named world (worlds.WORLDS; default: the experiment's)

    [margins]                      # the verdicts' margins (sweep_report)
    energy = 0.05

    [budget]                       # the food budget of each world (budget.run_at_triggers); omit to skip
    robots = 20
    steps = 30000

A "baseline" setting (base alone) is always run. The sweep directory holds `sweep.json` (the file's text, the
settings and their directories, the code hash) and one experiment run directory per setting under
`settings/`; `khepera-emo report` on it (`sweep_report.write_sweep_report`) writes the sweep's table and figure.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import numbers
import os
import pathlib
import re
import shutil
import time
import tomllib
from collections.abc import Callable, Sequence
from typing import Any

from khepera_emo.config import LITERAL_LEARNER, check_learner
from khepera_emo.run_setup import Setup
from khepera_emo.runs import paper_table, results
from khepera_emo.runs.experiment_config import PRESETS, ExperimentConfig
from khepera_emo.runs.overrides import parse_override
from khepera_emo.runs.periods import default_period
from khepera_emo.worlds import check_world

FORMAT = "khepera-emo-sweep/1"
_TABLES = {"experiment", "base", "vary", "setting", "margins", "budget"}
_EXPERIMENT_FIELDS = {f.name for f in dataclasses.fields(ExperimentConfig)} - {"overrides"}
_INDEXED = re.compile(r"^(?P<key>[a-z_]+\.[a-z_0-9]+)(?P<index>(\[\d+\])+)$")


@dataclasses.dataclass(frozen=True)
class Margins:
    """How large a difference a verdict tolerates.

    The paper's margins come from its own Table 4 by one rule, fixed before the runs they judge (docs/model.md §10):
    each is the smallest difference between two controllers that Table 4 resolves (`paper_table.resolution`).

    Attributes:
        energy: "without loss": event-triggered controllers' energy may be this much lower than interval-
            triggered ones' (the lower end of the difference's 95 % CI ≥ −energy); Table 4's resolution, 0.042.
        feeds_energy: "feeds": the emotional controller's energy exceeds random's by more than this (the learning
            issue's criterion for a learner that learns: 0.10; ours, not the paper's).
        feeds_deaths: "feeds": … and its deaths are below this share of random's (0.5; ours).
        same_emotion, same_energy, same_collisions, same_events: "no significant difference" and "without loss"
            (the ledger's equivalence and non-inferiority tests): two controllers' last-half means differ by less
            than this in the emotion statistic (0.028), energy (0.042), collisions (0.42 % of steps) and events
            (0.071 % of steps); and, for convergence, a statistic changes by less than this across the last half.
    """

    energy: float = paper_table.resolution("energy")
    feeds_energy: float = 0.10
    feeds_deaths: float = 0.5
    same_emotion: float = paper_table.resolution("emotion")
    same_energy: float = paper_table.resolution("energy")
    same_collisions: float = paper_table.resolution("collisions_pct")
    same_events: float = paper_table.resolution("events_pct")


@dataclasses.dataclass(frozen=True)
class BudgetScale:
    """The scripted runs that measure each world's food budget (SPEC §2): oracle and random robots × steps."""

    robots: int = 20
    steps: int = 30_000
    seed: int = 8


@dataclasses.dataclass(frozen=True)
class Setting:
    """One experiment of a sweep.

    Attributes:
        name: unique within the sweep ("key=value" for a varied key); its directory is a file-safe form of it.
        overrides: its `--set` overrides, the sweep's base included, whole fields ("section.field", value).
        key: the varied key in full ("controller.event_tolerance", "emotion.dependencies[0][1]") in a one-at-a-time
            sweep; "" for the baseline, grid points and explicit settings.
        value: the key's value in this setting.
        learner: its named learner (`config.LEARNERS`); None: the sweep's experiment's.
        world: its named world (`worlds.WORLDS`), under its overrides; None: the sweep's experiment's.
    """

    name: str
    overrides: tuple[tuple[str, Any], ...]
    key: str = ""
    value: Any = None
    learner: str | None = None
    world: str | None = None


@dataclasses.dataclass(frozen=True)
class Sweep:
    """A parsed sweep file (see the module's docstring)."""

    experiment: ExperimentConfig
    settings: tuple[Setting, ...]
    margins: Margins = Margins()
    budget: BudgetScale | None = None
    text: str = ""


def _fail(where: str, message: str) -> ValueError:
    return ValueError(f"sweep file: {where}: {message}")


def _element_override(key: str, value: Any, overrides: Sequence[tuple[str, Any]]) -> tuple[str, Any]:
    """`section.field[i][j] = v` as a whole-field override of the field as `overrides` leave it."""
    match = _INDEXED.match(key)
    field_key = match["key"]
    section, field = field_key.split(".")
    setup = Setup.resolve([(k, v) for k, v in overrides if k == field_key])
    current = getattr(getattr(setup, section), field)
    indices = [int(i) for i in re.findall(r"\[(\d+)\]", match["index"])]

    def replaced(container: Any, path: list[int]) -> Any:
        if not isinstance(container, tuple) or not 0 <= path[0] < len(container):
            raise _fail(key, f"index {path[0]} is outside {field_key} (a value {container!r})")
        items = list(container)
        items[path[0]] = value if len(path) == 1 else replaced(items[path[0]], path[1:])
        return tuple(items)

    return field_key, replaced(current, indices)


def _override(key: Any, value: Any, base: Sequence[tuple[str, Any]]) -> tuple[str, Any]:
    if not isinstance(key, str):
        raise _fail(repr(key), "expected a key 'section.field'")
    if _INDEXED.match(key):
        return _element_override(key, value, base)
    return parse_override(f"{key}={json.dumps(value)}")


def _with(base: Sequence[tuple[str, Any]], override: tuple[str, Any]) -> tuple[tuple[str, Any], ...]:
    return (*[(k, v) for k, v in base if k != override[0]], override)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", text).strip("_")[:80]


def parse_sweep(text: str) -> Sweep:
    """Parses and validates a sweep file's text.

    Raises:
        ValueError: bad TOML, an unknown table or field (the message lists the valid ones), a value of the wrong
            type or out of range (named), two settings with one name.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"sweep file: not valid TOML: {error}") from error
    unknown = sorted(set(data) - _TABLES)
    if unknown:
        raise _fail(unknown[0], f"unknown table: expected among {', '.join(sorted(_TABLES))}")
    for name in ("experiment", "base", "vary", "margins", "budget"):
        if not isinstance(data.get(name, {}), dict):
            raise _fail(name, f"{data[name]!r}: expected a table [{name}]")
    settings_tables = data.get("setting", [])
    if not isinstance(settings_tables, list) or not all(isinstance(entry, dict) for entry in settings_tables):
        raise _fail("setting", f"{settings_tables!r}: expected an array of tables [[setting]]")
    experiment = dict(data.get("experiment", {}))
    preset = experiment.pop("preset", "quick")
    if preset not in PRESETS:
        raise _fail(f"experiment.preset={preset!r}", f"expected one of {', '.join(PRESETS)}")
    unknown = sorted(set(experiment) - _EXPERIMENT_FIELDS)
    if unknown:
        raise _fail(
            f"experiment.{unknown[0]}", f"unknown field: expected among preset, {', '.join(sorted(_EXPERIMENT_FIELDS))}"
        )
    if "controllers" in experiment:
        if not isinstance(experiment["controllers"], list):
            raise _fail("experiment.controllers", f"{experiment['controllers']!r}: expected a list of names")
        experiment["controllers"] = tuple(experiment["controllers"])
    try:
        config = dataclasses.replace(PRESETS[preset], **experiment)
    except (TypeError, ValueError) as error:
        raise _fail("experiment", str(error)) from error

    base_table = dict(data.get("base", {}))
    learner = _checked_learner("base.learner", base_table.pop("learner", config.learner))
    config = dataclasses.replace(config, learner=learner)
    base: tuple[tuple[str, Any], ...] = ()
    for key, value in base_table.items():
        base = _with(base, _checked_override(f"base.{key}", key, value, base))
    settings = [Setting("baseline", base)]

    vary = dict(data.get("vary", {}))
    mode = vary.pop("mode", "one-at-a-time")
    if mode not in ("one-at-a-time", "grid"):
        raise _fail(f"vary.mode={mode!r}", "expected 'one-at-a-time' or 'grid'")
    for key, values in vary.items():
        if not isinstance(values, list) or not values:
            raise _fail(f"vary.{key}", f"{values!r}: expected a non-empty list of values")
    if mode == "one-at-a-time":
        for key, values in vary.items():
            for value in values:
                override = _checked_override(f"vary.{key}", key, value, base)
                full = key if _INDEXED.match(key) else override[0]  # "temperature" → "controller.temperature"
                settings.append(Setting(f"{full}={json.dumps(value)}", _with(base, override), full, value))
    elif vary:
        for combination in itertools.product(*vary.values()):
            overrides, parts = base, []
            for key, value in zip(vary, combination, strict=True):
                override = _checked_override(f"vary.{key}", key, value, overrides)
                overrides = _with(overrides, override)
                parts.append(f"{key if _INDEXED.match(key) else override[0]}={json.dumps(value)}")
            # A grid point varies several keys: the figure shows it among the named settings.
            settings.append(Setting(",".join(parts), overrides))

    for k, entry in enumerate(settings_tables):
        where = f"setting[{k}]"
        unknown = sorted(set(entry) - {"name", "set", "learner", "world"})
        if unknown:
            raise _fail(f"{where}.{unknown[0]}", "unknown field: expected name, set, learner, world")
        name = entry.get("name")
        if not isinstance(name, str) or not name:
            raise _fail(f"{where}.name", f"{name!r}: expected a non-empty string")
        overrides = base
        if not isinstance(entry.get("set", {}), dict):
            raise _fail(f"{where}.set", f"{entry['set']!r}: expected a table of overrides, set = {{ key = value }}")
        for key, value in entry.get("set", {}).items():
            overrides = _with(overrides, _checked_override(f"{where}.set.{key}", key, value, overrides))
        setting_learner = _checked_learner(f"{where}.learner", entry["learner"]) if "learner" in entry else None
        setting_world = _checked_world(f"{where}.world", entry["world"]) if "world" in entry else None
        if setting_world is not None:  # its overrides must hold in its own world
            try:
                Setup.resolve(overrides, setting_learner or config.learner, setting_world)
            except ValueError as error:
                raise _fail(f"{where}.set", str(error)) from error
        settings.append(Setting(name, overrides, learner=setting_learner, world=setting_world))
    names = [s.name for s in settings]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise _fail(f"setting {repeated[0]!r}", "two settings share this name: expected unique names")

    margins = _section(data, "margins", Margins)
    budget = _section(data, "budget", BudgetScale, minimum=1) if "budget" in data else None
    return Sweep(config, tuple(settings), margins, budget, text)


def _checked_world(where: str, name: Any) -> str:
    try:
        return check_world(name)
    except ValueError as error:
        raise _fail(where, str(error)) from error


def _checked_learner(where: str, name: Any) -> str:
    try:
        return check_learner(name)
    except ValueError as error:
        raise _fail(where, str(error)) from error


def _checked_override(where: str, key: Any, value: Any, base: Sequence[tuple[str, Any]]) -> tuple[str, Any]:
    if _INDEXED.match(str(key)):  # an element key: its section and field must exist
        section, _, field = str(key).split("[")[0].partition(".")
        defaults = Setup.resolve().sections()
        if section not in defaults:
            raise _fail(where, f"{key!r}: expected a key starting with one of {', '.join(defaults)}")
        fields = [f.name for f in dataclasses.fields(defaults[section])]
        if field not in fields:
            raise _fail(where, f"{key!r}: expected one of {', '.join(f'{section}.{f}' for f in fields)}")
    try:
        override = _override(key, value, base)
        Setup.resolve(_with(base, override))  # the value's type and range
    except (ValueError, TypeError, AttributeError, KeyError) as error:
        raise _fail(where, f"{key}={value!r}: {error}") from error
    return override


def _section(data: dict, name: str, cls: type, minimum: float = 0) -> Any:
    values = dict(data.get(name, {}))
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - set(fields))
    if unknown:
        raise _fail(f"{name}.{unknown[0]}", f"unknown field: expected among {', '.join(fields)}")
    for key, value in values.items():
        default = getattr(cls(), key)
        numeric = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        if not numeric or (isinstance(default, int) and not isinstance(value, int)) or value < minimum:
            kind = "non-negative" if minimum == 0 else f">= {minimum}"
            raise _fail(f"{name}.{key}", f"{value!r}: expected a {kind} {type(default).__name__}")
    return cls(**values)


def toml_value(value: Any) -> str:
    """A value of a setting's `set` table as TOML: strings quoted, integers as integers, floats in full (repr)."""
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):  # numpy's integers too
        return str(int(value))
    return repr(float(value))


def explicit_sweep_text(
    comment: str,
    controllers: Sequence[str],
    trials: int,
    steps: int,
    seed: int,
    learner: str,
    base: dict[str, Any],
    settings: Sequence[tuple[str, dict[str, Any]]],
) -> str:
    """A sweep file of explicit settings at the `paper` preset's defaults otherwise: each setting's robots in one
    batch (`workers = 1`), the sweep's pool running settings side by side.

    Args:
        comment: the file's first line, without its "# ".
        controllers, trials, steps, seed: the scale every setting runs at (periods: `periods.default_period`).
        learner: the named learner.
        base: the overrides every setting shares ("section.field" → value).
        settings: (name, its overrides) per setting.
    """
    lines = [
        f"# {comment}",
        "[experiment]",
        'preset = "paper"',
        "controllers = [" + ", ".join(json.dumps(c) for c in controllers) + "]",
        f"trials = {trials}",
        f"steps = {steps}",
        f"period = {default_period(steps)}",
        f"seed = {seed}",
        "workers = 1  # each setting's robots in one batch; the sweep's pool runs settings side by side (--workers)",
        "",
        "[base]",
        f"learner = {json.dumps(learner)}",
        *(f'"{key}" = {toml_value(value)}' for key, value in base.items()),
        "",
    ]
    for name, overrides in settings:
        values = ", ".join(f'"{key}" = {toml_value(value)}' for key, value in overrides.items())
        lines += ["[[setting]]", f"name = {json.dumps(name)}", f"set = {{ {values} }}", ""]
    return "\n".join(lines)


def load_sweep(path: str | os.PathLike) -> Sweep:
    """Reads and parses a sweep file (see `parse_sweep`). Raises FileNotFoundError naming a missing file."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"sweep file {str(path)!r} does not exist")
    return parse_sweep(path.read_text())


def setting_dirs(sweep: Sweep) -> list[str]:
    """Each setting's run directory, relative to the sweep directory."""
    width = max(2, len(str(len(sweep.settings) - 1)))
    return [f"settings/{k:0{width}d}-{_slug(setting.name)}" for k, setting in enumerate(sweep.settings)]


def setting_config(sweep: Sweep, setting: Setting) -> ExperimentConfig:
    """The experiment a setting runs: the sweep's scale with the setting's learner, world and overrides."""
    learner = setting.learner or sweep.experiment.learner
    world = setting.world or sweep.experiment.world
    return dataclasses.replace(sweep.experiment, overrides=setting.overrides, learner=learner, world=world)


def is_sweep(directory: str | os.PathLike) -> bool:
    """Whether `directory` is a sweep's (it holds sweep.json) rather than one run's."""
    return (pathlib.Path(directory) / "sweep.json").is_file()


def read_sweep_dir(directory: str | os.PathLike) -> tuple[Sweep, dict]:
    """A sweep directory's sweep (parsed from the recorded file text) and its manifest.

    Each setting's learner and world are the ones its sweep.json recorded; a sweep started before learners had
    names ran the paper-literal learner in every setting, and one started before settings had worlds ran the
    experiment's world in each.
    """
    manifest = json.loads((pathlib.Path(directory) / "sweep.json").read_text())
    if manifest.get("format") != FORMAT:
        raise ValueError(f"{directory}/sweep.json has format {manifest.get('format')!r}: expected {FORMAT}")
    sweep = parse_sweep(manifest["text"])
    settings = tuple(
        dataclasses.replace(s, learner=entry.get("learner", LITERAL_LEARNER), world=entry.get("world", s.world))
        for s, entry in zip(sweep.settings, manifest["settings"], strict=True)
    )
    return dataclasses.replace(sweep, settings=settings), manifest


def run_sweep(
    sweep: Sweep,
    out: str | os.PathLike,
    *,
    resume: bool = False,
    force: bool = False,
    backend: str = "local",
    address: str | None = None,
    workers: int | None = None,
    allow_code_change: bool = False,
    on_start: Callable[[pathlib.Path], None] | None = None,
    command: str | None = None,
) -> pathlib.Path:
    """Runs (or resumes) every setting of a sweep, all batches in one pool; returns the sweep directory.

    Args:
        sweep: the sweep (ignored when resuming: the directory's recorded file is used).
        out: the sweep directory.
        resume: continue the unfinished sweep in `out` (finished settings are kept as they are).
        force: replace an existing `out`.
        backend, address: as `experiment.run_experiment`.
        workers: worker processes (default: the sweep's experiment's `workers`, 0 = one per CPU).
        allow_code_change: as `experiment.run_experiment`, for every setting.
        on_start: called with the sweep directory once every setting's manifest is written.
        command: the command line that started it, recorded in sweep.json for the report (not on resume).

    Raises:
        FileExistsError: `out` exists and neither resume nor force was given, or the sweep there is finished.
        FileNotFoundError: resume without a sweep in `out`.
        RuntimeError, ValueError: as `experiment.run_experiment`.
    """
    from khepera_emo.runs import experiment as experiment_lib
    from khepera_emo.runs.pool import check_backend

    check_backend(backend)
    out = pathlib.Path(out)
    if resume:
        if not is_sweep(out):
            raise FileNotFoundError(f"--resume {str(out)!r}: no sweep there (no sweep.json)")
        sweep, manifest = read_sweep_dir(out)
        if manifest["state"] == "finished":
            raise FileExistsError(
                f"the sweep in {str(out)!r} is finished: to run it again, give its file with --out and --force"
            )
        changed = results.code_difference(manifest)
        if changed and not allow_code_change:
            raise RuntimeError(
                f"the code changed since the sweep in {str(out)!r} started ({changed}): settings not yet started "
                "would run other code; use --allow-code-change to go on"
            )
    else:
        results.fresh_out(out, force)
        manifest = {
            "format": FORMAT,
            "text": sweep.text,
            "settings": [
                {
                    "name": s.name,
                    "dir": d,
                    "overrides": [[k, v] for k, v in s.overrides],
                    "key": s.key,
                    "learner": setting_config(sweep, s).learner,
                    "world": setting_config(sweep, s).world,
                }
                for s, d in zip(sweep.settings, setting_dirs(sweep), strict=True)
            ],
            "state": "running",
            "packing": True,  # the settings' batches run in packs (`packs`), planned once every run directory is set up
            "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            **({"command": command} if command else {}),
            **results.provenance(),
        }
        results.write_atomic(out / "sweep.json", json.dumps(manifest, indent=2).encode())

    opened = []  # (run directory, its manifest) of each setting not finished
    for setting, entry in zip(sweep.settings, manifest["settings"], strict=True):
        directory = entry["dir"]  # as recorded, never recomputed
        config = setting_config(sweep, setting)
        try:  # a started setting resumes, as `experiment --resume` would resume it
            run, run_manifest = experiment_lib.open_run(
                config, out / directory, resume=True, allow_code_change=allow_code_change
            )
        except FileExistsError:  # finished
            continue
        except FileNotFoundError:  # not started (a sweep killed while it set its settings up): start it afresh
            run, run_manifest = experiment_lib.open_run(config, out / directory, force=True, backend=backend)
        opened.append((run, run_manifest))
    if on_start is not None:
        on_start(out)
    n_workers = sweep.experiment.workers if workers is None else workers
    n_workers = n_workers or os.cpu_count() or 1  # 0: one per CPU
    if manifest.get("packing"):  # a sweep started before packs runs its settings' batches apart, as it began
        jobs, done, total = _pack_jobs(out, manifest, n_workers, sweep.experiment.max_batch)
    else:
        jobs, done, total = [], 0, 0
        for run, run_manifest in opened:
            pending, done_here, total_here = experiment_lib.pending_jobs(run, run_manifest)
            jobs, done, total = jobs + pending, done + done_here, total + total_here
        jobs.sort(key=lambda job: -_batch_size(job))  # the longest batches first, so that no core idles at the end
    progress = experiment_lib._Progress(total, done)
    try:
        experiment_lib.run_jobs(jobs, n_workers, progress, backend, address)  # every setting's batches in one pool
    finally:
        progress.close()
    for run, _ in opened:
        experiment_lib.finish_run(run)
    shutil.rmtree(out / "packs", ignore_errors=True)  # the packs' checkpoints (`packs.PACKS_DIR`)
    if sweep.budget is not None:
        write_budgets(out, sweep)
    manifest = json.loads((out / "sweep.json").read_text())
    manifest["state"] = "finished"
    manifest["finished"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    results.write_atomic(out / "sweep.json", json.dumps(manifest, indent=2).encode())
    return out


def _pack_jobs(out: pathlib.Path, manifest: dict, workers: int, max_batch: int) -> tuple[list, int, int]:
    """The pool jobs of a packed sweep's unfinished packs (largest first), the robot-steps done and those of all; the
    packs are planned and recorded in sweep.json the first time (`packs.plan_packs`), and kept as recorded after."""
    from khepera_emo.runs import packs as packs_lib  # the runner: not needed to read a sweep file
    from khepera_emo.runs import pool

    if "packs" not in manifest:
        directories = [entry["dir"] for entry in manifest["settings"]]
        packs = packs_lib.plan_packs(out, directories, workers, max_batch)
        manifest["packs"] = [[[directory, index] for directory, index in pack] for pack in packs]
        results.write_atomic(out / "sweep.json", json.dumps(manifest, indent=2).encode())
    packs = packs_lib.recorded_packs(out)
    pending, done, total = packs_lib.pending_packs(out, packs)
    runs = [tuple(out / directory for directory in dict.fromkeys(d for d, _ in packs[k])) for k in pending]
    jobs = [pool.Job(packs_lib.run_pack_job, (str(out), k), r) for k, r in zip(pending, runs, strict=True)]
    robots = [packs_lib.pack_robots(out, packs[k]) for k in pending]
    order = sorted(range(len(jobs)), key=lambda j: -robots[j])  # the largest first, so that no core idles at the end
    return [jobs[j] for j in order], done, total


def _batch_size(job: tuple[pathlib.Path, int]) -> int:
    from khepera_emo.runs.experiment import recorded_batches

    run, index = job
    return len(recorded_batches(json.loads((run / "manifest.json").read_text()))[index])


def write_budgets(out: pathlib.Path, sweep: Sweep) -> dict[str, dict]:
    """Measures the food budget (SPEC §2) of every distinct world among the settings, once each, into
    budgets.json (kept across resumes): per setting ȳ, ū, mean energy and deaths of the oracle and the random
    coordinator, and the two margins of SPEC §2.

    Args:
        out: the sweep directory.
        sweep: the sweep; its `budget` scale says how many robots and steps measure each world.

    Returns:
        budgets.json's contents: setting name → its world (as JSON) and `budget.budget_margins`' numbers.
    """
    from khepera_emo.runs import budget as budget_lib  # the scripted runs: not needed to read a sweep file

    path = out / "budgets.json"
    budgets = json.loads(path.read_text()) if path.exists() else {}
    scale = sweep.budget
    for setting in sweep.settings:
        experiment = setting_config(sweep, setting)
        setup = Setup.resolve(setting.overrides, experiment.learner, experiment.world)
        world = setup.world
        # The budget depends on the world and on what a world may set besides it: the triggers (the emotion
        # model's events) and the behaviours. A budget measured before they were part of the key keeps its key.
        measured_by = {"emotion": setup.emotion, "behaviour": setup.behaviour}
        beyond = {name: c for name, c in measured_by.items() if c != type(c)()}
        key = json.dumps(
            {**dataclasses.asdict(world), **{n: dataclasses.asdict(c) for n, c in beyond.items()}}, sort_keys=True
        )
        if setting.name in budgets and budgets[setting.name]["world"] == key:
            continue
        same = next((b for b in budgets.values() if b["world"] == key), None)
        if same is None:
            measured = budget_lib.run_at_triggers(scale.robots, scale.robots, scale.steps, scale.seed, setup)
            same = {"world": key, **budget_lib.budget_margins(measured, world)}
        budgets[setting.name] = same
        results.write_atomic(path, json.dumps(budgets, indent=2).encode())
    return budgets
