"""The package's shape as folders (docs/architecture.md): every import runs down the layers, none runs in a
circle, the world knows no minds, replay needs no recorder, and the layout's page has a line for every module.

The layers, from the ground up (a module may import its own layer and the ones listed for it, nothing else):

    ground     config, seeding, worlds                  nothing of the package
    arena/     the world core and its parts             ground
    the agent  the other top-level modules but cli*     ground, arena/ (task.py, the composer door, is one of them)
    runs/      trials, experiments, sweeps, run files   ground, arena/, the agent
    analysis/  claims, reports, inspection              ground, arena/, the agent, runs/
    media/     logs, recording, replay                  ground, arena/, the agent, runs/
    gym/       gymnasium and the SB3 baseline           ground, arena/, the agent, runs/
    cli        cli, cli_media, cli_options, cli_errors  everything

Imports inside functions count: a lazy import is an arrow too. Imports are read with `ast`, so the rules judge the
source, not what happens to be imported when the test runs.

The command line is declarations that call the library: every command of every cli*.py (a function decorated
`@app.command(...)`, or registered with `app.command(...)(function)` as cli_media's are) is at most
`COMMAND_LINES` lines long, from its first decorator to its last line; its rules live in the library's modules.
"""

from __future__ import annotations

import ast
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "khepera_emo"
LAYOUT_DOC = ROOT / "docs" / "architecture.md"
FACE = ""  # the package itself, `khepera_emo/__init__.py`: the public face, for users only

GROUND = ("config", "seeding", "worlds")
CLI = ("cli", "cli_media", "cli_options", "cli_errors")
SUBPACKAGES = ("arena", "runs", "analysis", "media", "gym")
BELOW = {  # the layers each layer may import, besides its own
    "ground": (),
    "arena": ("ground",),
    "agent": ("ground", "arena"),
    "runs": ("ground", "arena", "agent"),
    "analysis": ("ground", "arena", "agent", "runs"),
    "media": ("ground", "arena", "agent", "runs"),
    "gym": ("ground", "arena", "agent", "runs"),
    "cli": ("ground", "arena", "agent", "runs", "analysis", "media", "gym"),
}


def _module_name(path: pathlib.Path) -> str:
    """ "arena.world" for khepera_emo/arena/world.py, "gym" for khepera_emo/gym/__init__.py, "" for the face."""
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


SOURCES = {_module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}
MODULES = sorted(name for name in SOURCES if name != FACE)


def layer(module: str) -> str:
    """The layer a module (dotted, relative to the package) belongs to."""
    head = module.split(".")[0]
    if head in SUBPACKAGES:
        return head
    if module in GROUND:
        return "ground"
    return "cli" if module in CLI else "agent"


def unit(module: str) -> str:
    """What the package-level circle check joins: a subpackage as a whole, a top-level module by itself."""
    head = module.split(".")[0]
    return head if head in SUBPACKAGES else module


def imports(source: str, modules: set[str] | list[str], top_level_only: bool = False) -> set[str]:
    """The package modules a module's source imports (relative to the package: "runs.trial"; FACE for a name taken
    from the package itself, e.g. `from khepera_emo import make_env`; "?relative" for a relative import).

    Args:
        source: the module's Python source.
        modules: every module of the package (dotted, relative), to tell `from a.b import c` (module c) from
            `from a.b import name`.
        top_level_only: only the imports the module runs when it is imported (its body, not its functions).
    """
    tree = ast.parse(source)
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    known = set(modules)
    found = set()
    for node in nodes:
        if isinstance(node, ast.ImportFrom):
            if node.level:
                found.add("?relative")
                continue
            if node.module != "khepera_emo" and not (node.module or "").startswith("khepera_emo."):
                continue
            base = node.module.removeprefix("khepera_emo").removeprefix(".")
            for alias in node.names:
                whole = f"{base}.{alias.name}" if base else alias.name
                found.add(whole if whole in known else base)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == "khepera_emo" or alias.name.startswith("khepera_emo."):
                    found.add(alias.name.removeprefix("khepera_emo").removeprefix("."))
    return found


def _imports(module: str, top_level_only: bool = False) -> set[str]:
    return imports(SOURCES[module].read_text(), MODULES, top_level_only)


