"""The paper's Table 4 and how far a number of ours is from it, in units of the paper's own confidence interval.

One place for the paper's numbers (SPEC §10): the report prints them beside ours, the fit measures its distance to
the emotional row with them, and the comparison of worlds (`worlds_compared`) gives each cell's error over them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from khepera_emo.runs.periods import STATISTICS

# The paper's Table 4: mean ± 95 % CI (SPEC §10).
_PAPER_ROWS = (  # controller: emotion, events %, energy, collisions %, distance — each (mean, 95 % CI)
    ("emotional", (0.24, 0.01), (0.5, 0.0), (0.63, 0.01), (0.6, 0.3), (1.0, 0.2)),
    ("nonemotional-perception", (0.22, 0.03), (0.5, 0.0), (0.61, 0.03), (1.2, 0.7), (1.0, 0.2)),
    ("nonemotional-reinforcement", (0.22, 0.02), (0.5, 0.0), (0.70, 0.02), (1.6, 1.1), (1.4, 0.1)),
    ("nonemotional-triggering", (0.21, 0.02), (2.9, 0.0), (0.62, 0.04), (1.7, 0.1), (0.9, 0.0)),
    ("nonemotional", (0.21, 0.02), (2.9, 0.0), (0.64, 0.04), (1.4, 0.1), (0.9, 0.0)),
)
PAPER_TABLE4: dict[str, dict[str, tuple[float, float]]] = {
    row[0]: dict(zip(STATISTICS, row[1:], strict=True)) for row in _PAPER_ROWS
}
# Where the paper's CI is printed as 0 (0.5 ± 0.0, 0.9 ± 0.0): half its table's last digit, a CI below it.
FLOORS = {"emotion": 0.005, "events_pct": 0.05, "energy": 0.005, "collisions_pct": 0.05, "distance": 0.05}
# The differences between two of its controllers that the paper names as real (§3.6): the sensation reinforcement's
# energy and distance (0.70 against 0.63, 1.4 against 1.0), and collisions of non-emotional triggering and of the
# non-emotional controller against the emotional one (1.7 and 1.4 against 0.6). Every margin must lie below these.
REAL_DIFFERENCES = {"energy": (0.07,), "distance": (0.4,), "collisions_pct": (1.1, 0.8)}


def scales(controller: str = "emotional") -> dict[str, float]:
    """Each statistic's scale for a controller's row: the paper's 95 % CI, or its floor where the CI is printed 0.

    Raises:
        KeyError: a controller the paper's Table 4 does not have.
    """
    return {s: max(ci, FLOORS[s]) for s, (_, ci) in PAPER_TABLE4[controller].items()}


def resolution(statistic: str) -> float:
    """The smallest difference between two of Table 4's controllers that the table resolves, in a statistic's units.

    It is the half-width of the 95 % CI of a difference between two rows whose CIs are the table's median CI of that
    statistic: √2 × the median over the five rows of its CI (each at least its floor, `FLOORS`). A difference below
    it the paper's 30 trials would as often call nonsignificant as not, so the paper's "no significant difference"
    speaks of differences up to about this size. It is every equivalence and non-inferiority margin of the ledger
    (docs/model.md §10): emotion 0.028, events 0.071 %, energy 0.042, collisions 0.42 %, distance 0.14.

    Raises:
        KeyError: a statistic Table 4 does not have.
    """
    cis = sorted(max(PAPER_TABLE4[c][statistic][1], FLOORS[statistic]) for c in PAPER_TABLE4)
    return math.sqrt(2.0) * cis[len(cis) // 2]


def errors(statistics: Mapping[str, float], controller: str = "emotional") -> dict[str, float]:
    """Each statistic's error over its scale, signed (ours − the paper's): 1 is one of the paper's CIs off."""
    scale, row = scales(controller), PAPER_TABLE4[controller]
    return {s: (statistics[s] - row[s][0]) / scale[s] for s in STATISTICS}


def distance(statistics: Mapping[str, float], controller: str = "emotional") -> float:
    """The root mean square of the five errors over their scales (`errors`): 1 is one CI off on average."""
    values = list(errors(statistics, controller).values())
    return math.sqrt(sum(e * e for e in values) / len(values))
