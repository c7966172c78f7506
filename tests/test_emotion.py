"""Tests of the emotion model, the reinforcement functions and the event detector (SPEC §4, §5, §8)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from khepera_emo import config
from khepera_emo.config import LITERAL_LEARNER, ControllerConfig, EmotionConfig, learner_config
from khepera_emo.emotion import (
    EMOTIONS,
    FEELINGS,
    EmotionModel,
    emotion_reinforcement,
    sensation_reinforcement,
    truncated_emotions,
)
from khepera_emo.triggering import EventDetector, TriggerCause

TOL = 1e-12


def paper_detector(*args, config: ControllerConfig | None = None, **overrides) -> EventDetector:
    """An EventDetector as SPEC §8 writes it (the paper-literal learner: test (b) from the step after a trigger), or
    with `config`; keyword overrides on top. The default learner's minimum record is tested in test_learner_choices."""
    return EventDetector(*args, config=config or learner_config(LITERAL_LEARNER), **overrides)


def close(actual, expected) -> None:
    np.testing.assert_allclose(np.asarray(actual, dtype=float), np.asarray(expected, dtype=float), rtol=0, atol=TOL)


# ----------------------------------------------------------------------------------------------------------
# Names and defaults


def test_names_in_spec_order():
    assert EMOTIONS == ("happiness", "sadness", "fear", "anger")
    assert FEELINGS == (
        "hunger",
        "pain",
        "restlessness",
        "temperature",
        "eating",
        "smell",
        "warmth",
        "proximity",
    )
    assert EMOTIONS == config.EMOTION_NAMES and FEELINGS == config.FEELING_NAMES


def test_default_model_is_table1_and_table2():
    m = EmotionModel()
    assert m.config == EmotionConfig()
    assert (m.n_emotions, m.n_feelings) == (4, 8)
    close(m.dependencies, config.TABLE2_DEPENDENCIES)
    close(m.bias, config.TABLE2_BIAS)
    close(m.valence, [1, -1, -1, -1])
    assert (m.config.ith_a, m.config.ith_s, m.config.c_h) == (0.2, 0.2, 0.9)
    assert (m.config.eta_up, m.config.eta_dn) == (0.98, 0.996)


# ----------------------------------------------------------------------------------------------------------
# Hand-computed steps


