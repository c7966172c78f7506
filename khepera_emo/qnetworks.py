"""The adaptive controller's associative memory and behaviour selection (SPEC §7; paper §3.3, Eq. 9–11).

Each robot owns one 9-10-1 feed-forward network per behaviour. A network maps a state ``s`` (8 feelings or
sensations) plus a constant bias input to ``Q(s, b)``, the expected discounted reinforcement of behaviour ``b``
(Eq. 9)::

    h = tanh(β · W_h @ [s, 1])        W_h: (10, 9), the last input is the bias 1
    Q = tanh(β · w_o · h)             w_o: (10,), no output bias, so a fresh network (W_h = 0) outputs exactly 0

It learns by one back-propagation step on ``E = ½ (T − Q(s_{n−1}, b))²`` towards ``T = R_n + γ · max_k Q(s_n, k)``
(Eq. 10), and the next behaviour is drawn with probability ``∝ exp(Q(s_n, b)/τ)`` (Eq. 11).

Networks are per robot (trials never share weights) but stored stacked, ``(N, 3, 10, 9)`` and ``(N, 3, 10)``
torch float64 tensors, so all robots triggered on one step are evaluated or updated in one batched call; they
run only on trigger steps. The sums are elementwise products reduced over a fixed trailing axis (not a BLAS
matrix product, which picks kernels by batch size), so a robot's values and updates do not depend on which
robots share its call (SPEC §2).

Public interface::

    from khepera_emo.qnetworks import QNetworks, BEHAVIOURS, q_targets, select
    q = QNetworks(n_robots=N, seed=0)             # or generators=[one numpy Generator per robot]
    Q = q.values(states)                          # (N, 8) -> (N, 3) float64; values(states_M, robots=idx)
    T = q_targets(rewards, q.values(next_states, robots), discount=0.9)       # Eq. 10
    q.update(robots, prev_states, prev_behaviours, T)                         # one back-propagation step
    b = select(q.values(next_states, robots), uniforms, temperature=0.1)      # Eq. 11, one uniform per robot
    b, Q = q.trigger(robots, states, rewards, uniforms, prev_states, prev_behaviours, learn)  # all of SPEC §7
    w = q.get_weights(); q.set_weights(w)         # {"hidden": (N, 3, 10, 9), "output": (N, 3, 10)}
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch

from khepera_emo import config as _config
from khepera_emo.config import ControllerConfig

__all__ = ["BEHAVIOURS", "N_INPUTS", "N_STATE", "QNetworks", "q_targets", "select"]

BEHAVIOURS: tuple[str, ...] = ("avoid_obstacles", "seek_light", "wall_following")
"""The three hand-designed behaviours (SPEC §6), in the order of the behaviour axis of every array here."""
N_STATE = 8
"""State inputs of a network: the 8 feelings or sensations (SPEC §3, §7)."""
N_INPUTS = N_STATE + 1
"""Inputs of a network: the state plus a constant bias input 1, which comes last (SPEC §7)."""
AGENT_STREAM = 1
"""The random stream of the agent in ``SeedSequence(seed, spawn_key=(robot, stream))`` (world.py uses 0)."""

_DTYPE = torch.float64


# ----------------------------------------------------------------------------------------------------------
# Input checks. Every error names the argument, what it got and what was expected.


def _float_array(name: str, value: Any, shape: tuple[int | None, ...]) -> np.ndarray:
    """``value`` as a C-contiguous float64 array of ``shape`` (None = any length), all finite."""
    try:
        arr = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name}: expected an array of numbers of shape {_shape_str(shape)}; got {value!r}") from err
    if arr.ndim != len(shape) or any(want is not None and got != want for got, want in zip(arr.shape, shape)):
        raise ValueError(f"{name} has shape {arr.shape}: expected {_shape_str(shape)}")
    if not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(f"{name}[{', '.join(map(str, bad))}]={arr[tuple(bad)]!r}: expected finite numbers")
    return arr


def _shape_str(shape: tuple[int | None, ...]) -> str:
    return "(" + ", ".join("M" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def _index_array(name: str, value: Any, high: int, what: str) -> np.ndarray:
    """``value`` as a 1-D int64 array of indices in [0, high)."""
    arr = np.asarray(value)
    if arr.dtype == bool:
        raise ValueError(f"{name} is a boolean mask: expected {what} indices (use np.flatnonzero(mask))")
    if arr.ndim != 1:
        raise ValueError(f"{name} has shape {arr.shape}: expected a 1-D array of {what} indices")
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"{name} has dtype {arr.dtype}: expected integer {what} indices")
    arr = arr.astype(np.int64, copy=False)
    out = (arr < 0) | (arr >= high)
    if out.any():
        k = int(np.flatnonzero(out)[0])
        raise ValueError(f"{name}[{k}]={int(arr[k])}: expected {what} indices in [0, {high})")
    return arr


def _same_length(**arrays: np.ndarray) -> None:
    lengths = {name: len(a) for name, a in arrays.items()}
    if len(set(lengths.values())) > 1:
        raise ValueError(f"unequal lengths {lengths}: expected one entry per listed robot in each")


# ----------------------------------------------------------------------------------------------------------
# Eq. 10 and Eq. 11: small numpy functions, so the caller can use them without a QNetworks.


def q_targets(rewards: Any, next_q: Any, discount: float = ControllerConfig.discount) -> np.ndarray:
    """The Q-learning targets ``T = R_n + γ · max_k Q(s_n, k)`` (Eq. 10; SPEC §7).

    Args:
        rewards: R_n, the reinforcement at the trigger step, shape (M,).
        next_q: Q(s_n, ·), the current networks' values of the new state, shape (M, 3).
        discount: γ in [0, 1) (§3.3: 0.9).

    Returns:
        T, shape (M,), float64.

    Raises:
        ValueError: a shape, a non-finite value or the discount is wrong.
    """
    R = _float_array("rewards", rewards, (None,))
    Qn = _float_array("next_q", next_q, (None, len(BEHAVIOURS)))
    _same_length(rewards=R, next_q=Qn)
    if not (isinstance(discount, (int, float, np.floating)) and 0 <= discount < 1):
        raise ValueError(f"discount={discount!r}: expected a number in [0, 1)")
    return R + discount * Qn.max(axis=1)  # Eq. 10


def select(q_values: Any, rng_uniforms: Any, temperature: float = ControllerConfig.temperature) -> np.ndarray:
    """Boltzmann selection, ``P(b) = exp(Q_b/τ) / Σ_k exp(Q_k/τ)`` (Eq. 11), by inverse CDF.

    The caller draws the uniforms, one per robot from that robot's own generator (SPEC §2), so nothing here
    touches a global random state and a robot's choice does not depend on its batch.

    Args:
        q_values: Q(s_n, ·), shape (M, K) (K = 3 behaviours).
        rng_uniforms: u ~ U[0, 1), shape (M,).
        temperature: τ > 0 (§3.3: 0.1).

    Returns:
        The chosen behaviour of each robot, shape (M,), int64 in [0, K): the smallest b with
        ``u < Σ_{k ≤ b} P(k)``.

    Raises:
        ValueError: a shape, a non-finite value, a uniform outside [0, 1) or the temperature is wrong.
    """
    Q = _float_array("q_values", q_values, (None, None))
    u = _float_array("rng_uniforms", rng_uniforms, (None,))
    _same_length(q_values=Q, rng_uniforms=u)
    if Q.shape[1] < 1:
        raise ValueError(f"q_values has shape {Q.shape}: expected at least one behaviour column")
    if ((u < 0) | (u >= 1)).any():
        k = int(np.flatnonzero((u < 0) | (u >= 1))[0])
        raise ValueError(f"rng_uniforms[{k}]={u[k]!r}: expected uniforms in [0, 1)")
    if not (isinstance(temperature, (int, float, np.floating)) and np.isfinite(temperature) and temperature > 0):
        raise ValueError(f"temperature={temperature!r}: expected a finite number > 0")
    # Subtracting the row maximum keeps exp() in (0, 1]; the largest term is exactly 1, so the sum is ≥ 1.
    weights = np.exp((Q - Q.max(axis=1, keepdims=True)) / temperature)  # Eq. 11, unnormalised
    cumulative = np.cumsum(weights, axis=1)
    # Compare u·Σ with the unnormalised partial sums instead of dividing: the last column is never passed
    # (it is left out), so rounding cannot push a choice past K − 1.
    threshold = u * cumulative[:, -1]
    return (threshold[:, None] >= cumulative[:, :-1]).sum(axis=1).astype(np.int64)


# ----------------------------------------------------------------------------------------------------------
# The networks.


class QNetworks:
    """One 9-10-1 network per behaviour for each of ``n_robots`` robots, stored stacked (SPEC §7).

    Attributes:
        n_robots: N, the number of robots (batch slots).
        config: the ControllerConfig in use (hidden_units, beta, learning_rate, discount, temperature,
            init_output_scale).
        hidden: W_h of every network, torch float64 (N, 3, H, 9); the last input column is the bias weight.
        output: w_o of every network, torch float64 (N, 3, H).
    """

    def __init__(
        self,
        n_robots: int,
        seed: int | None = None,
        *,
        generators: Sequence[np.random.Generator] | None = None,
        config: ControllerConfig | None = None,
        **overrides: Any,
    ) -> None:
        """Creates fresh networks: W_h = 0, w_o ~ U[−init_output_scale, init_output_scale] (SPEC §7).

        Args:
            n_robots: N ≥ 1.
            seed: used only without ``generators``: robot i's weights come from
                ``Generator(PCG64(SeedSequence(seed, spawn_key=(i, 1))))`` (SPEC §2's agent stream of robot i;
                equal to ``world.robot_seed_sequence(seed, i, 1)``). None draws fresh entropy.
            generators: one numpy Generator per robot; robot i's output weights are drawn from
                ``generators[i]`` (3 × H uniforms, behaviour-major), so they do not depend on the batch. The
                generators are kept and drawn from again by ``reset`` when it is given none.
            config: the controller parameters; ControllerConfig() by default.
            **overrides: ControllerConfig fields to replace (e.g. ``beta=0.5``, ``learning_rate=0.1``,
                ``hidden_units=4``), checked by ``config.replace_checked``.

        Raises:
            ValueError: a bad n_robots, seed, generator list or parameter.
        """
        if not isinstance(n_robots, (int, np.integer)) or isinstance(n_robots, bool) or n_robots < 1:
            raise ValueError(f"n_robots={n_robots!r}: expected an integer >= 1")
        cfg = config if config is not None else ControllerConfig()
        if not isinstance(cfg, ControllerConfig):
            raise ValueError(f"config={cfg!r}: expected a ControllerConfig or None")
        if overrides:
            cfg = _config.replace_checked(cfg, overrides)
        self.config: ControllerConfig = cfg
        self.n_robots = int(n_robots)
        if generators is None:
            if seed is not None and (not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0):
                raise ValueError(f"seed={seed!r}: expected a non-negative integer or None")
            generators = [
                np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(i, AGENT_STREAM))))
                for i in range(self.n_robots)
            ]
        else:
            generators = self._check_generators("generators", generators, self.n_robots)
        self._generators: list[np.random.Generator] = list(generators)
        H = cfg.hidden_units
        self.hidden = torch.zeros((self.n_robots, len(BEHAVIOURS), H, N_INPUTS), dtype=_DTYPE)
        self.output = torch.zeros((self.n_robots, len(BEHAVIOURS), H), dtype=_DTYPE)
        self.reset(np.arange(self.n_robots))
        self._beta = float(cfg.beta)
        self._lr = float(cfg.learning_rate)

    # ------------------------------------------------------------------------------------------------------

    @staticmethod
    def _check_generators(name: str, generators: Any, n: int) -> list[np.random.Generator]:
        gens = list(generators)
        if len(gens) != n:
            raise ValueError(f"{name} has {len(gens)} entries: expected {n}, one numpy Generator per robot")
        for k, g in enumerate(gens):
            if not isinstance(g, np.random.Generator):
                raise ValueError(f"{name}[{k}]={g!r}: expected a numpy.random.Generator")
        return gens

    def reset(self, robots: Any, generators: Sequence[np.random.Generator] | None = None) -> None:
        """Re-initialises the networks of some robots, e.g. when a new trial takes over a batch slot (SPEC §7).

        W_h ← 0; w_o ← U[−init_output_scale, init_output_scale], 3 × H draws per robot, behaviour-major.

        Args:
            robots: robot indices, shape (M,), distinct, in [0, N).
            generators: one Generator per listed robot, which then becomes that robot's generator; None draws
                from each robot's current generator (the one given to, or made by, the constructor), continuing
                its sequence so that a reused slot gets new weights.

        Raises:
            ValueError: bad or repeated robot indices, or a generator list of the wrong length.
        """
        r = _index_array("robots", robots, self.n_robots, "robot")
        if len(np.unique(r)) != len(r):
            raise ValueError(f"robots={r.tolist()}: expected distinct robot indices")
        if generators is not None:
            gens = self._check_generators("generators", generators, len(r))
            for i, g in zip(r.tolist(), gens):
                self._generators[i] = g
        H, scale = self.config.hidden_units, self.config.init_output_scale
        shape = (len(BEHAVIOURS), H)
        # One robot at a time: each robot's draws come from its own generator (SPEC §2). Reset is rare.
        draws = [self._generators[i].uniform(-scale, scale, size=shape) for i in r.tolist()]
        idx = torch.from_numpy(r)
        self.hidden[idx] = 0.0  # SPEC §7: input→hidden weights start at 0, so every network starts neutral
        if draws:
            self.output[idx] = torch.from_numpy(np.stack(draws))

    # ------------------------------------------------------------------------------------------------------

    def _inputs(self, states: np.ndarray) -> torch.Tensor:
        """[s, 1]: the states with the constant bias input appended last, torch (M, 9)."""
        return torch.nn.functional.pad(torch.from_numpy(states), (0, 1), value=1.0)

    def _check_states(self, states: Any, robots: Any) -> tuple[np.ndarray, np.ndarray | None]:
        if robots is None:
            return _float_array("states", states, (self.n_robots, N_STATE)), None
        r = _index_array("robots", robots, self.n_robots, "robot")
        s = _float_array("states", states, (None, N_STATE))
        _same_length(robots=r, states=s)
        return s, r

    def values(self, states: Any, robots: Any = None) -> np.ndarray:
        """Q(s, b) of every behaviour for some robots, in one batched evaluation (Eq. 9; SPEC §7).

        Args:
            states: s, feelings or sensations, shape (N, 8) for all robots, or (M, 8) with ``robots``.
            robots: robot indices, shape (M,), in [0, N) (repeats allowed); None means all N robots in order.

        Returns:
            Q-values, shape (N, 3) or (M, 3), float64 in (−1, 1); column order BEHAVIOURS.

        Raises:
            ValueError: a wrong shape, a non-finite state, a robot out of range, or unequal lengths.
        """
        s, r = self._check_states(states, robots)
        if r is None:
            Wh, wo = self.hidden, self.output
        else:
            idx = torch.from_numpy(r)
            Wh, wo = self.hidden.index_select(0, idx), self.output.index_select(0, idx)
        x = self._inputs(s)
        # Product-and-sum over the trailing axis: the same per-robot order of additions whatever M is.
        h = torch.tanh(self._beta * (Wh * x[:, None, None, :]).sum(-1))  # (M, 3, H): h = tanh(β W_h [s, 1])
        q = torch.tanh(self._beta * (wo * h).sum(-1))  # (M, 3): Q = tanh(β w_o · h), no output bias
        return q.numpy()

    def update(self, robots: Any, states: Any, behaviours: Any, targets: Any) -> np.ndarray:
        """One back-propagation step for the chosen behaviour's network of each listed robot (SPEC §7, Eq. 10).

        For each robot m, only network ``behaviours[m]`` changes, by ``w ← w − lr · ∂E/∂w`` with
        ``E = ½ (T − Q(s, b))²``; both layers' gradients are taken at the old weights.

        Args:
            robots: robot indices, shape (M,), distinct, in [0, N).
            states: s_{n−1}, the state at which the behaviour was chosen, shape (M, 8).
            behaviours: b, the behaviour chosen at trigger n−1, shape (M,), in [0, 3).
            targets: T = R_n + γ max_k Q(s_n, k) (see ``q_targets``), shape (M,).

        Returns:
            The errors T − Q(s, b) before the step, shape (M,), float64.

        Raises:
            ValueError: a wrong shape, a non-finite value, an index out of range, a repeated robot, or unequal
                lengths.
        """
        r = _index_array("robots", robots, self.n_robots, "robot")
        b = _index_array("behaviours", behaviours, len(BEHAVIOURS), "behaviour")
        s = _float_array("states", states, (None, N_STATE))
        T = _float_array("targets", targets, (None,))
        _same_length(robots=r, states=s, behaviours=b, targets=T)
        if len(np.unique(r)) != len(r):
            # Two steps on one network in one call would have no defined order.
            raise ValueError(f"robots={r.tolist()}: expected distinct robot indices (one update per robot)")
        ri, bi = torch.from_numpy(r), torch.from_numpy(b)
        Wh = self.hidden[ri, bi]  # (M, H, 9), a gathered copy
        wo = self.output[ri, bi]  # (M, H)
        x = self._inputs(s)  # (M, 9)
        beta = self._beta
        # Forward pass (Eq. 9's network), as in values().
        h = torch.tanh(beta * (Wh * x[:, None, :]).sum(-1))  # (M, H)
        q = torch.tanh(beta * (wo * h).sum(-1))  # (M,)
        err = torch.from_numpy(T) - q  # T − Q
        # Chain rule of E = ½ (T − Q)²: ∂E/∂z = −(T − Q)(1 − Q²) at the output's net input z = β w_o · h.
        dz = -err * (1.0 - q * q)  # (M,)
        grad_o = (dz * beta)[:, None] * h  # ∂E/∂w_o = ∂E/∂z · β h
        # ∂E/∂W_h[j, i] = ∂E/∂z · β w_o[j] · (1 − h_j²) · β x_i  (tanh(βa)' = β (1 − tanh²)).
        da = (dz * (beta * beta))[:, None] * wo * (1.0 - h * h)  # (M, H)
        grad_h = da[:, :, None] * x[:, None, :]  # (M, H, 9)
        self.hidden.index_put_((ri, bi), Wh - self._lr * grad_h)  # plain gradient step, lr = 0.3
        self.output.index_put_((ri, bi), wo - self._lr * grad_o)
        return err.numpy()

    def targets(self, rewards: Any, next_states: Any, robots: Any = None, discount: float | None = None) -> np.ndarray:
        """``T = R_n + γ · max_k Q(s_n, k)`` with the current networks (Eq. 10).

        Args:
            rewards: R_n, shape (M,) (or (N,) with robots None).
            next_states: s_n, shape (M, 8) (or (N, 8)).
            robots: robot indices, shape (M,); None means all N.
            discount: γ; None uses ``config.discount``.

        Returns:
            T, shape (M,), float64.
        """
        gamma = self.config.discount if discount is None else discount
        return q_targets(rewards, self.values(next_states, robots), gamma)

    def select(self, q_values: Any, rng_uniforms: Any) -> np.ndarray:
        """Boltzmann selection (Eq. 11) at ``config.temperature``; see the module function ``select``."""
        return select(q_values, rng_uniforms, self.config.temperature)

    def trigger(
        self,
        robots: Any,
        states: Any,
        rewards: Any,
        rng_uniforms: Any,
        prev_states: Any = None,
        prev_behaviours: Any = None,
        learn: Any = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Everything SPEC §7 does at trigger n, in its order, for the robots triggered on this step.

        1. T = R_n + γ max_k Q(s_n, k) with the networks as they are (Eq. 10);
        2. update the network of b_{n−1} at s_{n−1} towards T (robots with ``learn`` only: not at the first
           trigger of a trial);
        3. with the updated networks, choose b_n with probability ∝ exp(Q(s_n, b)/τ) (Eq. 11).

        Args:
            robots: triggered robot indices, shape (M,), distinct, in [0, N).
            states: s_n, shape (M, 8).
            rewards: R_n at this step, shape (M,).
            rng_uniforms: one U[0, 1) draw per robot from its own generator, shape (M,).
            prev_states: s_{n−1}, shape (M, 8); may be None when no robot learns.
            prev_behaviours: b_{n−1}, shape (M,); may be None when no robot learns.
            learn: bool mask, shape (M,): which robots have a previous trigger to learn from; None means all.
                Entries of prev_states/prev_behaviours where it is False are ignored.

        Returns:
            (b_n, Q(s_n, ·) after the update): shapes (M,) int64 and (M, 3) float64.

        Raises:
            ValueError: as ``values``, ``update`` and ``select``.
        """
        r = _index_array("robots", robots, self.n_robots, "robot")
        q_next = self.values(states, r)
        R = _float_array("rewards", rewards, (None,))
        _same_length(robots=r, rewards=R)
        mask = np.ones(len(r), dtype=bool) if learn is None else np.asarray(learn)
        if mask.dtype != bool or mask.shape != r.shape:
            raise ValueError(f"learn has dtype {mask.dtype} and shape {mask.shape}: expected a bool mask {r.shape}")
        if mask.any():
            if prev_states is None or prev_behaviours is None:
                raise ValueError("prev_states/prev_behaviours=None: expected arrays when some robot learns")
            ps = _float_array("prev_states", prev_states, (len(r), N_STATE))
            pb = np.asarray(prev_behaviours)
            _same_length(robots=r, prev_behaviours=pb)
            T = q_targets(R[mask], q_next[mask], self.config.discount)  # step 1, before any update
            self.update(r[mask], ps[mask], pb[mask], T)  # step 2
            q_next = self.values(states, r)  # step 3 uses the updated networks
        return self.select(q_next, rng_uniforms), q_next

    # ------------------------------------------------------------------------------------------------------

    def get_weights(self) -> dict[str, np.ndarray]:
        """Copies of all weights: ``{"hidden": (N, 3, H, 9), "output": (N, 3, H)}``, float64 numpy arrays.

        ``hidden[n, b, j, 8]`` is the weight of the bias input into hidden unit j of robot n's network b.
        """
        return {"hidden": self.hidden.numpy().copy(), "output": self.output.numpy().copy()}

    def set_weights(self, weights: dict[str, Any]) -> None:
        """Replaces all weights (copied in).

        Args:
            weights: ``{"hidden": (N, 3, H, 9), "output": (N, 3, H)}``, finite numbers.

        Raises:
            ValueError: missing or extra keys, a wrong shape or a non-finite weight.
        """
        if not isinstance(weights, dict) or set(weights) != {"hidden", "output"}:
            keys = sorted(weights) if isinstance(weights, dict) else type(weights).__name__
            raise ValueError(f"weights keys {keys}: expected a dict with exactly 'hidden' and 'output'")
        shape = (self.n_robots, len(BEHAVIOURS), self.config.hidden_units)
        hidden = _float_array("weights['hidden']", weights["hidden"], (*shape, N_INPUTS))
        output = _float_array("weights['output']", weights["output"], shape)
        self.hidden.copy_(torch.from_numpy(hidden))
        self.output.copy_(torch.from_numpy(output))
