"""The ledger's margins come from the paper's Table 4 by one rule (docs/model.md §10): each statistic's is √2 × the
median of its five rows' 95 % CIs (floored where printed 0.0), and each lies below every difference of that statistic
that the paper names as real."""

from __future__ import annotations

import math

import pytest

from khepera_emo.runs import paper_table
from khepera_emo.runs.periods import STATISTICS
from khepera_emo.runs.sweep import Margins


@pytest.mark.parametrize(
    ("statistic", "expected"),
    [("emotion", 0.02), ("events_pct", 0.05), ("energy", 0.03), ("collisions_pct", 0.3), ("distance", 0.1)],
)
def test_resolution_is_root_two_times_the_median_ci(statistic, expected):
    # The medians read off Table 4 by hand: emotion .01 .03 .02 .02 .02; events all 0.0 (floor .05); energy
    # .01 .03 .02 .04 .04; collisions .3 .7 1.1 .1 .1; distance .2 .2 .1 .0(.05) .0(.05).
    assert paper_table.resolution(statistic) == pytest.approx(math.sqrt(2) * expected)


def test_every_margin_lies_below_every_difference_the_paper_calls_real():
    for statistic, differences in paper_table.REAL_DIFFERENCES.items():
        assert paper_table.resolution(statistic) < min(differences), statistic
    assert set(paper_table.REAL_DIFFERENCES) <= set(STATISTICS)


def test_the_default_margins_are_the_rule():
    margins = Margins()
    assert margins.same_emotion == paper_table.resolution("emotion")
    assert margins.same_energy == margins.energy == paper_table.resolution("energy")
    assert margins.same_collisions == paper_table.resolution("collisions_pct")
    assert margins.same_events == paper_table.resolution("events_pct")
