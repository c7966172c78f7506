"""The learner-gap study's table (analysis/learner_gap.py) on small made-up arms: statistics and the gap's share."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from khepera_emo.analysis import learner_gap


def _arm(directory, energy: dict[str, list[float]], deaths: float, period: int = 1000, baseline: bool = False) -> None:
    """An arm's run directory: two periods per trial, the last half holding the given energies."""
    directory.mkdir(parents=True)
    rows = []
    for controller, values in energy.items():
        for trial, value in enumerate(values):
            for period_index, e in ((1, 0.0), (2, value)):
                rows.append(
                    {
                        "controller": controller,
                        "trial": trial,
                        "period": period_index,
                        "emotion": 0.1,
                        "events_pct": 1.0,
                        "energy": e,
                        "collisions_pct": 2.0,
                        "distance": 2.0,
                        "deaths": deaths,
                    }
                )
    pd.DataFrame(rows).to_csv(directory / "periods.csv", index=False)
    manifest = {"kind": "baseline", "settings": {"period": period}} if baseline else {"config": {"period": period}}
    (directory / "manifest.json").write_text(json.dumps(manifest))


def _oracle(directory, energy: float, deaths: float, emotion: float | None = None) -> None:
    directory.mkdir(parents=True)
    budget = {"robots": 30, "steps": 4000, "energy_by_period": [0.0, energy], "deaths_by_period": [9.0, deaths]}
    if emotion is not None:
        budget["emotion_by_period"] = [-1.0, emotion]
    (directory / "budget.json").write_text(json.dumps({"budgets": {"oracle": budget}}))


def test_each_arm_shows_its_statistics_and_its_share_of_todays_gap(tmp_path):
    world = tmp_path / "default"
    _arm(world / "today", {"emotional": [0.5, 0.6], "random": [0.4, 0.5]}, deaths=0.1)  # 10 per 100,000
    _arm(world / "store", {"emotional": [0.65, 0.75], "random": [0.4, 0.5]}, deaths=0.05)
    _oracle(world / "oracle-today", energy=0.85, deaths=0.0, emotion=0.2)
    table = learner_gap.gap_table(world)
    assert list(table["arm"]) == ["today", "today", "store", "store"]
    assert table.iloc[0]["oracle_emotion"] == pytest.approx(0.2)  # its last half
    learner = table[(table["arm"] == "store") & (table["controller"] == "emotional")].iloc[0]
    assert learner["energy"] == pytest.approx(0.70)
    assert learner["energy_ci"] == pytest.approx(12.706 * np.std([0.65, 0.75], ddof=1) / np.sqrt(2), rel=1e-3)
    assert learner["deaths_per_100k"] == pytest.approx(5.0)
    assert learner["share_energy"] == pytest.approx((0.70 - 0.55) / (0.85 - 0.55))  # half of today's gap
    assert learner["share_deaths_per_100k"] == pytest.approx(0.5)
    assert np.isnan(learner["oracle_energy"])  # its own oracle has not run
    text = learner_gap.gap_markdown(table, "default")
    assert "| store | emotional | 2 | 0.700 ± " in text and "+0.50 / +0.50" in text


def test_a_modern_learner_is_an_arm_with_its_share(tmp_path):
    world = tmp_path / "default"
    _arm(world / "today", {"emotional": [0.5, 0.6], "random": [0.4, 0.5]}, deaths=0.1)
    _arm(world / "sb3-dqn", {"sb3-dqn": [0.6, 0.8]}, deaths=0.2, period=2000, baseline=True)
    _oracle(world / "oracle-today", energy=0.85, deaths=0.0)
    table = learner_gap.gap_table(world)
    dqn = table[table["controller"] == "sb3-dqn"].iloc[0]
    assert dqn["deaths_per_100k"] == pytest.approx(10.0)  # 0.2 a period of 2,000 steps
    assert dqn["share_energy"] == pytest.approx((0.70 - 0.55) / (0.85 - 0.55))
    assert np.isnan(table[table["controller"] == "random"].iloc[0].get("share_energy", np.nan))
    assert "| sb3-dqn | sb3-dqn | 2 | 0.700 ± " in learner_gap.gap_markdown(table, "default")
