"""Does the emotional controller learn the task? (issue 9): emotional against the random coordinator, fixed seeds.

The random coordinator (`controllers.CONTROLLERS["random"]`) selects at the same emotional triggers, uniformly at
random; a controller that learned to feed keeps more energy and dies less often over the last half of its trials.
The committed measurement at a larger scale is `results/learning-500k/` (README, "Does it learn?").
"""

from __future__ import annotations

import pytest

from khepera_emo.periods import last_half
from khepera_emo.trial import run_batch


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="does not hold yet (issue 9): on these seeds the last-half energy is 0.4991 (emotional) against 0.4998 "
    "(random), deaths 1.40 against 1.55 per period; results/learning-500k/ measures it at 10 trials × 500,000 steps",
)
def test_the_emotional_controller_keeps_more_energy_and_dies_less_than_random():
    trials = 4
    result = run_batch(["emotional"] * trials + ["random"] * trials, steps=100_000, period=10_000, seed=21)
    per_trial = last_half(result.periods).groupby("controller")[["energy", "deaths"]].mean()
    emotional, random = per_trial.loc["emotional"], per_trial.loc["random"]
    assert emotional["energy"] > random["energy"]
    assert emotional["deaths"] < random["deaths"]
