"""The adaptive controller's associative memory and behaviour selection (SPEC §7; paper §3.3, Eq. 9–11).

Each robot owns one 9-10-1 feed-forward network per behaviour. A network maps a state ``s`` (8 feelings or
sensations) plus a constant bias input to ``Q(s, b)``, the expected discounted reinforcement of behaviour ``b``
(Eq. 9)::

    h = tanh(β · W_h @ [s, 1])        W_h: (10, 9), the last input is the bias 1
    Q = tanh(β · w_o · h)             w_o: (10,), no output bias, so a fresh network (W_h = 0) outputs exactly 0

It learns by one back-propagation step on ``E = ½ (T − Q(s_{n−1}, b))²`` towards ``T = R_n + γ · max_k Q(s_n, k)``
(Eq. 10), and the next behaviour is drawn with probability ``∝ exp(Q(s_n, b)/τ)`` (Eq. 11).

Networks are per robot (trials never share weights) but stored stacked in one torch float64 tensor
``params`` (N, 3, 10, 10) — W_h and w_o side by side, exposed as the views ``hidden`` (N, 3, 10, 9) and
``output`` (N, 3, 10) — so all robots triggered on one step are evaluated or updated in one batched call of a
fixed number of torch operations, without Python loops over robots; the networks run only on trigger steps.
Every sum is an elementwise product reduced over a trailing axis, never a BLAS matrix product (torch's bmm picks
batch-size-dependent kernels once a matrix has more than about 400 entries, e.g. at 20 hidden units), so a
robot's values and updates are the same to the last bit whichever robots share its call (SPEC §2).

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
from khepera_emo import seeding
from khepera_emo.config import BEHAVIOURS, ControllerConfig  # BEHAVIOURS: the order of every behaviour axis here
from khepera_emo.experience import ReplayMemory

__all__ = ["BEHAVIOURS", "N_INPUTS", "N_STATE", "QNetworks", "q_targets", "select"]

N_STATE = 8
"""State inputs of a network: the 8 feelings or sensations (SPEC §3, §7)."""
N_INPUTS = N_STATE + 1
"""Inputs of a network: the state plus a constant bias input 1, which comes last (SPEC §7)."""

_DTYPE = torch.float64


# ----------------------------------------------------------------------------------------------------------
# Input checks. Every error names the argument, what it got and what was expected.


def _float_array(name: str, value: Any, shape: tuple[int | None, ...]) -> np.ndarray:
    """``value`` as a C-contiguous float64 array of ``shape`` (None = any length), all finite."""
    try:
        arr = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name}: expected an array of numbers of shape {_shape_str(shape)}; got {value!r}") from err
    if arr.ndim != len(shape) or any(
        want is not None and got != want for got, want in zip(arr.shape, shape, strict=False)
    ):
        raise ValueError(f"{name} has shape {arr.shape}: expected {_shape_str(shape)}")
    if not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(f"{name}[{', '.join(map(str, bad))}]={float(arr[tuple(bad)])!r}: expected finite numbers")
    return arr


def _shape_str(shape: tuple[int | None, ...]) -> str:
    return "(" + ", ".join("M" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def _index_array(name: str, value: Any, high: int, what: str) -> np.ndarray:
    """``value`` as a 1-D int64 array of indices in [0, high)."""
    arr = np.asarray(value)
    if arr.dtype.kind == "b":
        raise ValueError(f"{name} is a boolean mask: expected {what} indices (use np.flatnonzero(mask))")
    if arr.ndim != 1:
        raise ValueError(f"{name} has shape {arr.shape}: expected a 1-D array of {what} indices")
    if arr.dtype.kind not in "iu" and arr.size:
        raise ValueError(f"{name} has dtype {arr.dtype}: expected integer {what} indices")
    arr = arr.astype(np.int64, copy=False)
    # One comparison catches both ends: a negative index read as unsigned is huge.
    if (arr.view(np.uint64) >= high).any():
        k = int(np.flatnonzero((arr < 0) | (arr >= high))[0])
        raise ValueError(f"{name}[{k}]={int(arr[k])}: expected {what} indices in [0, {high})")
    return arr


def _same_length(**arrays: np.ndarray) -> None:
    lengths = {name: len(a) for name, a in arrays.items()}
    if len(set(lengths.values())) > 1:
        raise ValueError(f"unequal lengths {lengths}: expected one entry per listed robot in each")


# ----------------------------------------------------------------------------------------------------------
# Eq. 10 and Eq. 11: small numpy functions, so the caller can use them without a QNetworks.


def q_targets(
    rewards: Any, next_q: Any, discount: float = ControllerConfig.discount, n_choices: int = len(BEHAVIOURS)
) -> np.ndarray:
    """The Q-learning targets ``T = R_n + γ · max_k Q(s_n, k)`` (Eq. 10; SPEC §7).

    Args:
        rewards: R_n, the reinforcement at the trigger step, shape (M,).
        next_q: Q(s_n, ·), the current networks' values of the new state, shape (M, n_choices).
        discount: γ in [0, 1) (§3.3: 0.9).
        n_choices: the choices each state has a value for (3: the behaviours).

    Returns:
        T, shape (M,), float64.

    Raises:
        ValueError: a shape, a non-finite value or the discount is wrong.
    """
    R = _float_array("rewards", rewards, (None,))
    Qn = _float_array("next_q", next_q, (None, n_choices))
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
    u = _uniforms(rng_uniforms)
    _same_length(q_values=Q, rng_uniforms=u)
    if Q.shape[1] < 1:
        raise ValueError(f"q_values has shape {Q.shape}: expected at least one behaviour column")
    if not (isinstance(temperature, (int, float, np.floating)) and np.isfinite(temperature) and temperature > 0):
        raise ValueError(f"temperature={temperature!r}: expected a finite number > 0")
    return _boltzmann(Q, u, float(temperature))


def _uniforms(value: Any) -> np.ndarray:
    u = _float_array("rng_uniforms", value, (None,))
    if ((u < 0) | (u >= 1)).any():
        k = int(np.flatnonzero((u < 0) | (u >= 1))[0])
        raise ValueError(f"rng_uniforms[{k}]={float(u[k])!r}: expected uniforms in [0, 1)")
    return u


def _boltzmann(Q: np.ndarray, u: np.ndarray, temperature: float) -> np.ndarray:
    """``select`` without its checks."""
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

    All weights live in one torch float64 tensor ``params`` of shape (N, 3, H, 10): columns 0–8 of hidden unit
    j's row are its input weights (``W_h[j]``, the bias weight last) and column 9 is its weight into the output
    (``w_o[j]``), so gathering or writing back a robot's network is one indexing call.

    Attributes:
        n_robots: N, the number of robots (batch slots).
        config: the ControllerConfig in use (hidden_units, beta, learning_rate, discount, temperature,
            init_output_scale).
        params: every weight, torch float64 (N, 3, H, 10).
        hidden: W_h, a view of ``params``, torch float64 (N, 3, H, 9); the last input column is the bias weight.
        output: w_o, a view of ``params``, torch float64 (N, 3, H).
    """

    def __init__(
        self,
        n_robots: int,
        seed: int | None = None,
        *,
        generators: Sequence[np.random.Generator] | None = None,
        config: ControllerConfig | None = None,
        beta: float | None = None,
        lr: float | None = None,
        hidden_units: int | None = None,
        n_state: int = N_STATE,
        n_choices: int = len(BEHAVIOURS),
        **overrides: Any,
    ) -> None:
        """Creates fresh networks: W_h = 0, w_o ~ U[−init_output_scale, init_output_scale] (SPEC §7).

        Args:
            n_robots: N ≥ 1.
            seed: used only without ``generators``: robot i's weights come from
                ``Generator(PCG64(SeedSequence(seed, spawn_key=(i, 1))))`` (SPEC §2's agent stream of robot i;
                ``seeding.agent_generators(seed, range(n_robots))``). None draws fresh entropy.
            generators: one numpy Generator per robot; robot i's output weights are drawn from
                ``generators[i]`` (3 × H uniforms, behaviour-major), so they do not depend on the batch. The
                generators are kept and drawn from again by ``reset`` when it is given none.
            config: the controller parameters; ControllerConfig() by default.
            beta: β of f(x) = tanh(β x) (ControllerConfig.beta, §3.3: 0.25).
            lr: the back-propagation step size (ControllerConfig.learning_rate, §3.3: 0.3).
            hidden_units: H (ControllerConfig.hidden_units, §3.3: 10).
            n_state: inputs per network besides the bias (8: the feelings or sensations, §3.3).
            n_choices: networks per robot, one per choice (3: the behaviours; an action-level controller's actions).
            **overrides: any other ControllerConfig field (e.g. ``init_output_scale=0.05``, ``discount=0.8``).
                All overrides go through ``config.replace_checked``.

        Raises:
            ValueError: a bad n_robots, seed, generator list or parameter.
        """
        for name, value in (("n_robots", n_robots), ("n_state", n_state), ("n_choices", n_choices)):
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1:
                raise ValueError(f"{name}={value!r}: expected an integer >= 1")
        cfg = config if config is not None else ControllerConfig()
        if not isinstance(cfg, ControllerConfig):
            raise ValueError(f"config={cfg!r}: expected a ControllerConfig or None")
        named = {"beta": beta, "learning_rate": lr, "hidden_units": hidden_units}
        for name, value in named.items():
            if value is not None:
                if name in overrides:
                    raise ValueError(f"{name} given twice (lr is learning_rate): expected it once")
                overrides[name] = value
        if overrides:
            cfg = _config.replace_checked(cfg, overrides)
        self.config: ControllerConfig = cfg
        self.n_robots = int(n_robots)
        self._beta = float(cfg.beta)
        self._lr = float(cfg.learning_rate)
        if generators is None:
            generators = seeding.agent_generators(seed, range(self.n_robots))
        else:
            generators = self._check_generators("generators", generators, self.n_robots)
        self._generators: list[np.random.Generator] = list(generators)
        self._linear = cfg.output_unit == "linear"
        # Lin's (1992) experience replay, when configured: each robot's newest transitions (SPEC §7's open choices).
        self.replay = ReplayMemory(self.n_robots, cfg.replay_capacity, n_state) if cfg.replay else None
        H = cfg.hidden_units
        self.params = torch.zeros((self.n_robots, n_choices, H, n_state + 2), dtype=_DTYPE)
        self._bind_views()
        # Spreads (gradient of hidden unit j, gradient of w_o[j]) over the 10 columns of its row (see _update).
        self._spread = torch.tensor([0] * (n_state + 1) + [1])
        self.reset(np.arange(self.n_robots))

    @property
    def n_state(self) -> int:
        """Inputs per network besides the bias (read off the parameters' shape: no state of its own to keep)."""
        return int(self.params.shape[-1]) - 2

    @property
    def n_choices(self) -> int:
        """Networks per robot: one per behaviour (or per action, for an action-level controller)."""
        return int(self.params.shape[1])

    def _bind_views(self) -> None:
        # hidden and output are views of params, so that one indexing call fetches or writes a whole network.
        self.hidden = self.params[..., :-1]
        self.output = self.params[..., -1]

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

    def _robots(self, robots: Any, *, distinct: bool = False) -> np.ndarray:
        r = _index_array("robots", robots, self.n_robots, "robot")
        if distinct and len(set(r.tolist())) != len(r):
            # Two steps on one network in one call would have no defined order.
            raise ValueError(f"robots={r.tolist()}: expected distinct robot indices (one per robot)")
        return r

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
        r = self._robots(robots, distinct=True)
        if generators is not None:
            gens = self._check_generators("generators", generators, len(r))
            for i, g in zip(r.tolist(), gens, strict=True):
                self._generators[i] = g
        H, scale = self.config.hidden_units, self.config.init_output_scale
        # One robot at a time: each robot's draws come from its own generator (SPEC §2). Reset is rare.
        draws = [self._generators[i].uniform(-scale, scale, size=(self.n_choices, H)) for i in r.tolist()]
        if draws:
            idx = torch.from_numpy(r)
            self.hidden[idx] = 0.0  # SPEC §7: input→hidden weights start at 0, so every network starts neutral
            self.output[idx] = torch.from_numpy(np.stack(draws))
        if self.replay is not None:
            self.replay.reset(r)

    # ------------------------------------------------------------------------------------------------------
    # The unchecked computations; the public methods check their arguments and call these.

    def _inputs(self, states: np.ndarray) -> np.ndarray:
        """``[β s, β, 1]``, shape (M, 10): the scaled network input β·[s, 1] and a 1 for the output column.

        Folding β into the input computes tanh(W_h (β x)) for tanh(β (W_h x)); with β = 0.25, a power of two,
        the two are equal to the last bit.
        """
        out = np.empty((len(states), self.n_state + 2))
        np.multiply(states, self._beta, out=out[:, : self.n_state])
        out[:, self.n_state] = self._beta  # the bias input 1, scaled
        out[:, -1] = 1.0
        return out

    def _values(self, states: np.ndarray, robots: np.ndarray | None) -> np.ndarray:
        """Eq. 9's network for all 3 behaviours of each robot: (M, 8) states → (M, 3) Q-values."""
        m, H = len(states), self.config.hidden_units
        P = self.params if robots is None else self.params.index_select(0, torch.from_numpy(robots))
        P = P.view(m, self.n_choices * H, self.n_state + 2)  # (M, 3H, 10): the three hidden layers side by side
        x = torch.from_numpy(self._inputs(states)[:, None, :-1])  # (M, 1, 9), β·[s, 1]
        # Product and trailing-axis sum, not bmm: the order of additions is the same for every M (SPEC §2).
        h = torch.tanh((P[..., :-1] * x).sum(2, keepdim=True))  # (M, 3H, 1): h = tanh(β W_h [s, 1])
        z = (P[..., -1:] * h).view(m, self.n_choices, H).sum(-1)  # (M, 3): w_o · h, no output bias
        if self._linear:
            return z.mul_(self._beta).numpy()  # Q = β w_o · h (the linear output unit)
        return torch.tanh(z.mul_(self._beta)).numpy()  # Q = tanh(β w_o · h)

    def _update(
        self, robots: np.ndarray, states: np.ndarray, behaviours: np.ndarray, targets: np.ndarray
    ) -> np.ndarray:
        """One gradient step on E = ½ (T − Q)² for network ``behaviours[m]`` of robot ``robots[m]``; T − Q."""
        m = len(states)
        index = (torch.from_numpy(robots), torch.from_numpy(behaviours))
        P = self.params[index]  # (M, H, 10): a gathered copy of each chosen network
        inputs = self._inputs(states)  # (M, 10): [β s, β, 1]
        # Forward pass, as in _values.
        x = torch.from_numpy(inputs[:, None, :-1])  # (M, 1, 9), β·[s, 1]
        h = torch.tanh((P[..., :-1] * x).sum(2, keepdim=True))  # (M, H, 1)
        wo = P[..., -1:]  # (M, H, 1)
        y = (wo * h).sum(1).mul_(self._beta)  # (M, 1): the output's net input β w_o · h
        q = (y if self._linear else torch.tanh(y)).numpy().reshape(m)  # (M,): Q(s, b)
        # Chain rule, with y = β w_o · h the output's net input and Q = tanh(y):
        #   ∂E/∂y = −(T − Q)(1 − Q²);  ∂E/∂w_o[j] = ∂E/∂y · β h_j;
        #   ∂E/∂W_h[j, i] = ∂E/∂y · β w_o[j] · β (1 − h_j²) · x_i = [β ∂E/∂y] · w_o[j] (1 − h_j²) · (β x_i).
        # The per-robot factor β ∂E/∂y is M numbers: numpy does that arithmetic with less call overhead.
        err = targets - q
        # β ∂E/∂y, (M,): a linear output unit has ∂Q/∂y = 1, tanh's 1 − Q².
        g = (-self._beta) * err if self._linear else (-self._beta) * err * (1.0 - q * q)
        g_inputs = torch.from_numpy((inputs * g[:, None])[:, None, :])  # (M, 1, 10): β ∂E/∂y · [β x, 1]
        per_unit = torch.cat((torch.addcmul(wo, wo * h, h, value=-1.0), h), dim=2)  # (M, H, 2): w_o (1 − h²), h
        # Row j of the gradient: per_unit[j, 0] · g_inputs[i] for the 9 input weights, per_unit[j, 1] · g for
        # w_o[j]; the step w ← w − lr ∂E/∂w (SPEC §7) is fused into one addcmul.
        new = torch.addcmul(P, per_unit.index_select(2, self._spread), g_inputs, value=-self._lr)
        self.params.index_put_(index, new)
        return err

    # ------------------------------------------------------------------------------------------------------

    def _check_states(self, name: str, states: Any, robots: Any) -> tuple[np.ndarray, np.ndarray | None]:
        if robots is None:
            return _float_array(name, states, (self.n_robots, self.n_state)), None
        r = self._robots(robots)
        s = _float_array(name, states, (None, self.n_state))
        _same_length(robots=r, **{name: s})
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
        s, r = self._check_states("states", states, robots)
        return self._values(s, r)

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
            The errors T − Q(s, b) before the step, shape (M,), float64 (for learning curves).

        Raises:
            ValueError: a wrong shape, a non-finite value, an index out of range, a repeated robot, or unequal
                lengths.
        """
        r = self._robots(robots, distinct=True)
        b = _index_array("behaviours", behaviours, self.n_choices, "behaviour")
        s = _float_array("states", states, (None, self.n_state))
        T = _float_array("targets", targets, (None,))
        _same_length(robots=r, states=s, behaviours=b, targets=T)
        return self._update(r, s, b, T)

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
        return q_targets(rewards, self.values(next_states, robots), gamma, self.n_choices)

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
        discounts: Any = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Everything SPEC §7 does at trigger n, in its order, for the robots triggered on this step.

        1. T = R_n + γ max_k Q(s_n, k) with the networks as they are (Eq. 10);
        2. update the network of b_{n−1} at s_{n−1} towards T (robots with ``learn`` only: there is no update
           at the first trigger of a trial);
        2b. with ``config.replay`` = k > 0 (Lin 1992): store the transition, then k times update the networks
           towards the targets of one stored transition each, drawn uniformly from the robot's memory with its
           own generator, the targets computed with the networks as they are then;
        3. with the updated networks, choose b_n with probability ∝ exp(Q(s_n, b)/τ) (Eq. 11).

        Args:
            robots: triggered robot indices, shape (M,), distinct, in [0, N).
            states: s_n, shape (M, 8).
            rewards: R_n at this step, shape (M,).
            rng_uniforms: one U[0, 1) draw per robot from its own generator, shape (M,).
            prev_states: s_{n−1}, shape (M, 8); may be None when no robot learns.
            prev_behaviours: b_{n−1}, shape (M,); may be None when no robot learns.
            learn: bool mask, shape (M,): which robots have a previous trigger to learn from; None means all.
                Rows of prev_states/prev_behaviours where it is False are ignored (they must still be valid).
            discounts: the bootstrap's discount per robot, shape (M,): γ for targets per trigger (None: γ for
                all, ``config.discount``), step_discount^τ for SMDP targets (with R_n their run's reward).

        Returns:
            (b_n, Q(s_n, ·) after the update): shapes (M,) int64 and (M, 3) float64.

        Raises:
            ValueError: as ``values``, ``update`` and ``select``; every argument is checked before any weight
                changes.
        """
        r = self._robots(robots, distinct=True)
        s = _float_array("states", states, (None, self.n_state))
        R = _float_array("rewards", rewards, (None,))
        _same_length(robots=r, states=s, rewards=R)
        u = _uniforms(rng_uniforms)
        _same_length(robots=r, rng_uniforms=u)
        mask = np.ones(len(r), dtype=bool) if learn is None else np.asarray(learn)
        if mask.dtype != bool or mask.shape != r.shape:
            raise ValueError(f"learn has dtype {mask.dtype} and shape {mask.shape}: expected a bool mask {r.shape}")
        q_next = self._values(s, r)
        if mask.any():
            if prev_states is None or prev_behaviours is None:
                raise ValueError("prev_states/prev_behaviours=None: expected arrays when some robot learns")
            ps = _float_array("prev_states", prev_states, (None, self.n_state))
            pb = _index_array("prev_behaviours", prev_behaviours, self.n_choices, "behaviour")
            _same_length(robots=r, prev_states=ps, prev_behaviours=pb)
            if discounts is None:
                T = R[mask] + self.config.discount * q_next[mask].max(axis=1)  # step 1 (Eq. 10), before any update
            else:
                d = _float_array("discounts", discounts, (None,))
                _same_length(robots=r, discounts=d)
                d = d[mask]
                T = R[mask] + d * q_next[mask].max(axis=1)  # step 1, the SMDP bootstrap (see `discounts`)
            self._update(r[mask], ps[mask], pb[mask], T)  # step 2
            if self.replay is not None:  # step 2b
                d = np.full(int(mask.sum()), self.config.discount) if discounts is None else d
                self._replay(r[mask], ps[mask], pb[mask], R[mask], s[mask], d)
            q_next = self._values(s, r)  # step 3 uses the updated networks
        return _boltzmann(q_next, u, self.config.temperature), q_next  # step 3 (Eq. 11)

    def terminal(self, robots: Any, states: Any, behaviours: Any, targets: Any) -> None:
        """A terminal transition for some robots (beyond the paper: a death that costs): network `behaviours[m]`
        of robot `robots[m]` one step towards `targets[m]` at `states[m]` (Eq. 10 with no successor); with replay,
        the transition is stored (its discount 0) and `config.replay` stored ones are replayed, as at a trigger.

        Args:
            robots: (M,) robot indices.
            states: (M, 8) the state at each robot's last trigger.
            behaviours: (M,) the behaviour it chose there.
            targets: (M,) the terminal values.
        """
        robots = np.asarray(robots, dtype=np.int64)
        states = np.asarray(states, dtype=np.float64)
        behaviours = np.asarray(behaviours, dtype=np.int64)
        targets = np.asarray(targets, dtype=np.float64)
        self._update(robots, states, behaviours, targets)
        if self.replay is not None:
            self._replay(robots, states, behaviours, targets, states, np.zeros(len(robots)))

    def _replay(
        self,
        robots: np.ndarray,
        states: np.ndarray,
        behaviours: np.ndarray,
        rewards: np.ndarray,
        next_states: np.ndarray,
        discounts: np.ndarray,
    ) -> None:
        """Step 2b of `trigger`: store each robot's transition, then replay `config.replay` stored ones each."""
        memory = self.replay
        memory.add(robots, states, behaviours, rewards, next_states, discounts)
        rows = memory.draw(robots, self.config.replay, self._generators)  # (M, k)
        for j in range(rows.shape[1]):
            picked = rows[:, j]
            targets = memory.rewards[robots, picked] + memory.discounts[robots, picked] * self._values(
                memory.next_states[robots, picked], robots
            ).max(axis=1)  # Eq. 10 with the networks as they are now
            self._update(robots, memory.states[robots, picked], memory.behaviours[robots, picked], targets)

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
        shape = (self.n_robots, self.n_choices, self.config.hidden_units)
        hidden = _float_array("weights['hidden']", weights["hidden"], (*shape, self.n_state + 1))
        output = _float_array("weights['output']", weights["output"], shape)
        self.hidden.copy_(torch.from_numpy(hidden))
        self.output.copy_(torch.from_numpy(output))
