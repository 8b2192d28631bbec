"""Confidence intervals over training seeds and paired episodes.

Every learned method is trained with several seeds and each seed's model runs the same
evaluation episodes, so a result is a table ``[S seeds, E episodes]``. Two sources of
noise enter a mean over that table: which seeds were drawn and which episodes.
:func:`crossed_interval` accounts for both, with the classical two-way crossed
random-effects decomposition; with one seed it is the ordinary paired t interval over
episodes, and with one episode a t interval over seeds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = [
    "Interval",
    "VERDICTS",
    "crossed_interval",
    "equivalence",
    "seeds_to_resolve",
    "t_interval",
    "variance_components",
    "verdict",
]

#: What a paired interval says about an expected ordering (``sparsepilot report``):
#: on the paper's side of zero; holding zero but not the paper's effect; holding both (the
#: data cannot tell the paper's effect from none); on the other side of zero.
VERDICTS = ("reproduces", "within noise", "underpowered", "does not reproduce")


@dataclass(frozen=True)
class Interval:
    """A mean with its two-sided confidence interval.

    Attributes
    ----------
    mean, low, high
        The estimate and the interval's ends (NaN where it cannot be estimated).
    dof
        Degrees of freedom of the t quantile (Satterthwaite's for a crossed table).
    seeds, episodes
        The table's shape.
    """

    mean: float
    low: float
    high: float
    dof: float
    seeds: int
    episodes: int

    @property
    def excludes_zero(self) -> bool:
        return bool(self.low > 0 or self.high < 0)

    def __str__(self) -> str:
        return f"{self.mean:+.2f} [{self.low:+.2f}, {self.high:+.2f}]"


def _interval(
    mean: float, variance: float, dof: float, confidence: float, seeds: int, episodes: int
) -> Interval:
    if not (np.isfinite(variance) and dof > 0):
        return Interval(mean, np.nan, np.nan, dof, seeds, episodes)
    half = stats.t.ppf(0.5 + confidence / 2, dof) * np.sqrt(max(variance, 0.0))
    return Interval(mean, mean - half, mean + half, dof, seeds, episodes)


def t_interval(values, confidence: float = 0.95) -> Interval:
    """Student-t interval of the mean of independent ``values`` (e.g. one per seed)."""
    x = np.asarray(values, float)
    n = len(x)
    if n == 0:
        return Interval(np.nan, np.nan, np.nan, 0, 0, 0)
    variance = x.var(ddof=1) / n if n > 1 else np.nan
    return _interval(float(x.mean()), variance, n - 1, confidence, n, 1)


def _mean_squares(x: np.ndarray) -> tuple[float, float, float]:
    """``MS_s``, ``MS_e``, ``MS_r`` of a two-way table ``[S >= 2, E >= 2]``."""
    s, e = x.shape
    mean = x.mean()
    seed_means, episode_means = x.mean(axis=1), x.mean(axis=0)
    ms_s = e * np.sum((seed_means - mean) ** 2) / (s - 1)
    ms_e = s * np.sum((episode_means - mean) ** 2) / (e - 1)
    residual = x - seed_means[:, None] - episode_means[None, :] + mean
    ms_r = np.sum(residual**2) / ((s - 1) * (e - 1))
    return float(ms_s), float(ms_e), float(ms_r)


def crossed_interval(table, confidence: float = 0.95) -> Interval:
    """Interval of the grand mean of ``table`` ``[S, E]`` (seeds x paired episodes).

    Model: ``x_se = mu + a_s + b_e + e_se`` with independent seed, episode and residual
    effects. With the mean squares ``MS_s``, ``MS_e``, ``MS_r`` of the two-way table,
    ``Var(mean) = (MS_s + MS_e - MS_r) / (S E)`` (each effect's share of its mean square
    taken out of the residual), with Satterthwaite's degrees of freedom, floored at the
    smallest mean square's (``min(S, E) - 1``). ``S = 1`` gives the
    paired t interval over episodes, ``E = 1`` the t interval over seeds.
    """
    x = np.asarray(table, float)
    if x.ndim != 2 or x.size == 0:
        raise ValueError(f"a crossed interval needs a [seeds, episodes] table, got {x.shape}")
    s, e = x.shape
    mean = float(x.mean())
    if s == 1 or e == 1:
        interval = t_interval(x.ravel(), confidence)
        return Interval(mean, interval.low, interval.high, interval.dof, s, e)
    ms_s, ms_e, ms_r = _mean_squares(x)
    # A negative combination (sampling noise when both effects are nil) is floored at the
    # residual's own share, the variance the table would have with no seed or episode effect.
    combined = max(ms_s + ms_e - ms_r, ms_r)
    terms = [(ms_s, s - 1), (ms_e, e - 1), (ms_r, (s - 1) * (e - 1))]
    denominator = sum(ms**2 / df for ms, df in terms)
    dof = combined**2 / denominator if denominator > 0 else np.inf
    # The residual's subtraction can push Satterthwaite's value below every mean square's
    # own degrees of freedom (below one with two seeds, a t quantile past 20); no
    # component is estimated on fewer than the smallest of them, the conservative floor.
    dof = max(dof, min(df for _, df in terms))
    return _interval(mean, combined / (s * e), dof, confidence, s, e)


def variance_components(table) -> tuple[float, float, float]:
    """The seed, episode and residual variances ``(sigma_s^2, sigma_e^2, sigma_r^2)`` of a
    table ``[S, E]`` under :func:`crossed_interval`'s model, each floored at zero.

    With one seed the seed variance is not estimable and is returned as zero (the episodes'
    spread is then all episode and residual: returned as the episode variance); with one
    episode, likewise for the episode variance.
    """
    x = np.asarray(table, float)
    if x.ndim != 2 or x.size < 2:
        raise ValueError(f"variance components need a [seeds, episodes] table, got {x.shape}")
    s, e = x.shape
    if s == 1:
        return 0.0, float(x.var(ddof=1)), 0.0
    if e == 1:
        return float(x.var(ddof=1)), 0.0, 0.0
    ms_s, ms_e, ms_r = _mean_squares(x)
    return max((ms_s - ms_r) / e, 0.0), max((ms_e - ms_r) / s, 0.0), ms_r


def seeds_to_resolve(table, effect: float, confidence: float = 0.95, most: int = 100) -> int | None:
    """The fewest training seeds at which the interval of ``table``'s mean, with its
    episodes as they are, would be narrower than ``|effect|``: short enough that it cannot
    hold both zero and ``effect``.

    From :func:`variance_components`: ``Var(mean) = sigma_s^2 / n + sigma_e^2 / E +
    sigma_r^2 / (n E)`` with ``n`` seeds, at the normal quantile (a planning figure, not a
    test). ``None`` where ``most`` seeds do not get there: the episodes' own variance then
    needs more episodes, not more seeds.
    """
    x = np.asarray(table, float)
    var_s, var_e, var_r = variance_components(x)
    e = x.shape[1]
    z = stats.norm.ppf(0.5 + confidence / 2)
    for n in range(1, most + 1):
        if 2 * z * np.sqrt(var_s / n + var_e / e + var_r / (n * e)) < abs(effect):
            return n
    return None


def equivalence(table, margin: float, confidence: float = 0.95) -> tuple[bool, Interval]:
    """Two one-sided tests: is ``table``'s mean within ``(-margin, margin)``?

    Each one-sided test at level ``1 - confidence`` is the ``1 - 2 (1 - confidence)``
    two-sided interval (90 % for the usual 95 %) lying inside the margin. Returns whether
    it does, and that interval.
    """
    interval = crossed_interval(table, 1 - 2 * (1 - confidence))
    inside = bool(np.isfinite(interval.low) and -margin < interval.low and interval.high < margin)
    return inside, interval


def verdict(interval: Interval, effect: float | None = None) -> str:
    """The verdict on an expected positive difference (:data:`VERDICTS`).

    ``reproduces`` where its interval lies above zero, ``does not reproduce`` where below;
    an interval holding zero is ``underpowered`` where it also holds ``effect`` (the
    paper's own difference, where it reports one: the data cannot tell that effect from
    none) and ``within noise`` otherwise.
    """
    if not np.isfinite(interval.low):
        return "underpowered" if effect is not None else "within noise"
    if interval.low > 0:
        return "reproduces"
    if interval.high < 0:
        return "does not reproduce"
    if effect is not None and interval.low <= effect <= interval.high:
        return "underpowered"
    return "within noise"
