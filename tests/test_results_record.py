"""results/ is the record of the reproduction (issue 51).

The rule: every top-level directory of results/ except superseded/ is a run a current finding stands on, and holds
a README.md and the run's record. The record is a manifest.json (what `experiment` and `trial` write) at the
directory's root, or, at its root, the sweep.json of a sweep (each setting's manifest.json is under settings/); a
directory of several runs (world-fit, quick-seeds, oracle-150k, drift-study, learner-gap) instead holds in each of
its subdirectories, at any depth, such a record or the budget.json / fit.json that `budget` and the world fit write.
No top-level results directory holds a Python file: report code lives in khepera_emo/analysis/. superseded/ has one
README.md, and it names each of its directories.
"""

import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
RECORDS = ("manifest.json", "sweep.json", "budget.json", "fit.json")
# Scripts issue 51 has yet to turn into report code (khepera_emo/analysis/): none left, so the rule is strict.
SCRIPTS_TO_MOVE: set[str] = set()


def _top_level() -> list[pathlib.Path]:
    return sorted(path for path in RESULTS.iterdir() if path.is_dir() and path.name != "superseded")


def _has_record(directory: pathlib.Path) -> bool:
    return any(next(directory.rglob(name), None) is not None for name in RECORDS)


def test_every_top_level_run_has_a_readme_and_its_record():
    for directory in _top_level():
        assert (directory / "README.md").is_file(), f"{directory.name}/ has no README.md"
        if (directory / "manifest.json").is_file() or (directory / "sweep.json").is_file():
            continue
        runs = [path for path in directory.iterdir() if path.is_dir()]
        assert runs, f"{directory.name}/ has neither a manifest.json nor runs inside"
        lacking = [path.name for path in runs if not _has_record(path)]
        assert not lacking, f"{directory.name}/: runs without a manifest.json (or budget.json, fit.json): {lacking}"


def test_no_top_level_results_directory_holds_python():
    scripts = {path.relative_to(RESULTS).as_posix() for d in _top_level() for path in d.rglob("*.py")}
    assert scripts <= SCRIPTS_TO_MOVE, (
        f"Python files in results/ (report code goes in khepera_emo/analysis/): {scripts - SCRIPTS_TO_MOVE}"
    )


def test_the_superseded_readme_names_each_of_its_directories():
    superseded = RESULTS / "superseded"
    readme = (superseded / "README.md").read_text()
    assert [path.name for path in superseded.glob("*.md")] == ["README.md"]
    for directory in sorted(path for path in superseded.iterdir() if path.is_dir()):
        assert f"`{directory.name}/`" in readme, f"superseded/README.md does not name {directory.name}/"


def _commands_in(text: str) -> list[str]:
    """The `khepera-emo …` command lines of a README's indented code blocks, continuations joined, comments cut."""
    commands, current = [], None
    for line in text.splitlines():
        stripped = line.strip()
        if current is not None:
            current += " " + stripped.rstrip("\\").strip()
            if not stripped.endswith("\\"):
                commands.append(current)
                current = None
        elif line.startswith("    khepera-emo "):
            body = stripped.split("  #")[0].strip()
            if body.endswith("\\"):
                current = body.rstrip("\\").strip()
            else:
                commands.append(body)
    return [c.split("  #")[0].strip() for c in commands]


def test_the_records_commands_are_ones_todays_command_line_accepts():
    """Every `khepera-emo …` line of a top-level record's README parses under today's CLI (options, types, required
    values; nothing runs). A line with a placeholder (an upper-case word, `[...]` or `<...>`) is parsed with the
    placeholders left out."""
    import re
    import shlex

    import typer

    from khepera_emo.cli import app

    group = typer.main.get_command(app)
    checked = 0
    for readme in sorted(RESULTS.glob("*/README.md")):
        if readme.parent.name == "superseded":
            continue
        for command in _commands_in(readme.read_text()):
            command = re.sub(r"\[[^\]]*\]|<[^>]*>", "", command)
            words = shlex.split(command)[1:]
            name, args = words[0], words[1:]
            # An option whose value is a placeholder (WORLD, ARM, DIR, …) gets a stand-in of the right kind.
            args = ["x" if re.fullmatch(r"[A-Z_/.-]*[A-Z]{2,}[A-Z_/.-]*", a) else a for a in args]
            args = [re.sub(r"\b[A-Z]{2,}\b", "x", a) if "/" in a else a for a in args]
            sub = group.get_command(None, name)
            assert sub is not None, f"{readme}: unknown command {name!r} in {command!r}"
            sub.make_context(name, list(args))  # raises click's UsageError / BadParameter on a bad line
            checked += 1
    assert checked > 20


def test_every_top_level_experiments_manifest_is_one_todays_code_reads():
    """Each experiment manifest of the record (its own or its runs', one level down) gives today's `ExperimentConfig`
    and today's configs of every section (`--resume` and `report` read them so)."""
    import json

    from khepera_emo.runs.experiment_config import config_from_manifest
    from khepera_emo.runs.overrides import recorded_setup

    read = 0
    for directory in sorted(p for p in RESULTS.iterdir() if p.is_dir() and p.name != "superseded"):
        for path in [directory / "manifest.json", *sorted(directory.glob("*/manifest.json"))]:
            if not path.is_file():
                continue
            manifest = json.loads(path.read_text())
            if "config" not in manifest or "resolved" not in manifest:  # a baseline's or another kind's
                continue
            config_from_manifest(manifest)
            recorded_setup(manifest)
            read += 1
    assert read >= 10