def test_three_steps_by_hand():
    """A 2-emotion, 2-feeling model whose three steps cover η_up and η_dn, both clamps, Ith_a and neutral."""
    m = EmotionModel(
        dependencies=[[0.5, -0.25], [0.125, 0.75]],
        bias=[0.1, -0.05],
        c_h=0.5,
        eta_up=0.5,
        eta_dn=0.75,
        valence=[1, -1],
    )  # ith_a = ith_s = 0.2 (Table 1)

    # Step 1, S = (1, 0). I^0 = 0, so no emotion drives: A = 0; |0| > |H^0| = 0 is false, so η = η_dn.
    s = m.step([1.0, 0.0])
    close(s.drive, [0.0, 0.0])
    close(s.gain, [0.75, 0.75])
    close(s.hormones, [0.0, 0.0])  # H^1 = 0
    close(s.feelings, [1.0, 0.0])  # I_f = Th(0.5·0 + S)
    # I_e0 = 0.1 + 0.5·1 − 0.25·0 = 0.6;  I_e1 = −0.05 + 0.125·1 + 0.75·0 = 0.075
    close(s.intensities, [0.6, 0.075])
    assert s.dominant == 0 and s.step == 1

    # Step 2, S = (0, 1). Only e0 (0.6 > 0.2) drives: A = 0.6·(0.5, −0.25) = (0.3, −0.15).
    s = m.step([0.0, 1.0])
    close(s.drive, [0.3, -0.15])
    close(s.gain, [0.5, 0.5])  # |0.3| > 0, |−0.15| > 0 → η_up
    close(s.hormones, [0.15, -0.075])  # 0.5·0 + 0.5·A
    close(s.feelings, [0.075, 0.9625])  # 0.5·0.15 + 0 = 0.075;  0.5·(−0.075) + 1 = 0.9625
    # I_e0 = 0.1 + 0.5·0.075 − 0.25·0.9625 = 0.1 + 0.0375 − 0.240625 = −0.103125 → 0
    # I_e1 = −0.05 + 0.125·0.075 + 0.75·0.9625 = −0.05 + 0.009375 + 0.721875 = 0.68125
    close(s.intensities, [0.0, 0.68125])
    assert s.dominant == 1 and s.step == 2

    # Step 3, S = (0, 0). Only e1 (0.68125) drives: A = 0.68125·(0.125, 0.75) = (0.08515625, 0.5109375).
    s = m.step([0.0, 0.0])
    close(s.drive, [0.08515625, 0.5109375])
    close(s.gain, [0.75, 0.5])  # |0.08515625| > |0.15| is false → η_dn;  |0.5109375| > |−0.075| → η_up
    # H0 = 0.75·0.15 + 0.25·0.08515625 = 0.1125 + 0.0212890625 = 0.1337890625
    # H1 = 0.5·(−0.075) + 0.5·0.5109375 = −0.0375 + 0.25546875 = 0.21796875
    close(s.hormones, [0.1337890625, 0.21796875])
    close(s.feelings, [0.06689453125, 0.108984375])  # 0.5·H + 0
    # I_e0 = 0.1 + 0.5·0.06689453125 − 0.25·0.108984375 = 0.1 + 0.033447265625 − 0.02724609375
    # I_e1 = −0.05 + 0.125·0.06689453125 + 0.75·0.108984375 = −0.05 + 0.00836181640625 + 0.08173828125
    close(s.intensities, [0.106201171875, 0.04010009765625])
    assert s.dominant == -1 and s.step == 3  # both below Ith_s = 0.2: neutral
    assert emotion_reinforcement(s) == 0.0


def test_paper_model_two_steps_by_hand():
    """Table 2, hunger = 1: sadness dominates; on step 2 it alone drives the hormones (anger is at Ith_a)."""
    m = EmotionModel()
    S = [1.0, 0, 0, 0, 0, 0, 0, 0]
    s = m.step(S)
    close(s.hormones, [0.0] * 8)
    close(s.feelings, S)
    # happiness 0.1 − 0.2 → 0; sadness −0.1 + 0.7 = 0.6; fear 0 − 0.2 → 0; anger 0 + 0.2 = 0.2
    close(s.intensities, [0.0, 0.6, 0.0, 0.2])
    assert s.dominant == 1
    close(emotion_reinforcement(s), -0.6)

    s = m.step(S)
    # Anger's 0.2 is not above Ith_a = 0.2, so only sadness drives:
    # A = 0.6 · (0.7, 0, 0.1, −0.2, −0.4, 0, −0.2, 0)
    close(s.drive, [0.42, 0.0, 0.06, -0.12, -0.24, 0.0, -0.12, 0.0])
    close(s.gain, [0.98, 0.996, 0.98, 0.98, 0.98, 0.996, 0.98, 0.996])  # a zero drive is not > 0
    close(s.hormones, [0.0084, 0.0, 0.0012, -0.0024, -0.0048, 0.0, -0.0024, 0.0])  # 0.02 · A
    # I_f = Th(0.9·H + S): hunger 1.00756 → 1; restlessness 0.00108; temperature, eating, warmth < 0 → 0
    close(s.feelings, [1.0, 0.0, 0.00108, 0.0, 0.0, 0.0, 0.0, 0.0])
    # happiness 0.1 − 0.2 − 0.2·0.00108 → 0; sadness −0.1 + 0.7 + 0.1·0.00108 = 0.600108
    # fear 0 − 0.2 − 0.2·0.00108 → 0;       anger 0.2 + 0.7·0.00108 = 0.200756
    close(s.intensities, [0.0, 0.600108, 0.0, 0.200756])
    assert s.dominant == 1
    close(s.dominant_intensity, 0.600108)
    close(emotion_reinforcement(s), -0.600108)


