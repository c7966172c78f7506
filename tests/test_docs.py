"""The docs are tested: every fenced Python block of the README and docs/ runs, every relative link and every path
they name exists, and every `khepera-emo` command line in them parses (its options are the command's).

Python blocks are written at a tiny scale (a few hundred steps), so they run as they are; a block whose first line is
`# not run: <reason>` is skipped, saying why. Each block runs in a fresh namespace, in the repository's root, with
MUJOCO_GL=disable, in a temporary working copy of `runs/`.
"""

from __future__ import annotations

import pathlib
import re
import shlex

import pytest
from typer.testing import CliRunner

from khepera_emo.cli import app

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOCS = sorted([ROOT / "README.md", ROOT / "CHANGELOG.md", *(ROOT / "docs").glob("*.md")])
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.MULTILINE | re.DOTALL)
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
# Paths named in the text: `results/...`, `khepera_emo/...`, `docs/...` and the like, in backticks.
NAMED_PATH = re.compile(r"`((?:results|khepera_emo|docs|models|tests|benchmarks|notebooks)/[^`\s*<>{}]*)`")


def _blocks(language: str) -> list[tuple[str, int, str]]:
    found = []
    for doc in DOCS:
        if not doc.exists():
            continue
        text = doc.read_text()
        for match in FENCE.finditer(text):
            if match.group(1) == language:
                line = text[: match.start()].count("\n") + 1
                found.append((doc.relative_to(ROOT).as_posix(), line, match.group(2)))
    return found


def _id(block: tuple[str, int, str]) -> str:
    return f"{block[0]}:{block[1]}"


def test_the_docs_exist():
    assert (ROOT / "README.md").is_file() and (ROOT / "docs").is_dir()
    assert len(_blocks("python")) >= 4, "the README's four snippets at least"


@pytest.mark.parametrize("block", _blocks("python"), ids=_id)
def test_each_python_block_runs(block, tmp_path, monkeypatch):
    where, line, code = block
    first = code.splitlines()[0] if code.strip() else ""
    if first.startswith("# not run:"):
        pytest.skip(f"{where}:{line}: {first[2:]}")
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("MUJOCO_GL", "disable")
    monkeypatch.setenv("KHEPERA_DOCS_TMP", str(tmp_path))
    exec(compile(code.replace("runs/", f"{tmp_path}/runs/"), f"{where}:{line}", "exec"), {"__name__": "__docs__"})


def _links() -> list[tuple[str, str]]:
    links = []
    for doc in DOCS:
        if doc.exists():
            text = re.sub(r"`[^`\n]*`", "", FENCE.sub("", doc.read_text()))  # code is not links
            links += [(doc.relative_to(ROOT).as_posix(), target) for target in LINK.findall(text)]
    return links


@pytest.mark.parametrize(("doc", "target"), _links(), ids=lambda value: str(value))
def test_each_relative_link_resolves(doc, target):
    if re.match(r"^[a-z]+:", target) or target.startswith("#"):
        return  # a web address or an anchor in the same page
    path = (ROOT / doc).parent / target.split("#")[0]
    assert path.exists(), f"{doc}: the link {target!r} points to nothing ({path})"


def _named_paths() -> list[tuple[str, str]]:
    named = []
    for doc in DOCS:
        if doc.exists():
            named += [(doc.relative_to(ROOT).as_posix(), p.rstrip(".,:;")) for p in NAMED_PATH.findall(doc.read_text())]
    return sorted(set(named))


@pytest.mark.parametrize(("doc", "path"), _named_paths(), ids=lambda value: str(value))
def test_each_named_path_exists(doc, path):
    assert (ROOT / path.split("::")[0]).exists(), f"{doc} names {path!r}, which is not in the repository"


def _commands() -> list[tuple[str, str]]:
    lines = []
    for where, line, code in _blocks("") + _blocks("bash") + _blocks("console") + _blocks("sh"):
        for text in code.splitlines():
            text = text.strip().removeprefix("$ ")
            if text.startswith(("khepera-emo ", ".venv/bin/khepera-emo ")):
                lines.append((f"{where}:{line}", text.split("  #")[0].split(" # ")[0].strip()))
    return lines


@pytest.mark.parametrize(("where", "line"), _commands(), ids=lambda value: str(value))
def test_each_command_line_parses(where, line):
    # `--help` after the line's own options: click parses every option name first (an unknown one is an error)
    # and then prints the help instead of running.
    args = [a for a in shlex.split(line)[1:] if a != "--help"]
    result = CliRunner().invoke(app, [*args, "--help"])
    assert result.exit_code == 0 and "Usage:" in result.output, f"{where}: {line!r} does not parse:\n{result.output}"


