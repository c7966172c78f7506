"""The report modules of the committed studies rewrite their committed files byte for byte.

Each runs as its command line does, from the repository's root on the runs committed under results/ (every input it
reads is committed), into a temporary directory; its output must equal the file the study committed.
"""

from __future__ import annotations

import pathlib

import pytest

from khepera_emo.analysis import drift_compared, learners_compared, table4_gap_summary

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _at_the_root(monkeypatch):
    # The reports name the runs as the command line gives them (relative to the root, by default).
    monkeypatch.chdir(ROOT)


def test_learners_compared_rewrites_paper_v2s_compare_md(tmp_path):
    learners_compared.main(["results/paper", "results/paper-v2", "--out", str(tmp_path / "compare.md")])
    assert (tmp_path / "compare.md").read_bytes() == (ROOT / "results/paper-v2/compare.md").read_bytes()


def test_drift_compared_rewrites_both_of_the_drift_studys_files(tmp_path):
    drift_compared.main(["results/drift-study", "results/paper-v2", "--out", str(tmp_path)])
    for name in ("compare.md", "compare-perception.md"):
        assert (tmp_path / name).read_bytes() == (ROOT / "results/drift-study" / name).read_bytes(), name


def test_table4_gap_summary_rewrites_the_sweeps_summary_md(tmp_path):
    table4_gap_summary.main(["results/table4-gap", "--out", str(tmp_path / "summary.md")])
    assert (tmp_path / "summary.md").read_bytes() == (ROOT / "results/table4-gap/summary.md").read_bytes()


def test_learner_gap_rewrites_the_studys_table_of_arms(tmp_path):
    from khepera_emo.analysis import learner_gap

    learner_gap.main(["results/learner-gap", "--out", str(tmp_path / "table.md")])
    assert (tmp_path / "table.md").read_bytes() == (ROOT / "results/learner-gap/table.md").read_bytes()


def test_every_arm_of_the_learner_gap_study_runs_at_the_issues_scale():
    """Issue 52's scale: each arm's learner and random ≥ 6 trials × 1,000,000 steps; Stable-Baselines3 on
    Coordinate-v0 ≥ 10 × 1,000,000 in both worlds; PPO at the wheels ≥ 5 trials, each of the three rewards."""
    import json

    arms = sorted(p.parent for p in (ROOT / "results/learner-gap").glob("*/*/periods.csv"))
    wheels = set()
    for arm in arms:
        manifest = json.loads((arm / "manifest.json").read_text())
        settings = manifest.get("config") or manifest["settings"]
        if settings.get("level") == "wheels":
            assert settings["trials"] >= 5, arm
            wheels.add(settings["reinforcement"])
        elif "algo" in settings:
            assert settings["trials"] >= 10 and settings["steps"] >= 1_000_000, arm
        else:
            assert settings["trials"] >= 6 and settings["steps"] >= 1_000_000, arm
    assert wheels == {"emotion", "sensation", "homeostatic"}
    for world in ("default", "paper-fit"):
        assert {"sb3-dqn", "sb3-ppo", "today"} <= {a.name for a in arms if a.parent.name == world}, world
