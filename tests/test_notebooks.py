"""The notebooks run top to bottom on the small test data (jupytext source → nbclient) and write their figures."""

from __future__ import annotations

import pathlib

import conftest_media
import jupytext
import pytest
from nbclient import NotebookClient

small_log = conftest_media.small_log  # shared fixtures (tests/conftest_media.py)
trained_run = conftest_media.trained_run

NOTEBOOKS = pathlib.Path(__file__).resolve().parent.parent / "notebooks"
TIMEOUT_S = 120  # per cell; each notebook runs in well under a minute here


def _execute(name: str, tmp_path: pathlib.Path, monkeypatch, **env: str) -> None:
    """Executes notebooks/<name> in a fresh python3 kernel that inherits `env` (the notebook's inputs)."""
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    notebook = jupytext.read(NOTEBOOKS / name)
    assert not any(cell.get("outputs") for cell in notebook.cells), f"{name} carries outputs"
    client = NotebookClient(
        notebook, timeout=TIMEOUT_S, kernel_name="python3", resources={"metadata": {"path": tmp_path}}
    )
    client.execute()


def test_emotion_traces_notebook_runs_and_writes_its_figures(small_log, tmp_path, monkeypatch):
    figures = tmp_path / "figures"
    _execute("emotion_traces.py", tmp_path, monkeypatch, KHEPERA_LOG=str(small_log.path), KHEPERA_FIGURES=str(figures))
    for name in ("fig2_emotion_response.png", "emotion_traces.png"):
        assert (figures / name).stat().st_size > 10_000, name


def test_learning_curves_notebook_runs_and_writes_its_figure(trained_run, tmp_path, monkeypatch):
    figures = tmp_path / "figures"
    _execute("learning_curves.py", tmp_path, monkeypatch, KHEPERA_RUN=str(trained_run), KHEPERA_FIGURES=str(figures))
    assert (figures / "fig11_learning_curves.png").stat().st_size > 10_000


def test_notebook_names_a_missing_input(tmp_path, monkeypatch):
    from nbclient.exceptions import CellExecutionError

    missing = tmp_path / "absent.mcap"
    with pytest.raises(CellExecutionError, match="absent.mcap does not exist"):
        _execute("emotion_traces.py", tmp_path, monkeypatch, KHEPERA_LOG=str(missing), KHEPERA_FIGURES=str(tmp_path))


def test_inspection_notebook_runs_and_writes_its_figures(trained_run, tmp_path, monkeypatch):
    figures = tmp_path / "figures"
    env = dict(KHEPERA_RUN=str(trained_run), KHEPERA_FIGURES=str(figures))
    _execute("inspection.py", tmp_path, monkeypatch, KHEPERA_INSPECT_STEPS="1500", KHEPERA_INSPECT_ROBOTS="2", **env)
    for name in ("inspect-oracle/inspect_window.png", "inspect-learner/inspect_q.png"):
        assert (figures / name).stat().st_size > 10_000, name