def test_no_file_of_the_repository_points_outside_it():
    import subprocess

    listed = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=ROOT, capture_output=True, text=True
    )
    if listed.returncode != 0:
        pytest.skip("not a git checkout: the files of the repository are not known")
    pattern = re.compile(r"\.\./shared")
    offenders = []
    for name in listed.stdout.splitlines():
        path = ROOT / name
        if path.suffix in {".md", ".py", ".toml", ".txt", ".cfg", ""} and path.is_file() and path.stat().st_size < 2e6:
            try:
                if pattern.search(path.read_text()):
                    offenders.append(name)
            except UnicodeDecodeError:
                continue
    assert not offenders, f"files that point outside the repository (a clone has no shared folder): {offenders}"


def test_every_spec_citation_resolves_in_docs_model():
    model = (ROOT / "docs" / "model.md").read_text()
    sections = set(re.findall(r"^## (\d+)\.", model, re.MULTILINE))
    cited = set()
    for folder in ("khepera_emo", "tests", "benchmarks", "notebooks"):
        for path in (ROOT / folder).rglob("*.py"):
            cited |= set(re.findall(r"SPEC §(\d+)", path.read_text()))
    missing = sorted(cited - sections, key=int)
    assert not missing, f"'SPEC §N' cited in the code with no section N in docs/model.md: {missing}"


def _help_texts() -> list[tuple[str, str]]:
    """Every command's --help, at 80 columns: (the command, its text)."""
    import typer.main

    group = typer.main.get_command(app)
    texts = [("khepera-emo", CliRunner().invoke(app, ["--help"], terminal_width=80).output)]
    for name in group.commands:
        texts.append((name, CliRunner().invoke(app, [name, "--help"], terminal_width=80).output))
    return texts


def _tracked_names() -> set[str]:
    import subprocess

    listed = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    if listed.returncode != 0:
        pytest.skip("not a git checkout: the files of the repository are not known")
    names = listed.stdout.splitlines()
    return set(names) | {pathlib.Path(name).name for name in names}


# A file named in prose: a Markdown page or a Python module by its name, e.g. "SPEC.md §1" or "see trial.py".
NAMED_FILE = re.compile(r"(?<![\w/.-])([\w/-]+\.(?:md|py|toml))(?![\w])")
# Names of files that runs write (each run has its own): documents name them, the repository need not hold one.
WRITTEN = {
    "latest.md",
    "sweep.md",
    "compare.md",
    "summary.md",
    "budget.md",
    "inspect.md",
    "table4.md",
    "screening.md",
    "fit.md",
    "worlds.md",
    "predictions.md",
    "predictions.toml",
}


def test_no_document_or_help_names_a_file_the_repository_lacks():
    tracked = _tracked_names()
    texts = [(doc.relative_to(ROOT).as_posix(), doc.read_text()) for doc in [*DOCS, ROOT / "models" / "README.md"]]
    texts += [(f"khepera-emo {name} --help", text) for name, text in _help_texts()]
    missing = sorted(
        {
            (where, name)
            for where, text in texts
            for name in NAMED_FILE.findall(text)
            if name not in tracked and pathlib.Path(name).name not in tracked | WRITTEN
        }
    )
    assert not missing, f"files named that the repository does not hold: {missing}"


def test_every_help_fits_80_columns_and_shows_its_defaults():
    for name, text in _help_texts():
        assert not re.search(r"[\w,]\.\.\.$", text, re.MULTILINE), f"{name}: a description cut at 80 columns:\n{text}"
        assert "the preset's)" not in text, f"{name}: a default without its value:\n{text}"
        assert "SPEC §" not in text, f"{name}: cites SPEC, which a user's clone does not have (docs/model.md is it)"
        if name == "record":
            assert "random-interval" in text, "record --controller names the controllers"


def _constants_table(section: str) -> dict[str, str]:
    """A departures item's table of constants (from its header to the first line that is not a table row: a later
    table in the item, such as the fitted world's values, is not the list), by key."""
    table = section.split("| constant | default world | range |")[1].strip().split("\n\n")[0]
    return {row.split("|")[1].strip().split(" ")[0].strip("`"): row for row in table.splitlines() if "| `" in row}


def test_every_free_constant_is_listed_in_the_departures_with_its_range():
    from khepera_emo.worlds import FREE_CONSTANTS

    text = (ROOT / "docs" / "departures.md").read_text()
    free = _constants_table(text.split("### 22.")[1].split("\n### ")[0])
    changes = _constants_table(text.split("### 25.")[1].split("\n## ")[0])
    assert sorted(free) == sorted(c.key for c in FREE_CONSTANTS if not c.changes), "item 22 lists the free constants"
    assert sorted(changes) == sorted(c.key for c in FREE_CONSTANTS if c.changes), (
        "item 25 lists the definitions' changes"
    )
    for constant in FREE_CONSTANTS:
        cell = {**free, **changes}[constant.key].split("|")[3]  # "5e-5 – 2e-4", "5,000 – 60,000", "0.1 – 0.35 m"
        low, high = (float(end.replace(",", "").replace("m", "").strip()) for end in cell.split("–"))
        assert (low, high) == (constant.low, constant.high), constant.key


