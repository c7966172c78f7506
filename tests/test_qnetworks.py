"""Tests of the adaptive controller's Q-networks and Boltzmann selection (SPEC §7; paper Eq. 9–11)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy import stats

from khepera_emo.config import LITERAL_LEARNER, ControllerConfig, learner_config
from khepera_emo.qnetworks import BEHAVIOURS, N_INPUTS, QNetworks, q_targets, select

BETA, LR, GAMMA, TAU, H = 0.25, 0.3, 0.9, 0.1, 10


# The hand computations below are the paper's equations as printed (Eq. 9–11: tanh output, one update per trigger):
# the paper-literal learner's networks. The default learner differs only in its output unit (test_learner_choices).
PAPER = learner_config(LITERAL_LEARNER)


def paper_networks(*args, config: ControllerConfig | None = None, **overrides) -> QNetworks:
    """QNetworks with the paper-literal learner's config (or `config`), keyword overrides on top."""
    return QNetworks(*args, config=config or PAPER, **overrides)


def random_weights(q: QNetworks, seed: int = 1, scale: float = 1.0) -> dict[str, np.ndarray]:
    """Non-zero weights in both layers, so every gradient of an update is non-trivial."""
    rng = np.random.default_rng(seed)
    w = {
        "hidden": rng.uniform(-scale, scale, (q.n_robots, 3, q.config.hidden_units, N_INPUTS)),
        "output": rng.uniform(-scale, scale, (q.n_robots, 3, q.config.hidden_units)),
    }
    q.set_weights(w)
    return w


def seeded_generators(n: int) -> list[np.random.Generator]:
    return [np.random.default_rng([7, i]) for i in range(n)]


# ----------------------------------------------------------------------------------------------------------
# Names, sizes, defaults


def test_names_and_paper_sizes():
    assert BEHAVIOURS == ("avoid_obstacles", "seek_light", "wall_following")
    q = paper_networks(4, seed=0)
    assert q.hidden.shape == (4, 3, 10, 9) and q.output.shape == (4, 3, 10)  # views of q.params
    assert q.params.dtype == torch.float64
    w = q.get_weights()
    assert w["hidden"].shape == (4, 3, 10, 9)
    assert w["output"].shape == (4, 3, 10)
    assert w["hidden"].dtype == w["output"].dtype == np.float64
    cfg = PAPER
    assert (cfg.hidden_units, cfg.beta, cfg.learning_rate, cfg.discount, cfg.temperature) == (H, BETA, LR, GAMMA, TAU)


def test_initial_weights():
    """SPEC §7: W_h = 0, w_o uniform in [−0.1, 0.1], different per robot and per behaviour."""
    w = paper_networks(50, seed=3).get_weights()
    assert np.all(w["hidden"] == 0.0)
    assert np.all(np.abs(w["output"]) <= ControllerConfig().init_output_scale)
    assert np.abs(w["output"]).max() > 0.08  # 1500 draws do fill the interval
    assert len(np.unique(w["output"])) == w["output"].size


def test_fresh_network_outputs_exactly_zero():
    q = paper_networks(6, seed=0)
    states = np.random.default_rng(0).uniform(-5, 5, (6, 8))
    assert np.all(q.values(states) == 0.0)
    assert np.all(q.values(states[:2], robots=[4, 1]) == 0.0)


def test_keyword_overrides_and_config():
    q = paper_networks(2, seed=0, beta=0.5, lr=0.1, hidden_units=4)
    assert (q.config.beta, q.config.learning_rate, q.config.hidden_units) == (0.5, 0.1, 4)
    assert q.get_weights()["hidden"].shape == (2, 3, 4, 9)
    assert q.values(np.ones((2, 8))).shape == (2, 3)
    q2 = paper_networks(2, seed=0, config=ControllerConfig(temperature=0.5), discount=0.5, learning_rate=0.2)
    assert (q2.config.temperature, q2.config.discount, q2.config.learning_rate) == (0.5, 0.5, 0.2)
    with pytest.raises(ValueError, match="unknown ControllerConfig parameter"):
        paper_networks(2, seed=0, gamma=0.3)
    with pytest.raises(ValueError, match="learning_rate given twice"):
        paper_networks(2, seed=0, lr=0.3, learning_rate=0.3)
    with pytest.raises(ValueError, match="beta"):
        paper_networks(2, seed=0, beta=-1.0)