def test_activation_threshold_is_strict_and_selection_threshold_is_not():
    # I = 0.25 exactly (bias only), ith_a = ith_s = 0.25: selected (≥) but produces no hormone (not >).
    m = EmotionModel(dependencies=[[1.0]], bias=[0.25], ith_a=0.25, ith_s=0.25)
    s1 = m.step([0.0])
    assert s1.intensities[0] == 0.25 and s1.dominant == 0
    s2 = m.step([0.0])
    assert s2.drive[0] == 0.0 and s2.hormones[0] == 0.0
    m = EmotionModel(dependencies=[[1.0]], bias=[0.25], ith_a=0.125, ith_s=0.375)
    m.step([0.0])
    s2 = m.step([0.0])
    assert s2.dominant == -1
    assert s2.drive[0] == 0.25  # above Ith_a = 0.125: drives with C · I = 0.25


def test_ties_pick_the_first_emotion():
    m = EmotionModel(dependencies=[[0.5], [0.5], [0.25]], bias=[0.0, 0.0, 0.0])
    assert m.step([1.0]).dominant == 0
    close(m.valence, [1, -1, -1])  # default valence pattern for a model of other size: first positive


# ----------------------------------------------------------------------------------------------------------
# Fig. 2


def test_fig2_emotional_response_to_a_sensation():
    m = EmotionModel(dependencies=[[0.8]], bias=[0.0])
    on, total = 400, 2000
    states = [m.step([1.0 if n <= on else 0.0]) for n in range(1, total + 1)]
    I_e = np.array([s.intensities[0] for s in states])
    H = np.array([s.hormones[0] for s in states])
    I_f = np.array([s.feelings[0] for s in states])
    gain = np.array([s.gain[0] for s in states])
    at = lambda n: n - 1  # noqa: E731  (step n → list index)

    close(I_e[: at(on) + 1], 0.8)  # 0.8 while the sensation is on: the feeling is saturated at 1
    close(I_f[: at(on) + 1], 1.0)
    assert np.all(gain[at(2) : at(on) + 1] == 0.98)  # the hormone rises with η_up ...
    assert H[at(100)] > 0.5 and H[at(on)] > 0.63  # ... fast: towards A = 0.8 · 0.8 = 0.64
    assert 0.45 < I_e[at(on + 1)] < 0.47  # an immediate drop, to about 0.46 (= 0.8 · 0.9 · H)
    assert I_e[at(on)] - I_e[at(on + 1)] > 0.3
    assert np.all(gain[at(on + 2) :] == 0.996)  # ... and falls with η_dn ...
    assert np.all(H[at(on + 2) :] >= 0.996 * H[at(on + 1) : -1])  # ... slowly: at most 0.4 % a step
    assert np.all(np.diff(H[at(on + 1) :]) < 0)
    assert I_e[at(on + 300)] > 0.2  # still above Ith_a hundreds of steps after the stimulus went
    assert I_e[at(total)] < 0.01 and H[at(total)] < 0.01  # near 0 by step 2000


# ----------------------------------------------------------------------------------------------------------
# Batched = one by one


