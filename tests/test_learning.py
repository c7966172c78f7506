"""Does the emotional controller learn its objective? Emotional against the random coordinator at the same triggers,
on fixed seeds, at a scale CI affords (6 + 6 trials × 200,000 steps, one core for a few minutes each).

The random coordinator (`compared_controllers.CONTROLLERS["random"]`) selects at the same emotional triggers,
uniformly at random. A controller that learned what the paper's reinforcement rewards is happier (the emotion
statistic, the paper's "good measure of its overall performance", §3.5) and keeps more energy over the last half
of its trials.
The default learner ("linear-replay") does; the paper-literal learner does not (docs/results.md: `results/paper/`,
`results/superseded/quick-both/`), which the second test records as an expected failure with its measured numbers.

Measured on these seeds on the 2-core AMD EPYC, 2026-12-18 (last half, mean over 6 trials; ≈ 170 s each on one core):

| learner | emotion, emotional (random) | energy, emotional (random) | deaths per 10,000 steps |
|---|---|---|---|
| linear-replay | +0.010 (−0.076) | 0.524 (0.487) | 1.08 (1.48) |
| paper-literal | −0.035 (−0.048) | 0.491 (0.499) | 1.50 (1.53) |
"""

from __future__ import annotations

import pytest

from khepera_emo.config import DEFAULT_LEARNER, LITERAL_LEARNER, learner_config
from khepera_emo.run_setup import Setup
from khepera_emo.runs.periods import last_half
from khepera_emo.runs.trial import run_batch

TRIALS, STEPS, PERIOD, SEED = 6, 200_000, 10_000, 21


def _last_half(learner: str):
    controllers = ["emotional"] * TRIALS + ["random"] * TRIALS
    robots = [k for k in range(TRIALS)] + [500_000 + k for k in range(TRIALS)]  # random's stream block (id 5)
    result = run_batch(controllers, STEPS, PERIOD, SEED, robots=robots, setup=Setup(controller=learner_config(learner)))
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
    reason="the paper-literal learner does not learn (its tanh output saturates at Q ≈ -1): on these seeds its energy "
    "is 0.491 against random's 0.499 (the module docstring); results/paper/ ends at random's energy",
)
def test_the_paper_literal_learner_is_happier_and_keeps_more_energy_than_random():
    means = _last_half(LITERAL_LEARNER)
    emotional, random = means.loc["emotional"], means.loc["random"]
    assert emotional["emotion"] > random["emotion"], means
    assert emotional["energy"] > random["energy"], means
