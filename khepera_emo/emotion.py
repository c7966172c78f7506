"""The emotion model and the two reinforcement functions (SPEC §4, §5); the event detector is `triggering`.

Everything here is batched over robots: arrays carry the robot index on their leading axis and no Python
loop runs over robots. The two sums of the model (Eq. 4 and Eq. 7) use ``np.einsum``, whose per-row summation
order does not depend on how many rows there are, so a robot gives bit-for-bit the same values whichever
robots share its batch (SPEC §2); a BLAS matrix product would not (it picks kernels by batch size).

Public interface::

    from khepera_emo.emotion import EmotionModel, EMOTIONS, FEELINGS
    m = EmotionModel()                              # Table 1 + Table 2 (SPEC §4)
    m = EmotionModel(dependencies=[[0.8]], bias=[0.0])   # the one-emotion set-up of Fig. 2
    state = m.step(S)                               # S: (n_feelings,) or (N, n_feelings), values in [0, 1]
    R_e = emotion_reinforcement(state)              # Eq. 12-13
    R_s = sensation_reinforcement(S)                # Eq. 14 (SPEC §5's truncated model)
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import numpy as np

from khepera_emo import config as _config
from khepera_emo.config import EmotionConfig, RobotConfigs

__all__ = [
    "EMOTIONS",
    "FEELINGS",
    "EmotionModel",
    "EmotionState",
    "RobotEmotionModels",
    "emotion_model",
    "emotion_reinforcement",
    "emotion_values",
    "sensation_reinforcement",
    "truncated_emotions",
]

EMOTIONS: tuple[str, ...] = tuple(_config.EMOTION_NAMES)
"""Names of the paper's four emotions, in the order of the rows of Table 2 (SPEC §4)."""
FEELINGS: tuple[str, ...] = tuple(_config.FEELING_NAMES)
"""Names of the eight feelings/sensations, in the order of the columns of Table 2 (SPEC §3)."""

NONE = -1
_HUNGER, _SMELL = FEELINGS.index("hunger"), FEELINGS.index("smell")


def felt_hunger(hunger: np.ndarray, config: EmotionConfig) -> np.ndarray:
    """The hunger sensation as Eq. 5 takes it under `config.hunger_shape` (beyond the paper; "linear" is the paper).

    Args:
        hunger: (N,) the hunger sensation 1 − E.
        config: the emotion model's parameters.
    """
    if config.hunger_shape == "squared":
        return hunger * hunger
    if config.hunger_shape == "power":
        return hunger**config.hunger_exponent
    if config.hunger_shape == "below":  # felt only below the battery level b: (b − E) / b, with E = 1 − hunger
        battery = config.hunger_battery
        return np.maximum(0.0, (battery - (1.0 - hunger)) / battery)
    return hunger


def sated_smell(smell: np.ndarray, hunger: np.ndarray, config: EmotionConfig) -> np.ndarray:
    """The smell feeling under `config.smell_satiety` (beyond the paper; "none" is the paper).

    Args:
        smell: (N,) the smell feeling I_smell of Eq. 5.
        hunger: (N,) the hunger sensation 1 − E (the battery, not the shaped hunger feeling).
        config: the emotion model's parameters.
    """
    if config.smell_satiety == "hunger":
        return smell * hunger
    if config.smell_satiety == "below":
        return np.where(hunger > config.satiety_hunger, smell, 0.0)
    return smell


"""The value of ``dominant`` when no emotion is dominant (the neutral state)."""


# ----------------------------------------------------------------------------------------------------------
# Shared pieces of Eq. 4, Eq. 13 and Eq. 14.


def _unit_clamp(x: np.ndarray) -> np.ndarray:
    """Th[0,1](x) (Eq. 3), in place on a fresh array: two plain ufunc calls, cheaper than ``np.clip``."""
    np.maximum(x, 0.0, out=x)
    return np.minimum(x, 1.0, out=x)