def _random_sensations(rng, T, N):
    """Sensations with long-lived on/off components, so that emotions rise, dominate and fade."""
    base = rng.random((T, N, 8))
    gate = rng.random((T // 20 + 1, N, 8)) < 0.4
    return np.where(np.repeat(gate, 20, axis=0)[:T], base, 0.0)


def test_batched_equals_one_by_one_bit_for_bit():
    rng = np.random.default_rng(7)
    T, N = 300, 6
    S = _random_sensations(rng, T, N)
    batched = EmotionModel()
    singles = [EmotionModel() for _ in range(N)]
    reset_at, reset_robot = 150, 2
    dominants = set()
    for t in range(T):
        if t == reset_at:
            batched.reset(np.arange(N) == reset_robot)
            singles[reset_robot].reset()
        b = batched.step(S[t])
        for i, m in enumerate(singles):
            s = m.step(S[t, i])
            for field in ("feelings", "hormones", "intensities", "drive", "gain", "dominant", "step"):
                got, want = getattr(b, field)[i], getattr(s, field)
                close(got, want)
                assert np.array_equal(got, want), field  # bit for bit (SPEC §2: batch-independent)
            assert emotion_reinforcement(b)[i] == emotion_reinforcement(s)
            dominants.add(int(s.dominant))
    assert dominants == {-1, 0, 1, 2, 3}  # the sequence exercised every emotion and neutral
    R = sensation_reinforcement(S[0])
    assert np.array_equal(R, [sensation_reinforcement(S[0, i]) for i in range(N)])


def test_reset_returns_robots_to_step_one():
    rng = np.random.default_rng(3)
    m = EmotionModel()
    S = rng.random((10, 3, 8))
    for t in range(5):
        m.step(S[t])
    m.reset(np.array([False, True, False]))
    s = m.step(S[5])
    fresh = EmotionModel().step(S[5, 1])
    assert np.array_equal(s.intensities[1], fresh.intensities) and s.step.tolist() == [6, 1, 6]
    close(s.hormones[1], 0.0)
    m.reset()
    assert m.n_robots is None  # the batch size came from the first step: forgotten
    assert m.step(S[6, 0]).step == 1
    m = EmotionModel(n_robots=3)
    m.reset()
    assert m.n_robots == 3


def test_states_are_read_only_and_unbatched_for_1d_input():
    m = EmotionModel()
    s = m.step(np.full(8, 0.5))
    assert s.feelings.shape == (8,) and s.intensities.shape == (4,) and np.ndim(s.dominant) == 0
    with pytest.raises(ValueError):
        s.hormones[0] = 1.0
    s2 = m.step(np.full((1, 8), 0.5))  # the same single robot, now with a leading axis
    assert s2.intensities.shape == (1, 4) and s2.step.tolist() == [2]


# ----------------------------------------------------------------------------------------------------------
# Properties


@st.composite
def models_and_inputs(draw):
    E = draw(st.integers(1, 4))
    F = draw(st.integers(1, 8))
    unit = st.floats(-1.0, 1.0, allow_nan=False)
    C = draw(hnp.arrays(np.float64, (E, F), elements=unit))
    B = draw(hnp.arrays(np.float64, (E,), elements=unit))
    ith_a = draw(st.floats(0.0, 1.0))
    ith_s = draw(st.floats(0.0, 1.0))
    c_h = draw(st.floats(0.0, 2.0))
    T = draw(st.integers(1, 12))
    N = draw(st.integers(1, 4))
    S = draw(hnp.arrays(np.float64, (T, N, F), elements=st.floats(0.0, 1.0)))
    return EmotionModel(dependencies=C, bias=B, ith_a=ith_a, ith_s=ith_s, c_h=c_h), S


@settings(max_examples=60, deadline=None)
@given(models_and_inputs())
def test_outputs_finite_and_bounded(model_and_S):
    m, S = model_and_S
    h_bound = np.abs(m.dependencies).sum(axis=0) + 1e-12  # |H_f| ≤ Σ_e |C_ef| (H mixes A's, |A_f| ≤ that)
    for S_t in S:
        s = m.step(S_t)
        for a in (s.feelings, s.hormones, s.intensities, s.drive, s.gain):
            assert np.all(np.isfinite(a))
        assert np.all((s.feelings >= 0) & (s.feelings <= 1))
        assert np.all((s.intensities >= 0) & (s.intensities <= 1))
        assert np.all(np.abs(s.hormones) <= h_bound) and np.all(np.abs(s.drive) <= h_bound)
        assert np.all((s.gain == m.config.eta_up) | (s.gain == m.config.eta_dn))
        below = np.all(s.intensities < m.config.ith_s, axis=-1)
        assert np.array_equal(s.dominant == -1, below)  # none exactly when no intensity reaches Ith_s
        chosen = s.dominant >= 0
        assert np.array_equal(s.dominant[chosen], s.intensities[chosen].argmax(axis=-1))
        R = emotion_reinforcement(s)
        assert np.all((R >= -1) & (R <= 1))
        assert np.array_equal(R == 0, ~chosen | (s.dominant_intensity == 0))
        Rs = sensation_reinforcement(S_t, m)
        assert np.all((Rs >= -1) & (Rs <= 1))


@settings(max_examples=60, deadline=None)
@given(hnp.arrays(np.float64, st.tuples(st.integers(1, 5), st.just(8)), elements=st.floats(0.0, 1.0)))
def test_paper_model_reinforcements_bounded(S):
    m = EmotionModel()
    for _ in range(3):
        s = m.step(S)
        R = emotion_reinforcement(s)
        assert R.shape == (S.shape[0],) and np.all((R >= -1) & (R <= 1))
        assert np.all(np.sign(R[s.dominant >= 0]) * m.valence[s.dominant[s.dominant >= 0]] >= 0)
    v = truncated_emotions(S)
    assert np.all((v >= 0) & (v <= 1))
    Rs = sensation_reinforcement(S)
    assert Rs.shape == (S.shape[0],) and np.all((Rs >= -1) & (Rs <= 1))
    close(np.abs(Rs), v.max(axis=-1))


# ----------------------------------------------------------------------------------------------------------
# Reinforcement by hand


def test_sensation_reinforcement_by_hand():
    # temperature, eating, smell, warmth on: happiness 0.1 + 0.2 + 0.4 + 0.3 + 0 = 1.0; the rest clamp to 0
    S = np.array([0, 0, 0, 1, 1, 1, 1, 0], dtype=float)
    close(truncated_emotions(S), [1.0, 0.0, 0.0, 0.0])
    close(sensation_reinforcement(S), 1.0)
    close(sensation_reinforcement(np.eye(8)[0]), -0.6)  # hunger: sadness −0.1 + 0.7 wins over anger 0.2
    close(sensation_reinforcement(np.eye(8)[1]), -0.7)  # pain: fear 0.7
    close(sensation_reinforcement(np.zeros(8)), 0.1)  # happiness' bias: no selection threshold in Eq. 14
    batch = np.stack([S, np.eye(8)[0], np.eye(8)[1], np.zeros(8)])
    close(sensation_reinforcement(batch), [1.0, -0.6, -0.7, 0.1])
    m = EmotionModel(dependencies=[[0.5]], bias=[0.0], valence=[-1])
    close(sensation_reinforcement([0.5], m), -0.25)
    close(m.sensation_reinforcement([0.5]), -0.25)


def test_emotion_reinforcement_uses_the_model_valence():
    m = EmotionModel(dependencies=[[0.5], [0.25]], bias=[0.0, 0.0], valence=[-1, 1])
    s = m.step(np.array([[1.0], [0.2]]))
    close(s.intensities, [[0.5, 0.25], [0.1, 0.05]])
    close(emotion_reinforcement(s), [-0.5, 0.0])  # robot 1: 0.1 < Ith_s → none → 0


# ----------------------------------------------------------------------------------------------------------
# Bad input


@pytest.mark.parametrize(
    ("S", "match"),
    [
        (np.zeros(7), "shape"),
        (np.zeros((2, 3, 8)), "shape"),
        (np.zeros((0, 8)), "shape"),
        (np.full(8, np.nan), "NaN"),
        (np.r_[0.5, np.nan, np.zeros(6)], "NaN"),
        (np.r_[1.5, np.zeros(7)], r"outside \[0, 1\]"),
        (np.r_[-0.1, np.zeros(7)], r"outside \[0, 1\]"),
        (np.r_[np.inf, np.zeros(7)], r"outside \[0, 1\]"),
    ],
)
def test_bad_sensations(S, match):
    with pytest.raises(ValueError, match=match):
        EmotionModel().step(S)
    if match != "shape":
        with pytest.raises(ValueError, match=match):
            sensation_reinforcement(S)


def test_bad_sensations_leave_state_untouched_and_validate_false_skips_values():
    m = EmotionModel()
    m.step(np.zeros((2, 8)))
    with pytest.raises(ValueError, match="sensations"):
        m.step(np.full((2, 8), 2.0))
    with pytest.raises(ValueError, match="batch of 3"):
        m.step(np.zeros((3, 8)))
    assert m.step(np.zeros((2, 8))).step.tolist() == [2, 2]
    m.step(np.full((2, 8), 2.0), validate=False)  # the trusted caller's fast path: no value check
    with pytest.raises(ValueError, match="batch of 1"):
        m.step(np.zeros(8), validate=False)  # shapes are still checked (one robot, not 2)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dependencies": [[0.8, 0.1]], "bias": [0.0, 0.0]}, "bias"),
        ({"dependencies": [[0.8]]}, "bias"),  # Table 2's 4 biases against a 1-emotion matrix
        ({"dependencies": [[0.8], [0.1, 0.2]], "bias": [0.0, 0.0]}, "dependencies"),
        ({"dependencies": [0.8], "bias": [0.0]}, "dependencies"),
        ({"dependencies": [[np.nan]], "bias": [0.0]}, "dependencies"),
        ({"dependencies": [[0.8]], "bias": [0.0], "valence": [1, -1]}, "valence"),
        ({"dependencies": [[0.8]], "bias": [0.0], "valence": [0.5]}, "valence"),
        ({"eta_up": 1.5}, "eta_up"),
        ({"ith_b": 0.1}, "ith_b"),
        ({"n_robots": 0}, "n_robots"),
    ],
)
def test_bad_model_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        EmotionModel(**kwargs)


