"""Does the emotional controller learn its objective? Emotional against the random coordinator at the same triggers,
on fixed seeds, at a scale CI affords (6 + 6 trials × 200,000 steps, one core for a few minutes each).

The random coordinator (`controllers.CONTROLLERS["random"]`) selects at the same emotional triggers, uniformly at
random. A controller that learned what the paper's reinforcement rewards is happier (the emotion statistic, the
paper's "good measure of its overall performance", §3.5) and keeps more energy over the last half of its trials.
The default learner ("linear-replay") does; the paper-literal learner does not (docs/results.md: `results/paper/`,
`results/quick-both/`), which the second test records as an expected failure with its measured numbers.
"""

from __future__ import annotations

import pytest

from khepera_emo.config import DEFAULT_LEARNER, LITERAL_LEARNER, learner_config
from khepera_emo.runs.periods import last_half
from khepera_emo.runs.trial import run_batch

TRIALS, STEPS, PERIOD, SEED = 6, 200_000, 10_000, 21


def _last_half(learner: str):
    controllers = ["emotional"] * TRIALS + ["random"] * TRIALS
    robots = [k for k in range(TRIALS)] + [500_000 + k for k in range(TRIALS)]  # random's stream block (id 5)
    result = run_batch(controllers, STEPS, PERIOD, SEED, robots=robots, controller_config=learner_config(learner))
    return last_half(result.periods).groupby("controller")[["emotion", "energy", "deaths"]].mean()


@pytest.mark.slow
def test_the_default_learner_is_happier_and_keeps_more_energy_than_random():
    means = _last_half(DEFAULT_LEARNER)
    emotional, random = means.loc["emotional"], means.loc["random"]
    assert emotional["emotion"] > random["emotion"], means
    assert emotional["energy"] > random["energy"], means


# Bits differ between kinds of processor (tests/data/README.md), so on another kind the literal learner may pass by
# chance: the expected failure is not strict.
@pytest.mark.slow
@pytest.mark.xfail(
    strict=False,
    reason="the paper-literal learner does not learn (its tanh output saturates at Q ≈ -1, so every choice looks "
    "alike): results/paper/ ends at random's energy; on these seeds, measured on the AMD EPYC, see the module "
    "docstring",
)
def test_the_paper_literal_learner_is_happier_and_keeps_more_energy_than_random():
    means = _last_half(LITERAL_LEARNER)
    emotional, random = means.loc["emotional"], means.loc["random"]
    assert emotional["emotion"] > random["emotion"] + 0.02, means
    assert emotional["energy"] > random["energy"] + 0.02, means