def test_other_parameters_are_used():
    """β and the learning rate reach the computation (H = 4, β = 0.5, lr = 0.1 against a hand forward pass)."""
    q = paper_networks(1, seed=0, beta=0.5, lr=0.1, hidden_units=4)
    w = random_weights(q)
    s = np.random.default_rng(0).random(8)
    x = np.append(s, 1.0)
    h = np.tanh(0.5 * (w["hidden"][0, 2] @ x))
    out = np.tanh(0.5 * (w["output"][0, 2] @ h))
    assert q.values(s[None])[0, 2] == pytest.approx(out, abs=1e-12)
    q.update([0], s[None], [2], [0.5])
    dE_dy = (out - 0.5) * (1 - out**2)
    expected = w["output"][0, 2] - 0.1 * dE_dy * 0.5 * h
    np.testing.assert_allclose(q.get_weights()["output"][0, 2], expected, rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------------------------------------
# The forward pass and one update, by hand


def forward_by_hand(Wh: np.ndarray, wo: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    x = np.append(s, 1.0)  # the bias input comes last
    h = np.tanh(BETA * (Wh @ x))
    return x, h, float(np.tanh(BETA * (wo @ h)))


def test_values_match_hand_forward_pass():
    q = paper_networks(3, seed=0)
    w = random_weights(q)
    states = np.random.default_rng(5).random((3, 8))
    Q = q.values(states)
    for n in range(3):
        for b in range(3):
            assert Q[n, b] == pytest.approx(
                forward_by_hand(w["hidden"][n, b], w["output"][n, b], states[n])[2], abs=1e-12
            )


def test_one_update_matches_hand_backprop():
    """Eq. 10 target, E = ½ (T − Q)², the chain rule written out, both layers (SPEC §7)."""
    q = paper_networks(3, seed=0)
    w = random_weights(q, scale=2.0)
    rng = np.random.default_rng(11)
    s_prev, s_next = rng.random((2, 8)), rng.random((2, 8))
    robots, behaviours, R = np.array([2, 0]), np.array([1, 2]), np.array([0.7, -0.4])

    T = q.targets(R, s_next, robots)
    q.update(robots, s_prev, behaviours, T)
    new = q.get_weights()

    for k, (n, b) in enumerate(zip(robots, behaviours, strict=True)):
        # Target from the old networks at s_n (Eq. 10).
        q_next = [forward_by_hand(w["hidden"][n, j], w["output"][n, j], s_next[k])[2] for j in range(3)]
        target = R[k] + GAMMA * max(q_next)
        assert T[k] == pytest.approx(target, abs=1e-12)
        Wh, wo = w["hidden"][n, b], w["output"][n, b]
        x, h, out = forward_by_hand(Wh, wo, s_prev[k])
        # E = ½ (T − Q)²; Q = tanh(β z), z = w_o · h; h_j = tanh(β a_j), a = W_h x.
        dE_dQ = -(target - out)
        dQ_dz = BETA * (1 - out**2)
        dE_dwo = dE_dQ * dQ_dz * h
        dE_dh = dE_dQ * dQ_dz * wo
        dh_da = BETA * (1 - h**2)
        dE_dWh = np.outer(dE_dh * dh_da, x)
        expected_wo = wo - LR * dE_dwo
        expected_Wh = Wh - LR * dE_dWh
        assert np.abs(dE_dwo).min() > 1e-4 and np.abs(dE_dWh).min() > 1e-6  # a non-trivial step
        np.testing.assert_allclose(new["output"][n, b], expected_wo, rtol=0, atol=1e-12)
        np.testing.assert_allclose(new["hidden"][n, b], expected_Wh, rtol=0, atol=1e-12)


@pytest.mark.parametrize("hidden_units", [10, 20])
def test_bitwise_independent_of_batch(hidden_units):
    """SPEC §2: a robot's values and its update are the same to the last bit whichever robots share the call."""
    n = 40
    q = paper_networks(n, seed=0, hidden_units=hidden_units)
    w = random_weights(q, scale=0.3)
    rng = np.random.default_rng(8)
    states, behaviours, targets = rng.random((n, 8)), rng.integers(0, 3, n), rng.uniform(-1, 1, n)
    full = q.values(states)
    for m in (1, 2, 7, 25):
        robots = rng.choice(n, size=m, replace=False)
        assert np.array_equal(q.values(states[robots], robots), full[robots])
    q.update(np.arange(n), states, behaviours, targets)
    together = q.get_weights()
    for r in rng.choice(n, size=5, replace=False):
        alone = paper_networks(n, seed=0, hidden_units=hidden_units)
        alone.set_weights(w)
        alone.update([r], states[r : r + 1], behaviours[r : r + 1], targets[r : r + 1])
        for key in ("hidden", "output"):
            assert np.array_equal(alone.get_weights()[key][r], together[key][r])


def test_update_returns_error_and_reduces_it():
    q = paper_networks(1, seed=0)
    random_weights(q, scale=0.5)
    s = np.random.default_rng(2).random((1, 8))
    before = q.values(s)[0, 1]
    err = q.update([0], s, [1], [0.8])
    assert err[0] == pytest.approx(0.8 - before, abs=1e-15)
    assert abs(0.8 - q.values(s)[0, 1]) < abs(err[0])


def test_first_update_of_fresh_network_moves_only_hidden_layer():
    """With W_h = 0, h = 0, so ∂E/∂w_o = 0: the first step changes the input→hidden weights only."""
    q = paper_networks(1, seed=0)
    w0 = q.get_weights()
    q.update([0], np.full((1, 8), 0.5), [0], [1.0])
    w1 = q.get_weights()
    assert np.array_equal(w1["output"], w0["output"])
    assert np.all(w1["hidden"][0, 0] != 0.0)


def test_only_chosen_networks_of_listed_robots_change():
    q = paper_networks(5, seed=0)
    before = random_weights(q)
    q.update([3, 1], np.random.default_rng(0).random((2, 8)), [2, 0], [1.0, -1.0])
    after = q.get_weights()
    changed = {(3, 2), (1, 0)}
    for n in range(5):
        for b in range(3):
            same_h = np.array_equal(after["hidden"][n, b], before["hidden"][n, b])
            same_o = np.array_equal(after["output"][n, b], before["output"][n, b])
            if (n, b) in changed:
                assert not same_h and not same_o
            else:
                assert same_h and same_o, (n, b)


def test_q_targets():
    T = q_targets([0.5, -1.0], [[0.1, 0.3, -0.2], [-0.5, -0.6, -0.7]], 0.9)
    np.testing.assert_allclose(T, [0.5 + 0.9 * 0.3, -1.0 + 0.9 * -0.5], rtol=0, atol=1e-15)


# ----------------------------------------------------------------------------------------------------------
# Batching and randomness (SPEC §2)


def test_batched_equals_robot_by_robot():
    n = 8
    batched, single = paper_networks(n, seed=0), paper_networks(n, seed=0)
    w = random_weights(batched)
    single.set_weights(w)
    rng = np.random.default_rng(4)
    for _ in range(5):
        robots = rng.choice(n, size=5, replace=False)
        states, behaviours, targets = rng.random((5, 8)), rng.integers(0, 3, 5), rng.uniform(-1.5, 1.5, 5)
        Qb = batched.values(states, robots)
        Qs = np.concatenate([single.values(states[k : k + 1], [r]) for k, r in enumerate(robots)])
        np.testing.assert_allclose(Qb, Qs, rtol=0, atol=1e-12)
        batched.update(robots, states, behaviours, targets)
        for k, r in enumerate(robots):
            single.update([r], states[k : k + 1], behaviours[k : k + 1], targets[k : k + 1])
        for key in ("hidden", "output"):
            np.testing.assert_allclose(batched.get_weights()[key], single.get_weights()[key], rtol=0, atol=1e-12)
    all_states = rng.random((n, 8))
    np.testing.assert_allclose(
        batched.values(all_states),
        np.concatenate([single.values(all_states[r : r + 1], [r]) for r in range(n)]),
        rtol=0,
        atol=1e-12,
    )


def test_init_independent_of_batch_size():
    small = paper_networks(3, generators=seeded_generators(3)).get_weights()
    large = paper_networks(10, generators=seeded_generators(10)).get_weights()
    assert np.array_equal(small["output"][2], large["output"][2])
    # The same holds for the seed path: robot i's stream is SeedSequence(seed, spawn_key=(i, 1)).
    a, b = paper_networks(3, seed=9).get_weights(), paper_networks(10, seed=9).get_weights()
    assert np.array_equal(a["output"][2], b["output"][2])
    g = np.random.Generator(np.random.PCG64(np.random.SeedSequence(9, spawn_key=(2, 1))))
    assert np.array_equal(a["output"][2], g.uniform(-0.1, 0.1, (3, 10)))
    assert not np.array_equal(paper_networks(3, seed=8).get_weights()["output"][2], a["output"][2])


def test_reset_reinitialises_only_listed_robots():
    q = paper_networks(4, generators=seeded_generators(4))
    first = q.get_weights()
    random_weights(q)
    trained = q.get_weights()
    q.reset([1, 3])
    after = q.get_weights()
    for n in (0, 2):
        assert np.array_equal(after["hidden"][n], trained["hidden"][n])
        assert np.array_equal(after["output"][n], trained["output"][n])
    for n in (1, 3):
        assert np.all(after["hidden"][n] == 0.0)
        assert not np.array_equal(after["output"][n], first["output"][n])  # the generator went on: new weights
    q.reset([3], [np.random.default_rng([7, 3])])  # a fresh generator replays robot 3's first draw
    assert np.array_equal(q.get_weights()["output"][3], first["output"][3])


def test_set_get_weights_round_trip_and_copies():
    q = paper_networks(2, seed=0)
    w = random_weights(q)
    kept = {k: v.copy() for k, v in w.items()}
    got = q.get_weights()
    assert all(np.array_equal(got[k], kept[k]) for k in kept)
    got["hidden"][:] = 0.0  # get_weights returns copies: the networks do not change
    w["output"][:] = 0.0  # set_weights copied its input in
    assert all(np.array_equal(q.get_weights()[k], kept[k]) for k in kept)


# ----------------------------------------------------------------------------------------------------------
# Boltzmann selection (Eq. 11)


@pytest.mark.parametrize(
    "qv", [(0.0, 0.0, 0.0), (0.1, -0.05, 0.02), (0.3, 0.25, -0.4), (-0.9, -0.95, -0.8), (1.0, 0.9, 0.95)]
)
def test_boltzmann_frequencies(qv):
    n = 200_000
    u = np.random.default_rng(2001).random(n)
    choices = select(np.tile(qv, (n, 1)), u, TAU)
    p = np.exp(np.array(qv) / TAU)
    p /= p.sum()
    observed = np.bincount(choices, minlength=3)
    assert stats.chisquare(observed, p * n).pvalue > 1e-3


def test_select_inverse_cdf_edges_and_stability():
    Q = np.array([[0.0, 0.0, 0.0]] * 4)
    np.testing.assert_array_equal(select(Q, [0.0, 1 / 3 - 1e-12, 1 / 3 + 1e-12, 1 - 1e-16], TAU), [0, 0, 1, 2])
    # exp(Q/τ) would overflow without subtracting the maximum.
    huge = np.array([[1000.0, 999.0, -1000.0]])
    assert select(huge, [0.5], 0.01)[0] == 0
    assert select(huge, [0.9999999], 1.0)[0] == 1
    assert select(np.zeros((0, 3)), np.zeros(0), TAU).shape == (0,)


def test_trigger_follows_spec_order():
    """Target from the old networks, update, then selection with the updated networks (SPEC §7)."""
    n = 4
    a, b = paper_networks(n, seed=0), paper_networks(n, seed=0)
    b.set_weights(random_weights(a))
    rng = np.random.default_rng(3)
    robots = np.array([3, 0, 2])
    s, s_prev, R, u = rng.random((3, 8)), rng.random((3, 8)), rng.uniform(-1, 1, 3), rng.random(3)
    prev_b, learn = np.array([1, 0, 2]), np.array([True, False, True])
    chosen, Q = a.trigger(robots, s, R, u, s_prev, prev_b, learn)

    T = q_targets(R[learn], b.values(s[learn], robots[learn]), GAMMA)
    b.update(robots[learn], s_prev[learn], prev_b[learn], T)
    Q_ref = b.values(s, robots)
    np.testing.assert_array_equal(Q, Q_ref)
    np.testing.assert_array_equal(chosen, select(Q_ref, u, TAU))
    for key in ("hidden", "output"):
        np.testing.assert_array_equal(a.get_weights()[key], b.get_weights()[key])
    # The first trigger of a trial: nothing to learn from.
    before = a.get_weights()
    a.trigger(robots, s, R, u, learn=np.zeros(3, dtype=bool))
    assert np.array_equal(a.get_weights()["hidden"], before["hidden"])


# ----------------------------------------------------------------------------------------------------------
# Bad input


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda q: q.values(np.zeros((3, 8))), r"states has shape \(3, 8\): expected \(4, 8\)"),
        (lambda q: q.values(np.zeros((2, 7)), [0, 1]), r"states has shape \(2, 7\): expected \(M, 8\)"),
        (lambda q: q.values(np.full((4, 8), np.nan)), r"states\[0, 0\]=nan: expected finite"),
        (lambda q: q.values(np.zeros((2, 8)), [0, 4]), r"robots\[1\]=4: expected robot indices in \[0, 4\)"),
        (lambda q: q.values(np.zeros((2, 8)), [0, -1]), r"robots\[1\]=-1"),
        (lambda q: q.values(np.zeros((2, 8)), [0.0, 1.0]), r"robots has dtype float64: expected integer"),
        (lambda q: q.values(np.zeros((2, 8)), [True, False]), r"boolean mask"),
        (lambda q: q.values(np.zeros((2, 8)), [0, 1, 2]), r"unequal lengths"),
        (lambda q: q.update([0], np.zeros((1, 8)), [3], [0.0]), r"behaviours\[0\]=3: expected behaviour indices"),
        (lambda q: q.update([0, 1], np.zeros((2, 8)), [0], [0.0, 0.0]), r"unequal lengths"),
        (lambda q: q.update([0], np.zeros((1, 8)), [0], [np.inf]), r"targets\[0\]=inf: expected finite"),
        (lambda q: q.update([1, 1], np.zeros((2, 8)), [0, 1], [0.0, 0.0]), r"distinct robot indices"),
        (lambda q: q.set_weights({"hidden": np.zeros((4, 3, 10, 8)), "output": np.zeros((4, 3, 10))}), r"hidden"),
        (lambda q: q.set_weights({"hidden": np.zeros((4, 3, 10, 9)), "output": np.zeros((4, 3))}), r"output"),
        (lambda q: q.set_weights({"hidden": np.zeros((4, 3, 10, 9))}), r"exactly 'hidden' and 'output'"),
        (lambda q: q.reset([0, 1], [np.random.default_rng(0)]), r"generators has 1 entries: expected 2"),
        (lambda q: q.trigger([0], np.zeros((1, 8)), [0.0], [0.5]), r"prev_states"),
        (lambda q: q.trigger([0], np.zeros((1, 8)), [0.0], [0.5], learn=[1]), r"learn has dtype int64"),
        (lambda q: q.trigger([0, 0], np.zeros((2, 8)), [0.0, 0.0], [0.5, 0.5]), r"distinct robot indices"),
    ],
)
def test_bad_input_raises_value_error(call, message):
    with pytest.raises(ValueError, match=message):
        call(paper_networks(4, seed=0))