README_LEDGER_RUNS = {  # the README ledger's columns: its label (a reference link) → the run whose claims.csv it shows
    "[literal][l]": "paper",
    "[default][d]": "paper-v2",
    "[paper-fit][f]": "paper-fit",
    "[claims][c]": "claims",
    "[claims, literal][cl]": "claims-paper-literal",
}
RESULTS_LEDGER_RUNS = {  # docs/results.md's ledger, with every p (the README's before issue 51)
    "[paper-literal](../results/paper/claims.csv)": "paper",
    "[default](../results/paper-v2/claims.csv)": "paper-v2",
    "[fitted world](../results/paper-fit/claims.csv)": "paper-fit",
    "[beyond the five, default](../results/claims/claims.csv)": "claims",
    "[beyond the five, paper-literal](../results/claims-paper-literal/claims.csv)": "claims-paper-literal",
}
README_TABLE4 = "| controller | run | emotion | events % | energy | collisions % | distance |"
README_LEDGER = "| # | claim | the paper's Table 4 |"


def _references(text: str) -> dict[str, str]:
    """A Markdown page's reference links: `[name]: target` lines, by name."""
    return dict(re.findall(r"^\[([^\]]+)\]: (\S+)$", text, re.M))


def _generated(text: str, name: str) -> str:
    """The block between `<!-- name ... -->` and `<!-- /name -->`."""
    found = re.search(rf"<!-- {name}\b[^>]*-->\n(.*?)\n<!-- /{name} -->", text, re.S)
    assert found, f"no generated block {name!r}"
    return found.group(1)


def test_section10s_table_renders_from_the_ledgers_registry():
    from khepera_emo.analysis import ledger

    model = (ROOT / "docs" / "model.md").read_text()
    assert _generated(model, "ledger:section10") == ledger.section10_markdown(), (
        "docs/model.md §10 is stale: python -m khepera_emo.analysis.ledger --section10"
    )


def test_the_readmes_ledger_says_what_the_runs_claims_say():
    # Verdicts in a word, every cell, rendered from each run's claims.csv and the paper's own Table 4; each column's
    # reference link is that run's claims.csv.
    from khepera_emo.analysis import ledger

    text = (ROOT / "README.md").read_text()
    runs = {label: ROOT / "results" / run for label, run in README_LEDGER_RUNS.items()}
    table = _generated(text, "ledger:readme")
    assert table == ledger.runs_markdown(runs, words=True), "README's ledger is stale: see the command in its comment"
    assert len([line for line in table.splitlines() if re.match(r"^\| \d+ \|", line)]) == 12
    references = _references(text)
    for label, run in README_LEDGER_RUNS.items():
        name = label.rsplit("[", 1)[1].rstrip("]")
        assert references[name] == f"results/{run}/claims.csv", f"README's ledger column {label} links its claims.csv"


def test_the_results_pages_ledger_says_what_the_runs_claims_say():
    # Verdicts and p-values, every cell (the README's ledger before issue 51).
    from khepera_emo.analysis import ledger

    runs = {label: ROOT / "results" / run for label, run in RESULTS_LEDGER_RUNS.items()}
    table = _generated((ROOT / "docs" / "results.md").read_text(), "ledger:results")
    assert table == ledger.runs_markdown(runs), "docs/results.md's ledger is stale: see the command in its comment"
    assert len([line for line in table.splitlines() if re.match(r"^\| \d+ \|", line)]) == 12


def test_the_results_pages_table_three_ways_says_what_the_fitted_worlds_run_measured():
    # The README's table before issue 51, now in docs/results.md's paper-fit section (the Table 4 question).
    import pandas as pd

    from khepera_emo.runs.periods import STATISTICS

    section = (ROOT / "docs" / "results.md").read_text().split("**The test on what was not fitted**")[1]
    table = section.split("| controller (the paper / paper-fit / today's world) |")[1].split("\n\n")[0]
    rows = [line for line in table.splitlines()[2:] if line.startswith("| ")]
    measured = pd.read_csv(ROOT / "results" / "paper-fit" / "worlds.csv").set_index(["controller", "statistic"])
    assert len(rows) == 5, "a row per controller of the paper's Table 4"
    for row in rows:
        cells = [cell.strip() for cell in row.split("|")[1:-1]]
        controller = cells[0].removesuffix(" (fitted)").replace("non-emotional", "nonemotional").replace(" ", "-")
        for statistic, cell in zip(STATISTICS, cells[1:], strict=True):
            entry = measured.loc[(controller, statistic)]
            expected = [f"{entry[c]:.2f}" for c in ("paper", "paper-fit (paper-fit)", "paper-v2 (default)")]
            assert cell.replace("−", "-").split(" / ") == expected, f"results.md three ways, {controller} {statistic}"


