"""`seeding.fill_uniform` draws what `Generator.random(out=row)` draws and leaves the generators where it does."""

from __future__ import annotations

import numpy as np

from khepera_emo import seeding


def test_fill_uniform_is_generator_random_bit_for_bit():
    compiled, reference = seeding.world_generators(5, range(40)), seeding.world_generators(5, range(40))
    got, expected = np.full((40, 18), np.nan), np.full((40, 18), np.nan)
    rng = np.random.default_rng(0)
    for step in range(50):
        rows = np.arange(40) if step % 3 else np.sort(rng.choice(40, 7, replace=False))  # sometimes a few robots
        seeding.fill_uniform(compiled, rows, got)
        for r in rows:
            reference[r].random(out=expected[r])
        np.testing.assert_array_equal(got, expected, err_msg=f"step {step}")
    assert [g.bit_generator.state for g in compiled] == [g.bit_generator.state for g in reference]
    # The streams go on alike through the Generator's own calls too (a start pose after the noise).
    assert [g.uniform(-1, 1) for g in compiled] == [g.uniform(-1, 1) for g in reference]


def test_other_bit_generators_draw_through_their_own_calls():
    compiled = [np.random.Generator(np.random.Philox(k)) for k in range(3)]
    reference = [np.random.Generator(np.random.Philox(k)) for k in range(3)]
    got, expected = np.empty((3, 5)), np.empty((3, 5))
    seeding.fill_uniform(compiled, np.arange(3), got)
    for r, g in enumerate(reference):
        g.random(out=expected[r])
    np.testing.assert_array_equal(got, expected)