def test_trigger_checks_everything_before_changing_weights():
    q = paper_networks(3, seed=0)
    random_weights(q)
    before = q.get_weights()
    s = np.full((2, 8), 0.5)
    with pytest.raises(ValueError, match=r"rng_uniforms\[1\]=1.5"):
        q.trigger([0, 2], s, [1.0, 1.0], [0.5, 1.5], s, [0, 1])
    with pytest.raises(ValueError, match=r"prev_behaviours\[0\]=5"):
        q.trigger([0, 2], s, [1.0, 1.0], [0.5, 0.5], s, [5, 1])
    after = q.get_weights()
    assert all(np.array_equal(after[k], before[k]) for k in before)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: paper_networks(0), r"n_robots=0"),
        (lambda: paper_networks(3, seed=-1), r"seed=-1"),
        (lambda: paper_networks(3, generators=seeded_generators(2)), r"generators has 2 entries: expected 3"),
        (lambda: paper_networks(1, generators=[0]), r"generators\[0\]=0: expected a numpy.random.Generator"),
        (lambda: select([[0.0, 1.0, 2.0]], [1.0], TAU), r"rng_uniforms\[0\]=1.0: expected uniforms in \[0, 1\)"),
        (lambda: select([[0.0, 1.0, 2.0]], [0.5], 0.0), r"temperature=0.0"),
        (lambda: select([[0.0, np.nan, 2.0]], [0.5], TAU), r"q_values\[0, 1\]=nan"),
        (lambda: q_targets([0.0], [[0.0, 0.0]], GAMMA), r"next_q has shape \(1, 2\): expected \(M, 3\)"),
        (lambda: q_targets([0.0], [[0.0, 0.0, 0.0]], 1.0), r"discount=1.0"),
    ],
)
def test_bad_arguments_raise_value_error(call, message):
    with pytest.raises(ValueError, match=message):
        call()