def test_the_readmes_table4_says_what_the_paper_the_default_and_the_fitted_world_measured():
    # One row per controller and source: the paper, the default world (results/paper-v2), paper-fit; each row's run
    # is a reference link to that run's table4.md.
    import pandas as pd

    from khepera_emo.runs.periods import STATISTICS

    text = (ROOT / "README.md").read_text()
    table = text.split(README_TABLE4)[1].strip().split("\n\n")[0]
    rows = [line for line in table.splitlines()[1:] if line.startswith("| ")]
    measured = pd.read_csv(ROOT / "results" / "paper-fit" / "worlds.csv").set_index(["controller", "statistic"])
    sources = {
        "the paper": "paper",
        "[default world][v2]": "paper-v2 (default)",
        "[paper-fit][pf]": "paper-fit (paper-fit)",
    }
    references = _references(text)
    assert references["v2"] == "results/paper-v2/table4.md" and references["pf"] == "results/paper-fit/table4.md"
    assert len(rows) == 15, "the paper's five controllers, three sources each"
    controller = ""
    for row in rows:
        cells = [cell.strip() for cell in row.split("|")[1:-1]]
        if cells[0]:
            controller = cells[0].removesuffix(" (fitted)").replace("non-emotional", "nonemotional").replace(" ", "-")
        for statistic, cell in zip(STATISTICS, cells[2:], strict=True):
            expected = f"{measured.loc[(controller, statistic)][sources[cells[1]]]:.2f}"
            assert cell.replace("−", "-") == expected, f"README's Table 4, {controller} {cells[1]} {statistic}"


def test_the_readme_is_one_screens_essentials():
    # Issue 51: at most 150 lines, none over 120 characters, results within the first 40 lines, one Table 4 and one
    # ledger. A Table 4 is a table whose header names the paper's statistics (emotion ... energy); a ledger is a table
    # whose header starts `| # | claim |`. Counted by header rows, so a second copy of either is seen.
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 150, f"README has {len(lines)} lines"
    assert not [n for n, line in enumerate(lines, 1) if len(line) > 120], "README lines over 120 characters"
    headers = [line for line in lines if line.startswith("| ")]
    table4s = [line for line in headers if "| emotion |" in line and "| energy |" in line]
    ledgers = [line for line in headers if line.startswith("| # | claim |")]
    assert table4s == [README_TABLE4] and len(ledgers) == 1 and ledgers[0].startswith(README_LEDGER)
    assert lines.index(README_TABLE4) < 40 and lines.index("## Results") < 40, "results in the first 40 lines"
    assert "make test" in "\n".join(lines) and "make run" in "\n".join(lines)
    for name, target in _references("\n".join(lines)).items():
        assert (ROOT / target).exists(), f"README's reference [{name}] points to nothing: {target}"


def test_the_readme_gives_the_latest_sweep_benchmark_as_docs_benchmarks_records_it():
    """Issue 50's measure: the README's Speed section gives the sweep's ratio against the commit before the issue, and
    docs/benchmarks.md's latest numbers record that ratio in their `bench_sweep` row, with the rates it comes from."""
    readme = (ROOT / "README.md").read_text()
    speed = readme.split("## Speed", 1)[1].split("\n## ", 1)[0]
    found = re.search(r"a sweep of 16 settings[^;]*?(\d+\.\d+)× the commit before issue 50", speed.replace("\n", " "))
    assert found, "the README's Speed section does not give the sweep's ratio against the commit before issue 50"
    benchmarks = (ROOT / "docs" / "benchmarks.md").read_text()
    latest = benchmarks.split("## Latest numbers", 1)[1].split("**`make bench` of", 2)[1]  # the latest run's section
    row = next((line for line in latest.splitlines() if "(`bench_sweep`)" in line and "sweep of 16" in line), None)
    assert row is not None, "docs/benchmarks.md's latest run has no bench_sweep row"
    ratio = re.search(r"\*\*(\d+\.\d+)×\*\* \(([\d,]+) against ([\d,]+) robot-steps/s", row)
    assert ratio and ratio[1] == found[1], (row, found[1])
    today, before = (int(rate.replace(",", "")) for rate in ratio.groups()[1:])
    assert abs(today / before - float(ratio[1])) < 0.006, "the ratio is not the rates'"