def violations(module: str, imported: set[str]) -> list[str]:
    """The imports of `module` that run up or across the layers (or are not the package's modules)."""
    allowed = {layer(module), *BELOW[layer(module)]}
    bad = []
    for target in sorted(imported):
        if target == FACE:
            bad.append(f"{module} imports from the public face (khepera_emo/__init__.py): import the owning module")
        elif target not in MODULES:
            bad.append(f"{module} imports {target!r}, not a module of the package (absolute imports only)")
        elif layer(target) not in allowed:
            bad.append(f"{module} ({layer(module)}) imports {target} ({layer(target)})")
    return bad


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A circle in a directed graph (node -> nodes it imports), as [a, b, …, a], or None; self-loops ignored."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt == node:
                continue
            if state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state and (cycle := visit(start)):
            return cycle
    return None


COMMAND_LINES = 60  # the most lines a command may take, from its first decorator to its last line


def _is_command(node: ast.expr) -> bool:
    """Whether an expression is `<app>.command` or `<app>.command(...)`."""
    if isinstance(node, ast.Call):
        node = node.func
    return isinstance(node, ast.Attribute) and node.attr == "command"


def command_lines(source: str) -> dict[str, int]:
    """The commands a cli module's source declares, each with its length in lines (from its first decorator to its
    last line): the functions decorated `@<app>.command(...)` (or `@<app>.command`) and those registered with
    `<app>.command(...)(function)`."""
    tree = ast.parse(source)
    registered = {
        argument.id
        for node in ast.walk(tree)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Call) and _is_command(node.func)
        for argument in node.args
        if isinstance(argument, ast.Name)
    }
    found = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and (
            node.name in registered or any(_is_command(d) for d in node.decorator_list)
        ):
            first = min([d.lineno for d in node.decorator_list] + [node.lineno])
            found[node.name] = node.end_lineno - first + 1
    return found


# --- the rule checker can fail ------------------------------------------------------------------------------------


def test_the_checker_flags_a_bad_import_and_a_circle():
    """The rules are only as good as their checker: a synthetic upward import, lazy or not, is flagged, and so is a
    synthetic circle; a good import is not."""
    lazy_mind = "import numpy\n\ndef step():\n    from khepera_emo.controller import Coordinator\n"
    assert imports(lazy_mind, MODULES, top_level_only=True) == set()
    assert imports(lazy_mind, MODULES) == {"controller"}
    assert violations("arena.world", imports(lazy_mind, MODULES)) == ["arena.world (arena) imports controller (agent)"]
    runner = "from khepera_emo.runs import results\nfrom khepera_emo.runs.trial import control_step\n"
    assert violations("controller", imports(runner, MODULES)) == [
        "controller (agent) imports runs.results (runs)",
        "controller (agent) imports runs.trial (runs)",
    ]
    assert violations("analysis.report", imports("from khepera_emo import cli_media\n", MODULES)) == [
        "analysis.report (analysis) imports cli_media (cli)"
    ]
    assert violations("runs.trial", imports("from khepera_emo import make_env\n", MODULES))[0].startswith(
        "runs.trial imports from the public face"
    )
    assert violations("runs.trial", imports("from . import periods\n", MODULES))
    assert violations("runs.trial", imports("from khepera_emo.arena.world import BatchedWorld\n", MODULES)) == []
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"d"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "a"}, "b": set()}) is None


def test_the_command_counter_finds_every_way_of_declaring_a_command():
    """Decorated with or without a call, or registered by a call: each is found, and counted from its first
    decorator; a function that is neither is not a command."""
    source = (
        "@app.command(short_help='a')\n@other\ndef a(\n    n: int = 1,\n) -> None:\n    pass\n\n\n"
        "@app.command\ndef b():\n    pass\n\n\ndef c():\n    pass\n\n\ndef helper():\n    pass\n\n\n"
        "app.command(short_help='c')(c)\n"
    )
    assert command_lines(source) == {"a": 6, "b": 3, "c": 2}


# --- the rules ----------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(BELOW))
def test_every_import_runs_down_the_layers(name):
    """Each layer imports only itself and the layers below it (table in the module docstring), lazily or not: the
    arena knows no minds; the agent imports nothing of runs/, analysis/, media/, gym/ or the cli; analysis/ never
    imports the cli."""
    bad = [v for module in MODULES if layer(module) == name for v in violations(module, _imports(module))]
    assert not bad, "\n".join(bad)