def emotion_values(inputs: np.ndarray, dependencies: np.ndarray, bias: np.ndarray) -> np.ndarray:
    """Eq. 4's emotion values ``Th[0,1](B_e + Σ_f C_ef · x_f)`` for feelings or sensations ``x``.

    The full model feeds it feelings (Eq. 4); the truncated model of SPEC §5 feeds it sensations (Eq. 14 with
    Eq. 4's clamp). One function for both, so the two cannot drift apart.

    Args:
        inputs: x, shape (..., n_feelings), float64.
        dependencies: C_ef, shape (n_emotions, n_feelings), float64.
        bias: B_e, shape (n_emotions,), float64.

    Returns:
        The clamped values, shape (..., n_emotions), in [0, 1].
    """
    return _unit_clamp(bias + np.einsum("...f,ef->...e", inputs, dependencies))  # Eq. 4 with Eq. 3


def _signed_value(values: np.ndarray, index: np.ndarray, valence: np.ndarray) -> np.ndarray:
    """``sign(e) · values[e]`` at ``e = index`` (index ≥ 0); the shared last step of Eq. 13 and Eq. 14."""
    return valence[index] * _pick(values, index)


def _pick(values: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``values[..., index]`` row by row: one value per row of (..., n) values, at (...,) indices."""
    if values.ndim == 2:  # a batch: plain indexing, much cheaper than take_along_axis for small arrays
        return values[np.arange(len(values)), index]
    return np.take_along_axis(values, np.asarray(index)[..., None], axis=-1)[..., 0]


# ----------------------------------------------------------------------------------------------------------
# The emotion model (SPEC §4).


@dataclasses.dataclass(frozen=True, slots=True)
class EmotionState:
    """What one step of the emotion model produced, for every robot of the batch (SPEC §4).

    Shapes are for a batch of N robots; a model stepped with a 1-D sensation vector returns the same fields
    without the leading N axis (scalars for the per-robot fields). ``hormones``, ``intensities`` and ``step``
    are read-only: the model keeps them as its memory for the next step. The other arrays are the caller's.

    Attributes:
        feelings: I_f^n, feeling intensities, (N, n_feelings), in [0, 1] (Eq. 5).
        hormones: H_f^n, hormone values, (N, n_feelings); |H_f| ≤ max_f Σ_e |C_ef| (Eq. 6).
        intensities: I_e^n, emotion intensities, (N, n_emotions), in [0, 1] (Eq. 4).
        dominant: index of the dominant emotion (into EMOTIONS for the paper model), -1 for none, (N,) int.
        drive: A_f^n, the hormone drive of this step (Eq. 7), (N, n_feelings).
        gain: η_f^n, the hormone gain used this step (Eq. 8), (N, n_feelings), η_up or η_dn.
        step: n, the step number of each robot since its last reset (1 on the first step), (N,) int.
        valence: +1/−1 per emotion, (n_emotions,); what Eq. 13 needs (see ``emotion_reinforcement``).
    """

    feelings: np.ndarray
    hormones: np.ndarray
    intensities: np.ndarray
    dominant: np.ndarray
    drive: np.ndarray
    gain: np.ndarray
    step: np.ndarray
    valence: np.ndarray

    @property
    def dominant_intensity(self) -> np.ndarray:
        """I_{e*}, the dominant emotion's intensity, 0.0 where none is dominant; shape of ``dominant``."""
        picked = _pick(self.intensities, np.maximum(self.dominant, 0))
        return np.where(self.dominant >= 0, picked, 0.0)[()]


def _as_matrix(name: str, value: Any, ndim: int) -> tuple:
    """Converts an override (list, tuple, array) into nested tuples of floats, or raises a ValueError."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name}={value!r}: expected a {ndim}-D array of numbers ({error})") from None
    if array.ndim != ndim:
        raise ValueError(f"{name}={value!r}: expected a {ndim}-D array of numbers, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}={value!r}: expected finite numbers")
    if ndim == 1:
        return tuple(float(v) for v in array)
    return tuple(tuple(float(v) for v in row) for row in array)


def _readonly(*arrays: np.ndarray) -> None:
    for array in arrays:
        array.flags.writeable = False


class EmotionModel:
    """Gadanho & Hallam's emotion model with its hormone system (§2.2, Eq. 3–8, Table 1; SPEC §4), batched.

    Each call of ``step`` advances every robot of the batch by one control step n = 1, 2, ... in this order
    (SPEC §4; the loop of Eq. 7–8 is broken with the previous step's values):

    1. ``A_f^n = Σ_{e: I_e^{n-1} > Ith_a} C_ef · I_e^{n-1}``            (Eq. 7; ``I_e^0 = 0``)
    2. ``η_f^n = η_up if |A_f^n| > |H_f^{n-1}| else η_dn``             (Eq. 8; ``H_f^0 = 0``)
    3. ``H_f^n = η_f^n · H_f^{n-1} + (1 − η_f^n) · A_f^n``              (Eq. 6)
    4. ``I_f^n = Th[0,1](C_h · H_f^n + S_f^n)``                          (Eq. 5, Eq. 3)
    5. ``I_e^n = Th[0,1](B_e + Σ_f C_ef · I_f^n)``                       (Eq. 4, Eq. 3)
    6. ``dominant = argmax_e I_e^n`` (first on ties) if that ``I_e^n ≥ Ith_s``, else none (-1) (Eq. 13)

    Eq. 6's ``H_f^1 = 0`` needs no special case: with ``I_e^0 = 0`` every drive of step 1 is 0, so line 3
    gives ``H_f^1 = η · 0 + (1 − η) · 0 = 0`` (and line 2 gives η_dn, since 0 > 0 is false).

    The batch size N is fixed by ``n_robots`` or by the first ``step``; a later step with another N is an
    error. ``reset`` sends robots back to step 1.

    Args:
        config: the model's parameters; None means the paper's (Table 1 + Table 2).
        n_robots: fix the batch size now instead of at the first step.
        **overrides: replace fields of ``config``: ``ith_a``, ``ith_s``, ``c_h``, ``eta_up``, ``eta_dn``,
            ``dependencies`` (n_emotions × n_feelings), ``bias`` (n_emotions,), ``valence`` (+1/−1 per
            emotion). When ``dependencies`` changes the number of emotions and ``valence`` is not given, the
            valence defaults to +1 for the first emotion and −1 for the others (the paper's pattern:
            happiness first, then the negative ones).

    Raises:
        ValueError: an unknown parameter, a value out of range, non-finite numbers, or shapes of
            ``dependencies``, ``bias`` and ``valence`` that do not agree.

    Example:
        >>> m = EmotionModel(dependencies=[[0.8]], bias=[0.0])
        >>> float(m.step([1.0]).intensities[0])
        0.8
    """

    def __init__(self, config: EmotionConfig | None = None, *, n_robots: int | None = None, **overrides: Any):
        base = EmotionConfig() if config is None else config
        if not isinstance(base, EmotionConfig):
            raise ValueError(f"config={base!r}: expected an EmotionConfig or None")
        overrides = dict(overrides)
        for name, ndim in (("dependencies", 2), ("bias", 1), ("valence", 1)):
            if name in overrides:
                overrides[name] = _as_matrix(name, overrides[name], ndim)
        rows = overrides.get("dependencies", base.dependencies)
        if "valence" not in overrides and len(rows) != len(base.valence):
            overrides["valence"] = (1.0,) + (-1.0,) * (len(rows) - 1)
        cfg = _config.replace_checked(base, overrides) if overrides else base
        for name, ndim in (("dependencies", 2), ("bias", 1)):
            _as_matrix(name, getattr(cfg, name), ndim)  # EmotionConfig checks shapes, not finiteness
        self.config: EmotionConfig = cfg
        self._C = np.array(cfg.dependencies, dtype=np.float64)  # C_ef, (E, F)
        self._B = np.array(cfg.bias, dtype=np.float64)  # B_e, (E,)
        self._valence = np.array(cfg.valence, dtype=np.float64)  # sign(e), (E,)
        _readonly(self._C, self._B, self._valence)
        self._ith_a = float(cfg.ith_a)
        self._ith_s = float(cfg.ith_s)
        self._c_h = float(cfg.c_h)
        self._eta_up = float(cfg.eta_up)
        self._eta_dn = float(cfg.eta_dn)
        if n_robots is not None and (
            not isinstance(n_robots, (int, np.integer)) or isinstance(n_robots, bool) or n_robots < 1
        ):
            raise ValueError(f"n_robots={n_robots!r}: expected an integer >= 1 or None")
        self._fixed_n = None if n_robots is None else int(n_robots)
        self._n: int | None = None
        self._clear(self._fixed_n)

    # -- shape and parameters --------------------------------------------------------------------------

    @property
    def n_emotions(self) -> int:
        """Number of emotions (rows of the dependency matrix)."""
        return self._C.shape[0]

    @property
    def n_feelings(self) -> int:
        """Number of feelings, which is also the length of a sensation vector."""
        return self._C.shape[1]

    @property
    def n_robots(self) -> int | None:
        """The batch size N, or None while no step has fixed it."""
        return self._n

    @property
    def dependencies(self) -> np.ndarray:
        """C_ef, (n_emotions, n_feelings), read-only."""
        return self._C

    @property
    def bias(self) -> np.ndarray:
        """B_e, (n_emotions,), read-only."""
        return self._B

    @property
    def valence(self) -> np.ndarray:
        """sign(e), +1.0 or −1.0 per emotion, (n_emotions,), read-only."""
        return self._valence

    # -- state -----------------------------------------------------------------------------------------

    def _clear(self, n: int | None) -> None:
        self._n = n
        if n is None:
            self._I_prev = self._H_prev = self._step = self._rows = None
            return
        self._rows = np.arange(n)  # for picking one emotion per robot
        self._I_prev = np.zeros((n, self.n_emotions))  # I_e^0 = 0
        self._H_prev = np.zeros((n, self.n_feelings))  # H_f^0 = 0 (so that Eq. 6 gives H_f^1 = 0)
        self._step = np.zeros(n, dtype=np.int64)

    def reset(self, mask: Any = None) -> None:
        """Sends robots back to step 1: intensities, hormones and step counters to zero.

        Args:
            mask: None for every robot (a batch size set by the first step is forgotten, one given as
                ``n_robots`` is kept); otherwise a boolean array of shape (N,), True for the robots to reset.

        Raises:
            ValueError: the mask is not boolean of shape (N,).
        """
        if mask is None:
            self._clear(self._fixed_n)
            return
        mask = np.asarray(mask)
        if mask.dtype != np.bool_ or mask.ndim != 1:
            raise ValueError(f"mask: expected a 1-D boolean array, got dtype {mask.dtype}, shape {mask.shape}")
        if self._n is None:
            return  # no robot has stepped yet: all are at step 1 already
        if mask.shape != (self._n,):
            raise ValueError(f"mask: expected shape ({self._n},) for {self._n} robots, got {mask.shape}")
        # New arrays, not in-place writes: states already returned share the old ones.
        self._I_prev = np.where(mask[:, None], 0.0, self._I_prev)
        self._H_prev = np.where(mask[:, None], 0.0, self._H_prev)
        self._step = np.where(mask, 0, self._step)

    # -- the step --------------------------------------------------------------------------------------

    def _check_sensations(self, S: Any, validate: bool) -> np.ndarray:
        S = np.asarray(S, dtype=np.float64)
        F = self.n_feelings
        if S.ndim not in (1, 2) or S.shape[-1] != F or S.shape[0] == 0:
            raise ValueError(
                f"sensations: expected shape ({F},) for one robot or (N, {F}) for N >= 1 robots, got {S.shape}"
            )
        if validate:
            _check_unit_interval("sensations", S)
        return S

    def step(self, S: Any, *, validate: bool = True) -> EmotionState:
        """Advances every robot by one step of the emotion model (order and equations: see the class).

        Args:
            S: sensations S_f^n in [0, 1], shape (n_feelings,) for a batch of one robot or
                (N, n_feelings) for N robots.
            validate: check that S is finite and inside [0, 1] (one vectorised test). The trusted world core,
                whose sensations are in [0, 1] by construction, may pass False. Shapes are always checked.

        Returns:
            The new EmotionState; with a 1-D S, without the leading robot axis.

        Raises:
            ValueError: S has the wrong shape, a batch size other than the fixed N, NaN, or values outside
                [0, 1] (the message says which, and where).
        """
        S = self._check_sensations(S, validate)
        single = S.ndim == 1
        S2 = S[None, :] if single else S
        n = S2.shape[0]
        if self._n is None:
            self._clear(n)
        elif n != self._n:
            raise ValueError(f"sensations: batch of {n} robot(s), but this model steps {self._n} robot(s)")

        I_prev, H_prev = self._I_prev, self._H_prev
        active = np.where(I_prev > self._ith_a, I_prev, 0.0)  # Eq. 7: only emotions above Ith_a drive
        A = np.einsum("ne,ef->nf", active, self._C)  # Eq. 7
        eta = np.where(np.abs(A) > np.abs(H_prev), self._eta_up, self._eta_dn)  # Eq. 8
        H = eta * H_prev + (1.0 - eta) * A  # Eq. 6 (gives H^1 = 0 on step 1, see the class)
        departs = self.config.hunger_shape != "linear" or self.config.smell_satiety != "none"
        felt = self._departed(S2) if departs else S2  # beyond the paper, switched off by default
        I_f = _unit_clamp(self._c_h * H + felt)  # Eq. 5
        if self.config.smell_satiety != "none":  # beyond the paper: a fed robot's smell feeling
            I_f[:, _SMELL] = sated_smell(I_f[:, _SMELL], S2[:, _HUNGER], self.config)
        I_e = emotion_values(I_f, self._C, self._B)  # Eq. 4
        best = I_e.argmax(axis=1)  # first index on ties
        top = I_e[self._rows, best]
        dominant = np.where(top >= self._ith_s, best, NONE)  # Eq. 13: ∀e I_e < Ith_s → none
        step = self._step + 1
        _readonly(H, I_e, step)  # the model's memory for the next step: protect it from callers
        self._I_prev, self._H_prev, self._step = I_e, H, step

        if single:
            return EmotionState(I_f[0], H[0], I_e[0], dominant[0], A[0], eta[0], step[0], self._valence)
        return EmotionState(I_f, H, I_e, dominant, A, eta, step, self._valence)

    def _departed(self, S: np.ndarray) -> np.ndarray:
        """The sensations with the hunger shape applied (a copy): what Eq. 5 adds to the hormones."""
        if self.n_feelings != len(FEELINGS):
            raise ValueError(
                f"hunger_shape={self.config.hunger_shape!r}, smell_satiety={self.config.smell_satiety!r}: expected "
                f"the robot's {len(FEELINGS)} feelings, got {self.n_feelings}"
            )
        felt = S.copy()
        felt[:, _HUNGER] = felt_hunger(S[:, _HUNGER], self.config)
        return felt

    # -- the truncated model, for convenience ----------------------------------------------------------

    def truncated_emotions(self, S: Any, *, validate: bool = True) -> np.ndarray:
        """SPEC §5's truncated model with this model's C and B; see the module function."""
        return truncated_emotions(S, self, validate=validate)

    def sensation_reinforcement(self, S: Any, *, validate: bool = True) -> np.ndarray:
        """Eq. 14 with this model's C, B and valence; see the module function."""
        return sensation_reinforcement(S, self, validate=validate)


class RobotEmotionModels:
    """The emotion model of a batch whose robots differ in its config: one `EmotionModel` per group of robots that
    share a config (`RobotConfigs.groups`), each stepped on its own rows. A row's values do not depend on the rows
    beside it (the module's einsum), so each robot steps bit for bit as it would in a batch of its own setting.

    It steps, resets and returns states as an `EmotionModel` of N robots does; `emotion_model` makes one where the
    configs differ. The robots share the emotions' valence (`config.BATCH_FIELDS`).

    Args:
        configs: each robot's emotion config (`config.RobotConfigs`).
    """

    def __init__(self, configs: RobotConfigs):
        groups = configs.groups()
        self.models = [EmotionModel(config, n_robots=len(rows)) for config, rows in groups]
        self.rows = [rows for _, rows in groups]
        self.n = len(configs)

    @property
    def n_robots(self) -> int:
        """The batch size N."""
        return self.n

    def reset(self, mask: Any = None) -> None:
        """Sends the masked robots (None: every robot) back to step 1 (`EmotionModel.reset`)."""
        for model, rows in zip(self.models, self.rows, strict=True):
            model.reset(None if mask is None else np.asarray(mask)[rows])

    def step(self, S: Any, *, validate: bool = True) -> EmotionState:
        """Advances every robot by one step of its own model (`EmotionModel.step`), S of shape (N, n_feelings)."""
        S = np.asarray(S, dtype=np.float64)
        if S.ndim != 2 or S.shape[0] != self.n:
            raise ValueError(f"sensations of shape {S.shape}: expected ({self.n}, n_feelings) for {self.n} robots")
        states = [model.step(S[rows], validate=validate) for model, rows in zip(self.models, self.rows, strict=True)]
        joined = {}
        for field in ("feelings", "hormones", "intensities", "dominant", "drive", "gain", "step"):
            first = getattr(states[0], field)
            values = np.empty((self.n, *first.shape[1:]), dtype=first.dtype)
            for state, rows in zip(states, self.rows, strict=True):
                values[rows] = getattr(state, field)
            joined[field] = values
        _readonly(joined["hormones"], joined["intensities"], joined["step"])
        return EmotionState(**joined, valence=states[0].valence)


def emotion_model(configs: RobotConfigs) -> EmotionModel | RobotEmotionModels:
    """The emotion model of a batch's robots: an `EmotionModel` where they share one config, else a
    `RobotEmotionModels`."""
    if configs.uniform:
        return EmotionModel(configs.first, n_robots=len(configs))
    return RobotEmotionModels(configs)


def _check_unit_interval(name: str, x: np.ndarray) -> None:
    """Raises a ValueError unless every value of x is in [0, 1]; NaN fails both comparisons."""
    if x.min() >= 0.0 and x.max() <= 1.0:
        return
    nan = np.isnan(x)
    if nan.any():
        where = np.argwhere(nan)[:5].tolist()
        raise ValueError(f"{name}: contain NaN at index {where} (first 5 shown); expected values in [0, 1]")
    bad = np.argwhere((x < 0.0) | (x > 1.0))[:5]
    values = [float(x[tuple(i)]) for i in bad]
    raise ValueError(
        f"{name}: values outside [0, 1] at index {bad.tolist()} (first 5 shown): {values}; "
        f"min {float(x.min())}, max {float(x.max())}"
    )


# ----------------------------------------------------------------------------------------------------------
# Reinforcement (SPEC §5).


@functools.cache
def _paper_model() -> EmotionModel:
    """The paper's model (Table 1 + Table 2), used statelessly by the module-level Eq. 14 functions."""
    return EmotionModel()


def truncated_emotions(S: Any, model: EmotionModel | None = None, *, validate: bool = True) -> np.ndarray:
    """SPEC §5's truncated emotion model (Fig. 9): emotion values from sensations, no hormones, no memory.

    ``v_e = Th[0,1](B_e + Σ_f C_ef · S_f)``: Eq. 4 applied to the sensations (the same code as the full
    model's Eq. 4, via ``emotion_values``).

    Args:
        S: sensations in [0, 1], shape (..., n_feelings).
        model: whose C_ef and B_e to use; None for the paper's Table 2. Its state is not touched.
        validate: check that S is finite and inside [0, 1].

    Returns:
        v_e, shape (..., n_emotions), in [0, 1].

    Raises:
        ValueError: S has the wrong last dimension, NaN, or values outside [0, 1].
    """
    model = _paper_model() if model is None else model
    S = np.asarray(S, dtype=np.float64)
    if S.ndim < 1 or S.shape[-1] != model.n_feelings:
        raise ValueError(f"sensations: expected shape (..., {model.n_feelings}), got {S.shape}")
    if validate and S.size:
        _check_unit_interval("sensations", S)
    return emotion_values(S, model.dependencies, model.bias)


def sensation_reinforcement(S: Any, model: EmotionModel | None = None, *, validate: bool = True) -> np.ndarray:
    """Sensation-dependent reinforcement R_s (Eq. 14, Fig. 9; SPEC §5).

    ``R_s = sign(e*) · v_{e*}`` with ``e* = argmax_e v_e`` (first index on ties) over the truncated model's
    values ``v_e`` (``truncated_emotions``). Unlike Eq. 13 there is no selection threshold: the largest value
    is the reinforcement however small it is.

    Args:
        S: sensations in [0, 1], shape (..., n_feelings).
        model: whose C_ef, B_e and valence to use; None for the paper's Table 2.
        validate: check that S is finite and inside [0, 1].

    Returns:
        R_s in [−1, 1], shape S.shape[:-1] (a numpy scalar for a 1-D S).
    """
    model = _paper_model() if model is None else model
    v = truncated_emotions(S, model, validate=validate)  # SPEC §5: v_e (Eq. 14 with Eq. 4's clamp)
    best = v.argmax(axis=-1)  # Eq. 14: e* = argmax_e v_e
    return _signed_value(v, best, model.valence)[()]  # Eq. 14: sign(e*) · v_{e*}


def emotion_reinforcement(state: EmotionState) -> np.ndarray:
    """Emotion-dependent reinforcement R_e (Eq. 12–13; SPEC §5).

    ``R_e = 0`` where no emotion is dominant, else ``sign(e*) · I_{e*}`` for the dominant emotion e*, with
    the valence of the model that produced ``state``.

    Args:
        state: what ``EmotionModel.step`` returned.

    Returns:
        R_e in [−1, 1], shape of ``state.dominant`` (a numpy scalar for an unbatched state).
    """
    dominant = np.asarray(state.dominant)
    index = np.maximum(dominant, 0)
    signed = _signed_value(np.asarray(state.intensities), index, state.valence)  # Eq. 13
    return np.where(dominant >= 0, signed, 0.0)[()]  # Eq. 13: no dominant emotion → 0


def all_emotions_reinforcement(state: EmotionState) -> np.ndarray:
    """Reinforcement from every emotion at once (§3.7's test of Eq. 13's one-emotion choice; not the paper's
    controllers' reinforcement): ``Σ_e sign(e) · I_e``, each emotion's intensity with its valence, summed.

    Linear and unthresholded on purpose: §3.7 tests whether the nonlinearity of Eq. 13 (the dominant emotion
    alone, and none below Ith_s) helps, so the alternative is the plain signed sum (docs/departures.md, item 23).

    Args:
        state: what ``EmotionModel.step`` returned.

    Returns:
        The reinforcement in [−(n_emotions − 1), 1] for Table 2's one positive emotion; shape of ``state.dominant``.
    """
    return (np.asarray(state.intensities) @ np.asarray(state.valence, dtype=float))[()]
