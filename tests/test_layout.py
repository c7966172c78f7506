"""The package's shape (DESIGN.md): imports run one way, the world knows no minds, replay needs no recorder."""

from __future__ import annotations

import ast
import pathlib

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parent.parent / "khepera_emo"
MODULES = sorted(path.stem for path in PACKAGE.glob("*.py") if path.stem != "__init__")
WORLD_SIDE = ("config", "seeding", "model", "raycast", "world")
AGENT_SIDE = ("emotion", "triggering", "behaviors", "qnetworks", "controller")


def _imports(module: str, top_level_only: bool) -> set[str]:
    """The package modules `module` imports (at module level, or anywhere)."""
    tree = ast.parse((PACKAGE / f"{module}.py").read_text())
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    found = set()
    for node in nodes:
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("khepera_emo"):
            if node.module == "khepera_emo":
                found |= {alias.name for alias in node.names}
            else:
                found.add(node.module.split(".")[1])
        elif isinstance(node, ast.Import):
            found |= {a.name.split(".")[1] for a in node.names if a.name.startswith("khepera_emo.")}
    return found & set(MODULES)


def _closure(module: str, top_level_only: bool = True) -> set[str]:
    seen, todo = set(), [module]
    while todo:
        for imported in _imports(todo.pop(), top_level_only) - seen:
            seen.add(imported)
            todo.append(imported)
    return seen


@pytest.mark.parametrize("top_level_only", [True, False], ids=["module level", "any level"])
def test_imports_have_no_cycle(top_level_only):
    """No module reaches itself through the package's imports — neither at module level nor through imports inside
    functions (a circle hidden in a function is still a circle)."""
    for module in MODULES:
        closure = _closure(module, top_level_only)
        assert module not in closure, f"{module} imports itself through {sorted(closure)}"


@pytest.mark.parametrize("module", WORLD_SIDE)
def test_the_world_side_never_imports_the_agent(module):
    assert not (_closure(module) | _imports(module, top_level_only=False)) & set(AGENT_SIDE)


def test_the_ground_floor_imports_nothing_of_the_package():
    assert _imports("config", top_level_only=False) == set()
    assert _imports("seeding", top_level_only=False) == set()


def test_replay_draws_the_scene_without_the_recorder():
    assert "scene" in _imports("replay", top_level_only=False)
    assert "recording" not in _imports("replay", top_level_only=False)


def test_the_experiment_side_never_steps_through_composer():
    for module in ("world", "trial", "experiment", "controller", "checkpoint", "recording"):
        source = " ".join((PACKAGE / f"{name}.py").read_text() for name in {module, *_closure(module)})
        assert "dm_control import composer" not in source, module


def test_the_readmes_layout_table_matches_the_tree():
    """Every module, subpackage and package folder has its line in the README's layout, and every line names one."""
    readme = (PACKAGE.parent / "README.md").read_text()
    layout = readme[readme.index("## Layout") : readme.index("## Dependencies")]
    listed = {line.split()[0] for line in layout.splitlines() if line.startswith("khepera_emo/")}
    present = {f"khepera_emo/{path.name}" for path in PACKAGE.glob("*.py") if path.stem != "__init__"}
    present |= {f"khepera_emo/{path.name}/" for path in PACKAGE.iterdir() if path.is_dir() and path.name[0] not in "._"}
    assert listed == present, f"README only: {sorted(listed - present)}; tree only: {sorted(present - listed)}"
