"""Table 4 three ways (`analysis/worlds_compared.py`): each cell's error over the paper's CI, the rows a fit saw
apart from those held out, and `report --against` writing it."""

from __future__ import annotations

import dataclasses
import json
import pathlib
import shutil

import numpy as np
import pandas as pd
import pytest

from khepera_emo.analysis import worlds_compared
from khepera_emo.runs.experiment import run_experiment
from khepera_emo.runs.experiment_config import PRESETS
from khepera_emo.runs.paper_table import PAPER_TABLE4, scales
from khepera_emo.runs.periods import STATISTICS


@pytest.fixture(scope="module")
def tiny_experiment(tmp_path_factory) -> pathlib.Path:
    """A finished tiny experiment (the `tiny` preset: one trial of each controller, 1,200 steps)."""
    return run_experiment(dataclasses.replace(PRESETS["tiny"], workers=1), tmp_path_factory.mktemp("runs") / "tiny")


def _table(shift: dict[str, float] | None = None) -> pd.DataFrame:
    """A Table 4 at the paper's means, each controller's statistics moved by `shift` of its scales."""
    rows = []
    for controller, row in PAPER_TABLE4.items():
        scale = scales(controller)
        moved = (shift or {}).get(controller, 0.0)
        rows.append({"controller": controller, **{s: row[s][0] + moved * scale[s] for s in STATISTICS}})
    return pd.DataFrame(rows)


def test_each_error_counts_the_papers_cis_and_only_held_out_rows_are_summarised_as_such():
    at_paper, off = _table(), _table({"emotional": 0.5, "nonemotional": 3.0})
    comparison = worlds_compared.compare([at_paper, off], ["a", "b"], fitted=("emotional",))
    assert len(comparison) == 5 * len(STATISTICS)
    assert np.allclose(comparison["a:error"], 0.0)
    emotional = comparison[comparison.controller == "emotional"]
    assert not emotional.held_out.any() and np.allclose(emotional["b:error"], 0.5)
    assert np.allclose(comparison.loc[comparison.controller == "nonemotional", "b:error"], 3.0)
    table = worlds_compared.summary(comparison, ["a", "b"]).set_index(["run", "part"])
    held = table.loc[("b", "held out")]
    assert held.cells == 20 and held.within_2 == 15 and held.largest == pytest.approx(3.0)
    assert held.rms_error == pytest.approx(np.sqrt(9 * 5 / 20))  # one row of five cells 3 CIs off, of 20
    assert table.loc[("b", "fitted")].cells == 5 and table.loc[("b", "fitted")].within_1 == 5
    text = worlds_compared.markdown(comparison, ["a", "b"])
    assert "| emotional (fitted) | emotion | 0.24 ± 0.01 | 0.24 (+0.0) | 0.245 (+0.5) |" in text


def test_the_compact_table_has_one_row_per_controller_with_the_paper_first():
    at_paper, off = _table(), _table({"emotional": 0.5, "nonemotional": 3.0})
    comparison = worlds_compared.compare([at_paper, off], ["a", "b"], fitted=("emotional",))
    lines = worlds_compared.compact(comparison, ["a", "b"]).splitlines()
    assert lines[0].startswith("| controller (the paper / a / b) | emotion |") and len(lines) == 2 + 5
    # b's emotional row is half a scale off: the collisions' CI of 0.3 moves it by 0.15
    assert lines[2].startswith("| emotional (fitted) | 0.24 / 0.24 / 0.24 | 0.50 / 0.50 / 0.53 | 0.63 / 0.63 / 0.64")
    assert "| 0.60 / 0.60 / 0.75 |" in lines[2]
    assert "| nonemotional | 0.21 / 0.21 / 0.27 |" in lines[-1]  # +3 × its CI of 0.02
    alone = worlds_compared.compare([at_paper[lambda t: t.controller == "emotional"]], ["e"])
    assert "| nonemotional | 0.21 / — |" in worlds_compared.compact(alone, ["e"])


def test_a_run_without_a_controller_has_no_cell_and_labels_are_checked():
    partial = _table()[lambda t: t.controller == "emotional"]
    comparison = worlds_compared.compare([partial], ["only-emotional"])
    assert comparison["only-emotional"].isna().sum() == 20 and comparison.held_out.all()
    assert worlds_compared.summary(comparison, ["only-emotional"]).cells.tolist() == [5]
    assert "| nonemotional | emotion | 0.21 ± 0.02 | — |" in worlds_compared.markdown(comparison, ["only-emotional"])
    with pytest.raises(ValueError, match="labels=\\['x', 'x'\\]"):
        worlds_compared.compare([partial, partial], ["x", "x"])


def test_the_fitted_rows_come_from_the_worlds_that_ran(monkeypatch):
    monkeypatch.setitem(worlds_compared.FITTED_ROWS, "made-up", ("emotional",))
    assert worlds_compared.fitted_rows(["default", "made-up"]) == ("emotional",)
    assert worlds_compared.fitted_rows(["default"]) == ()


def test_contrasts_are_differences_from_the_emotional_row_and_a_common_shift_leaves_them():
    at_paper = _table()
    table = worlds_compared.contrasts([at_paper], ["a"])
    assert set(table.controller) == set(PAPER_TABLE4) - {worlds_compared.REFERENCE}
    assert np.allclose(table["a:error"], 0.0) and worlds_compared.contrasts_rms(table, "a") == (
        0.0,
        4 * len(STATISTICS),
    )
    # Every row moved by the same amount: the levels are off, the differences the paper's claims are about are not.
    shifted = at_paper.assign(**{s: at_paper[s] + 0.1 for s in STATISTICS})
    assert np.allclose(worlds_compared.contrasts([shifted], ["b"])["b:error"], 0.0)
    # One row moved by one combined CI in every statistic: an error of 1 in each of its contrasts.
    off = at_paper.copy()
    row = off.controller == "nonemotional"
    for statistic in STATISTICS:
        scale = table[(table.controller == "nonemotional") & (table.statistic == statistic)].scale.item()
        off.loc[row, statistic] += scale
    moved = worlds_compared.contrasts([off], ["c"])
    assert np.allclose(moved[moved.controller == "nonemotional"]["c:error"], 1.0)
    assert np.allclose(moved[moved.controller != "nonemotional"]["c:error"], 0.0)
    with pytest.raises(ValueError, match="labels"):
        worlds_compared.contrasts([at_paper], ["a", "a"])


def test_report_against_another_run_writes_the_three_way_table(tiny_experiment, tmp_path):
    from khepera_emo.analysis.report import write_report

    here, there = tmp_path / "here", tmp_path / "there"
    shutil.copytree(tiny_experiment, here)
    shutil.copytree(tiny_experiment, there)
    assert worlds_compared.run_world(here) == json.loads((here / "manifest.json").read_text())["config"]["world"]
    text = write_report(here, against=[there])
    assert "## Table 4 three ways (worlds.md)" in text
    written = pd.read_csv(here / "worlds.csv")
    assert np.allclose(written["here (default)"], written["there (default)"], equal_nan=True)
    assert (here / "worlds.md").read_text().startswith("# Table 4 three ways: the paper, here (default), there")
    contrasts = pd.read_csv(here / "contrasts.csv")
    assert np.allclose(contrasts["here (default)"], contrasts["there (default)"], equal_nan=True)