def test_bad_reset_mask():
    m = EmotionModel()
    m.step(np.zeros((2, 8)))
    with pytest.raises(ValueError, match="mask"):
        m.reset(np.array([True]))
    with pytest.raises(ValueError, match="mask"):
        m.reset(np.array([1, 0]))


# ----------------------------------------------------------------------------------------------------------
# Event detector


def trigger_steps(detector, dominants, intensities, force_at=()):
    """Runs a detector of one robot over sequences; returns {step number (1-based): cause} of its triggers."""
    out = {}
    for n, (d, x) in enumerate(zip(dominants, intensities, strict=True), start=1):
        force = np.array([n in force_at]) if force_at else None
        triggered, cause = detector.update(np.array([d]), np.array([x]), force=force)
        assert bool(triggered[0]) == (cause[0] != 0)
        if triggered[0]:
            out[n] = TriggerCause(int(cause[0]))
    return out


def test_first_update_triggers_and_a_steady_value_never_does():
    det = paper_detector(1)
    steps = trigger_steps(det, [2] * 500, [0.7] * 500)
    assert steps == {1: TriggerCause.START}


def test_dominant_change_triggers_neutral_included():
    det = paper_detector(1)
    dominants = [0, 0, 0, -1, -1, 2, 2, 0, 0]
    steps = trigger_steps(det, dominants, [0.5, 0.5, 0.5, 0.0, 0.0, 0.5, 0.5, 0.5, 0.5])
    assert steps == {1: TriggerCause.START, 4: TriggerCause.DOMINANT, 6: TriggerCause.DOMINANT, 8: 1}