def test_every_layer_has_its_modules():
    """The table is not vacuous: every layer holds modules, and the fixed ones are where the design card puts them."""
    assert {layer(module) for module in MODULES} == set(BELOW)
    for module in ("task", "emotion", "controller"):
        assert (PACKAGE / f"{module}.py").is_file() and layer(module) == "agent", module


@pytest.mark.parametrize("top_level_only", [True, False], ids=["module level", "any level"])
def test_no_module_imports_itself_through_a_circle(top_level_only):
    """No module reaches itself through the package's imports — neither at module level nor through imports inside
    functions (a circle hidden in a function is still a circle)."""
    graph = {module: _imports(module, top_level_only) for module in MODULES}
    assert find_cycle(graph) is None, " -> ".join(find_cycle(graph))


@pytest.mark.parametrize("of", [unit, layer], ids=["package level", "layer level"])
def test_no_package_imports_itself_through_a_circle(of):
    """Nor at the level of folders: a subpackage taken whole (or a layer) never imports something that imports it."""
    graph: dict[str, set[str]] = {}
    for module in MODULES:
        graph.setdefault(of(module), set()).update(of(t) for t in _imports(module) if t in MODULES)
    assert find_cycle(graph) is None, " -> ".join(find_cycle(graph))


def test_the_ground_floor_imports_nothing_of_the_package():
    for module in GROUND:
        assert _imports(module) == set(), module


def test_the_public_face_imports_nothing_when_imported():
    """`import khepera_emo` runs no import of the package (its names are looked up on first use)."""
    assert imports(SOURCES[FACE].read_text(), MODULES) == set()


def test_replay_draws_the_scene_without_the_recorder():
    assert "media.scene" in _imports("media.replay")
    assert "media.recording" not in _imports("media.replay")


def test_the_experiment_side_never_steps_through_composer():
    """Only task.py (the composer door, and the gym doors over it) imports dm_control.composer; the experiment side
    never reaches it, lazily or not."""
    for module in ("arena.world", "runs.trial", "runs.experiment", "controller", "runs.checkpoint", "media.recording"):
        reached, todo = {module}, [module]
        while todo:
            for imported in _imports(todo.pop()) & set(MODULES) - reached:
                reached.add(imported)
                todo.append(imported)
        assert not [m for m in reached if "dm_control import composer" in SOURCES[m].read_text()], module


def test_the_layout_page_has_a_line_for_every_module_and_folder():
    """docs/architecture.md's tree names every module, the public face and every folder, and nothing else."""
    text = LAYOUT_DOC.read_text()
    tree = text[text.index("## The tree") : text.index("## The layers")]
    listed = {line.split()[0] for line in tree.splitlines() if line.startswith("khepera_emo/")}
    present = {"khepera_emo/__init__.py"}
    for path in PACKAGE.rglob("*"):
        relative = path.relative_to(PACKAGE.parent).as_posix()
        if "__pycache__" in path.parts:
            continue
        if path.is_dir():
            present.add(relative + "/")
        elif path.suffix == ".py" and path.name != "__init__.py":
            present.add(relative)
    assert listed == present, f"page only: {sorted(listed - present)}; tree only: {sorted(present - listed)}"


