"""The public face (`khepera_emo/__init__.py`): the names a user's snippet needs, whichever folder owns them, looked
up on first use so that `import khepera_emo` stays light."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

import khepera_emo

NEEDED = (
    "make_env",
    "BatchedWorld",
    "EmotionModel",
    "Coordinator",
    "run_experiment",
    "ExperimentConfig",
    "PRESETS",
    "write_report",
    "learner_config",
    "LEARNERS",
)


def test_the_snippets_names_are_public():
    assert set(NEEDED) <= set(khepera_emo.__all__)
    assert set(khepera_emo.__all__) <= set(dir(khepera_emo))


@pytest.mark.parametrize("name", khepera_emo.__all__)
def test_each_public_name_is_its_owners_object(name):
    owner = importlib.import_module(khepera_emo._PUBLIC[name])
    assert getattr(khepera_emo, name) is getattr(owner, name)
    assert owner.__name__.startswith("khepera_emo.")


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="has no attribute 'make_envs'"):
        khepera_emo.make_envs  # noqa: B018


@pytest.mark.parametrize(
    "statement", ["import khepera_emo", "import khepera_emo.config", "import khepera_emo.cli_errors"]
)
def test_importing_the_package_or_its_ground_imports_neither_torch_nor_mujoco(statement):
    check = f"{statement}, sys; heavy = {{'torch', 'mujoco', 'dm_control'}} & set(sys.modules); assert not heavy, heavy"
    done = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