def test_intensity_jump_beyond_tolerance_and_two_sigma():
    # A steady record (σ = 0): only the tolerance counts.
    det = paper_detector(1)
    assert trigger_steps(det, [1] * 10, [0.5] * 9 + [0.54]) == {1: TriggerCause.START}  # 0.04 < 0.05
    det = paper_detector(1)
    assert trigger_steps(det, [1] * 10, [0.5] * 9 + [0.56]) == {1: 5, 10: TriggerCause.INTENSITY}  # 0.06
    det = paper_detector(1)
    assert trigger_steps(det, [1] * 10, [0.5] * 9 + [0.44]) == {1: 5, 10: TriggerCause.INTENSITY}  # downwards

    # A ramp of 0.01 a step: the deviation from the mean grows beyond the tolerance, but 2σ grows faster, so
    # it never triggers. Step k+1 has the record 0.50 ... 0.50 + 0.01 (k−1) and the value 0.50 + 0.01 k:
    # deviation 0.005 (k + 1), 2σ = 0.01 √((k² − 1)/3) — larger for k > 7, and below the tolerance for k ≤ 7.
    ramp = [0.5 + 0.01 * i for i in range(40)]
    record = np.array(ramp)
    deviation_ok, deviation_big = 0.92 - record.mean(), 1.0 - record.mean()
    two_sigma = 2 * record.std()  # 2 · 0.01 · √(1599/12) = 0.2309
    assert 0.05 < deviation_ok < two_sigma < deviation_big  # 0.225 and 0.305 around it
    det = paper_detector(2)
    for x in ramp:
        triggered, _ = det.update(np.array([3, 3]), np.array([x, x]))
    assert triggered.tolist() == [False, False]
    close(det.record_mean, record.mean())
    close(det.record_std, record.std())
    assert det.record_count.tolist() == [40, 40]
    triggered, cause = det.update(np.array([3, 3]), np.array([0.92, 1.0]))
    assert triggered.tolist() == [False, True] and cause.tolist() == [0, TriggerCause.INTENSITY]
    assert det.record_count.tolist() == [41, 1]  # the trigger restarts the record with its own value
    close(det.record_mean, [np.r_[record, 0.92].mean(), 1.0])