def _parameters(function: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """A function's parameters, `self` and `cls` not counted, `*args` and `**kwargs` one each."""
    arguments = function.args
    names = [a.arg for a in (*arguments.posonlyargs, *arguments.args)]
    count = len(names) + len(arguments.kwonlyargs) + (arguments.vararg is not None) + (arguments.kwarg is not None)
    return count - (bool(names) and names[0] in ("self", "cls"))


def _compiled(function: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    """Whether a function is a numba kernel (`@numba.njit(...)`)."""
    return any("njit" in ast.unparse(decorator) for decorator in function.decorator_list)


def test_no_function_takes_more_than_ten_parameters():
    """A function with more than 10 parameters is a setup or a record waiting to be named (`run_setup.Setup`,
    `BaselineSettings`, the kernels' parameter records). The compiled kernels take their state arrays one by one, and
    the CLI's command declarations take an option each: those are left out."""
    offenders = []
    for module in MODULES:
        if layer(module) == "cli":
            continue
        for node in ast.walk(ast.parse(SOURCES[module].read_text())):
            is_function = isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            if is_function and not _compiled(node) and _parameters(node) > 10:
                offenders.append(f"{module}.{node.name} ({_parameters(node)})")
    assert not offenders, f"more than 10 parameters: {offenders}"


def test_the_four_configs_travel_as_one_setup():
    """No call passes two or more of the four configs as keywords (`world_config=…, emotion_config=…`): the package
    passes a `run_setup.Setup`, or the one config a callee needs."""
    keywords = {"world_config", "emotion_config", "controller_config", "behaviour_config"}
    offenders = []
    for module in [*MODULES, FACE]:
        for node in ast.walk(ast.parse(SOURCES[module].read_text())):
            if isinstance(node, ast.Call) and len({k.arg for k in node.keywords} & keywords) >= 2:
                offenders.append(f"{module}:{node.lineno}")
    assert not offenders, f"configs passed as keywords: {offenders}"


def test_every_command_is_declarations_that_call_the_library():
    """No command of the command line is over COMMAND_LINES lines: what is longer holds rules that belong in the
    library. The count covers every command the app registers (cli_media's too), so none escapes it."""
    lengths = {
        f"{path.name}: {name}": count
        for path in sorted(PACKAGE.glob("cli*.py"))
        for name, count in command_lines(path.read_text()).items()
    }
    from khepera_emo.cli import app

    assert {key.split(": ")[1] for key in lengths} == {info.callback.__name__ for info in app.registered_commands}
    over = {key: count for key, count in lengths.items() if count > COMMAND_LINES}
    assert not over, f"over {COMMAND_LINES} lines: " + ", ".join(f"{key} ({count})" for key, count in over.items())


def test_the_old_names_are_gone():
    """Issue 51's renames: behaviors.py → behaviours.py (one spelling of behaviour), controllers.py →
    compared_controllers.py, usage.py → cli_errors.py. No module has an old name, and no code or doc names one
    (the CHANGELOG and the superseded runs keep their history)."""
    import re

    assert not {"behaviors", "controllers", "usage"} & set(SOURCES), "a module with an old name"
    old = re.compile(r"behavior|khepera_emo[./](?:controllers|usage)\b")
    texts = [*PACKAGE.rglob("*.py"), *(ROOT / "tests").glob("*.py"), *(ROOT / "docs").glob("*.md"), ROOT / "README.md"]
    texts += [p for p in (ROOT / "results").rglob("README.md") if "superseded" not in p.parts]
    named = [str(p.relative_to(ROOT)) for p in texts if p.name != "test_layout.py" and old.search(p.read_text())]
    assert not named, f"old names in {named}"


def test_the_worker_pool_exists_once():
    """Issue 50: one worker pool for every long run. Only `runs/pool.py` starts processes or Ray tasks (the experiment,
    the fit and the baseline each had their own)."""
    starts = re.compile(r"ProcessPoolExecutor|multiprocessing|ray\.remote|ray\.init\(")
    pools = sorted(module for module, path in SOURCES.items() if starts.search(path.read_text()))
    assert pools == ["runs.pool"], pools


def test_each_compiled_kernel_takes_the_configs_constants_as_a_record():
    """Issue 50: a config's constant reaches a compiled kernel one way, inside its record (`WindowParams`,
    `AdvanceParams`, `SensationParams`, `SensorParams`, `DetectorParams`, a tuning's arrays), never as a parameter of
    its own. `energy_spent` is the one formula the world's step and the scripted budgets share, of two numbers or
    arrays; `temperature` as a kernel's parameter is the robots' temperature, not the controller's."""
    import dataclasses

    from khepera_emo.run_setup import SECTION_CLASSES

    fields = {f.name for config in SECTION_CLASSES.values() for f in dataclasses.fields(config)} - {"temperature"}
    bare = []
    for module in MODULES:
        for node in ast.walk(ast.parse(SOURCES[module].read_text())):
            if isinstance(node, ast.FunctionDef) and _compiled(node) and node.name != "energy_spent":
                bare += [f"{module}.{node.name}({a.arg})" for a in node.args.args if a.arg in fields]
    assert not bare, f"config constants passed to kernels bare: {bare}"
