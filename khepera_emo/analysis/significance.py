"""The statistical tests every verdict uses (`claims`): Welch's difference of means, the paired difference, TOST
equivalence, the ratio of two means, and the trend of a series — each returning the effect and a one-sided p.

Non-finite values (a distance with no interval to measure, a run length with no run) are left out of each test; a
sample whose values are all equal has variance 0, and its p is then 0 or 1 by the sign of the effect.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

LEVEL = 0.95  # the confidence of every interval the verdicts print


def finite(values: np.ndarray) -> np.ndarray:
    """The finite values of an array, as floats."""
    values = np.asarray(values, dtype=float)
    return values[np.isfinite(values)]


def variance(values: np.ndarray) -> float:
    """The sample variance (ddof 1), exactly 0 when every value is the same (numpy's can be 1e-34 then)."""
    return 0.0 if np.ptp(values) == 0 else float(values.var(ddof=1))


def welch(a: np.ndarray, b: np.ndarray, shift: float = 0.0) -> tuple[float, float, float]:
    """mean(a) − mean(b), the half-width of its Welch CI, and the one-sided p of H0: a − b ≤ −shift.

    With shift 0 a small p says a > b; with shift m > 0 it says a > b − m (non-inferiority within m).
    """
    a, b = finite(a), finite(b)
    difference = float(a.mean() - b.mean()) if len(a) and len(b) else math.nan
    if len(a) < 2 or len(b) < 2:
        return difference, math.nan, math.nan
    va, vb = variance(a) / len(a), variance(b) / len(b)
    se = math.sqrt(va + vb)
    if se == 0:
        return difference, 0.0, 0.0 if difference + shift > 0 else 1.0
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    half = float(stats.t.ppf(0.5 + LEVEL / 2, df) * se)
    p = float(stats.t.sf((difference + shift) / se, df))
    return difference, half, p


def contrast(samples: list[np.ndarray], weights: list[float]) -> tuple[float, float, float]:
    """A weighted sum of independent means, Σ w_i · mean(x_i), its Welch CI half-width (Satterthwaite's degrees of
    freedom), and the one-sided p of H0: the sum ≤ 0. `welch(a, b)` is the contrast of [a, b] with weights [1, −1]."""
    samples = [finite(x) for x in samples]
    if any(len(x) == 0 for x in samples):
        return math.nan, math.nan, math.nan
    estimate = float(sum(w * x.mean() for w, x in zip(weights, samples, strict=True)))
    if any(len(x) < 2 for x in samples):
        return estimate, math.nan, math.nan
    parts = [w * w * variance(x) / len(x) for w, x in zip(weights, samples, strict=True)]
    se = math.sqrt(sum(parts))
    if se == 0:
        return estimate, 0.0, 0.0 if estimate > 0 else 1.0
    df = sum(parts) ** 2 / sum(v * v / (len(x) - 1) for v, x in zip(parts, samples, strict=True) if v > 0)
    half = float(stats.t.ppf(0.5 + LEVEL / 2, df) * se)
    return estimate, half, float(stats.t.sf(estimate / se, df))


def different(a: np.ndarray, b: np.ndarray) -> float:
    """The two-sided Welch p of H0: mean(a) = mean(b) (NaN where a test cannot be made; 1 for two samples without
    spread and with the same mean, which no test can tell apart)."""
    d, half, above = welch(a, b)
    if half == 0.0 and d == 0.0:
        return 1.0
    return math.nan if math.isnan(above) else 2.0 * min(above, 1.0 - above)


def paired(after: np.ndarray, before: np.ndarray) -> tuple[float, float, float]:
    """mean(after − before) over pairs, its CI half-width, and the one-sided p of H0: after − before ≤ 0."""
    differences = finite(np.asarray(after, dtype=float) - np.asarray(before, dtype=float))
    mean = float(differences.mean()) if len(differences) else math.nan
    if len(differences) < 2:
        return mean, math.nan, math.nan
    sd = math.sqrt(variance(differences))
    if sd == 0:
        return mean, 0.0, 0.0 if mean > 0 else 1.0
    se = sd / math.sqrt(len(differences))
    half = float(stats.t.ppf(0.5 + LEVEL / 2, len(differences) - 1) * se)
    return mean, half, float(stats.t.sf(mean / se, len(differences) - 1))


def tost(a: np.ndarray, b: np.ndarray, margin: float) -> tuple[float, float, float]:
    """Two one-sided Welch tests of equivalence (Schuirmann 1987): mean(a) − mean(b), its CI half-width, and the p of
    H0: |a − b| ≥ margin (the larger of the two one-sided p's). A small p says the two differ by less than the
    margin; a large one says nothing either way (too few trials, or a real difference)."""
    difference, half, above = welch(a, b, shift=margin)  # H0: a − b ≤ −margin
    _, _, below = welch(b, a, shift=margin)  # H0: b − a ≤ −margin, i.e. a − b ≥ margin
    p = math.nan if math.isnan(above) or math.isnan(below) else max(above, below)
    return difference, half, p


def ratio_ci(numerator: np.ndarray, denominator: np.ndarray) -> tuple[float, float]:
    """The 95 % CI of mean(numerator) / mean(denominator): the delta method on the log of the ratio, with Welch's
    degrees of freedom; NaN where a sample has fewer than two values or a mean is not positive."""
    a, b = finite(numerator), finite(denominator)
    if len(a) < 2 or len(b) < 2 or a.mean() <= 0 or b.mean() <= 0:
        return math.nan, math.nan
    ratio = a.mean() / b.mean()
    va, vb = variance(a) / len(a) / a.mean() ** 2, variance(b) / len(b) / b.mean() ** 2  # of log(mean)
    if va + vb == 0:
        return float(ratio), float(ratio)
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    half = float(stats.t.ppf(0.5 + LEVEL / 2, df) * math.sqrt(va + vb))
    return float(ratio * math.exp(-half)), float(ratio * math.exp(half))


def largest(ps: list[float]) -> float:
    """The largest of some p-values: NaN when there are none or one is NaN (a test could not be made)."""
    return math.nan if not ps or any(math.isnan(p) for p in ps) else max(ps)