def test_intensity_test_skipped_while_neutral():
    rng = np.random.default_rng(0)
    det = paper_detector(1)
    x = rng.random(300)
    x[::7] = np.nan  # a neutral robot's intensity is ignored, whatever it is
    assert trigger_steps(det, [-1] * 300, x) == {1: TriggerCause.START}


def test_limit_triggers_exactly_max_interval_steps_after_the_last_trigger():
    det = paper_detector(1)  # max_interval = 10,000 (§3.4.3)
    steps = trigger_steps(det, [0] * 10_001, [0.3] * 10_001)
    assert steps == {1: TriggerCause.START, 10_001: TriggerCause.LIMIT}
    det = paper_detector(1, max_interval=5)
    steps = trigger_steps(det, [0] * 20, [0.3] * 20)
    assert steps == {1: 5, 6: 3, 11: 3, 16: 3}
    det = paper_detector(1, max_interval=5)
    steps = trigger_steps(det, [0, 0, 0, 1, 1, 1, 1, 1, 1, 1], [0.3] * 10)  # a change restarts the count
    assert steps == {1: 5, 4: TriggerCause.DOMINANT, 9: TriggerCause.LIMIT}


def test_interval_mode_every_35_steps_and_forcing_restarts_it():
    det = paper_detector(1, mode="interval")
    rng = np.random.default_rng(1)
    d = rng.integers(-1, 4, 120)  # interval mode ignores the emotions
    steps = trigger_steps(det, d, rng.random(120))
    assert steps == {1: TriggerCause.START, 36: 4, 71: 4, 106: 4}
    det = paper_detector(1, mode="interval")
    steps = trigger_steps(det, d, rng.random(120), force_at={50})
    assert steps == {1: 5, 36: 4, 50: TriggerCause.FORCED, 85: 4, 120: 4}


def test_forcing_and_reset_in_event_mode():
    det = paper_detector(3)
    d, x = np.array([1, 1, 1]), np.array([0.5, 0.5, 0.5])
    assert det.update(d, x)[1].tolist() == [5, 5, 5]
    assert det.update(d, x, force=np.array([False, True, False]))[1].tolist() == [0, 6, 0]
    det.reset(np.array([False, False, True]))
    assert det.update(d, x)[1].tolist() == [0, 0, 5]
    assert det.steps_since_trigger.tolist() == [2, 1, 0]
    det.reset()
    assert det.update(d, x)[0].tolist() == [True, True, True]


def _oracle(event, dominants, intensities, cfg, force):
    """SPEC §8 written the slow way: the record kept as a list, μ and σ recomputed from it."""
    causes, record, prev, k = [], [], None, 0
    for n, (d, x) in enumerate(zip(dominants, intensities, strict=True)):
        value = x if d >= 0 else 0.0
        if n == 0:
            cause = 5
        else:
            k += 1
            if force[n]:
                cause = 6
            elif not event:
                cause = 4 if k >= cfg.fixed_interval else 0
            elif d != prev:
                cause = 1
            elif (
                d >= 0
                and abs(value - np.mean(record)) > cfg.event_tolerance
                and abs(value - np.mean(record)) > cfg.event_sigmas * np.std(record)
            ):
                cause = 2
            elif k >= cfg.max_interval:
                cause = 3
            else:
                cause = 0
        if cause:
            record, k = [value], 0
        else:
            record.append(value)
        prev = d
        causes.append(cause)
    return causes


def test_detector_matches_a_slow_reference_for_a_mixed_batch():
    rng = np.random.default_rng(11)
    T, N = 3000, 6
    cfg = learner_config(LITERAL_LEARNER, max_interval=200)
    modes = np.array([True, True, True, True, False, False])
    # Dominant emotions that change now and then; intensities that drift slowly, with occasional jumps.
    change = rng.random((T, N)) < 0.004
    new = rng.integers(-1, 4, (T, N))
    d = np.zeros((T, N), dtype=np.int64)
    for t in range(1, T):
        d[t] = np.where(change[t], new[t], d[t - 1])
    steps = rng.normal(0, 0.001, (T, N)) + (rng.random((T, N)) < 0.002) * rng.normal(0, 0.2, (T, N))
    x = np.clip(0.5 + np.cumsum(steps, axis=0), 0, 1)
    force = rng.random((T, N)) < 0.002
    det = paper_detector(N, mode=np.where(modes, "event", "interval"), config=cfg)
    got = np.stack([det.update(d[t], x[t], force=force[t])[1] for t in range(T)])
    for i in range(N):
        want = _oracle(modes[i], d[:, i], x[:, i], cfg, force[:, i])
        assert got[:, i].tolist() == want, i
    assert set(np.unique(got[:, :4])) == {0, 1, 2, 3, 5, 6}  # every event cause occurred
    assert set(np.unique(got[:, 4:])) == {0, 4, 5, 6}


def test_bad_detector_input():
    with pytest.raises(ValueError, match="n_robots"):
        paper_detector(0)
    with pytest.raises(ValueError, match="mode"):
        paper_detector(2, mode="sometimes")
    with pytest.raises(ValueError, match="mode"):
        paper_detector(2, mode=[True, False, True])
    with pytest.raises(ValueError, match="max_interval"):
        paper_detector(2, max_interval=0)
    det = paper_detector(2, mode=[True, False])
    assert det.event_mode.tolist() == [True, False]
    with pytest.raises(ValueError, match="dominant"):
        det.update(np.array([0, 1, 2]), np.zeros(3))
    with pytest.raises(ValueError, match="dominant"):
        det.update(np.array([0.0, 1.0]), np.zeros(2))
    with pytest.raises(ValueError, match="intensity"):
        det.update(np.array([0, 1]), np.zeros(3))
    with pytest.raises(ValueError, match="intensity"):
        det.update(np.array([0, 1]), np.array([0.5, np.nan]))
    with pytest.raises(ValueError, match="force"):
        det.update(np.array([0, 1]), np.zeros(2), force=np.array([1, 0]))
