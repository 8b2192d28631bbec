"""How close one radio map is to a reference made of several seeds' maps: the twin-parity
metrics (:mod:`sparsepilot.studies.twin_parity`), pure functions of the maps.

Every share is over the outdoor cells (those whose centre lies in no building of our
scene; the reference's maps carry the same mask). A cell is *reached* where its path gain
is positive (any ray arrived) and *covered* where its RSS is at least the threshold. The
reference is the mean path gain of its maps (one per seed); its own spread, the noise any
map of that many samples has, is measured on the same maps:

- ``ref_reach_std``, ``ref_coverage_std``: the standard deviation across the seeds of one
  map's reach and coverage (ddof 1);
- ``ref_agreement``, ``ref_median_abs_db``, ``ref_p90_abs_db``: each seed's map against
  the mean of the other seeds' (leave one out, so that no map is compared with itself),
  averaged over the seeds.

A map is compared with the reference as one map of the same estimator (``against="seeds"``:
its reach and coverage against the mean over the seeds of one map's, a paper-mode map) or
as an estimate of the converged map (``against="mean"``: against the mean map's own, a
converged-mode map). Its cell decisions and dB errors are always against the mean map.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .radiomap import RadioMap

__all__ = [
    "MapParity",
    "PARITY_COLUMNS",
    "abs_db",
    "agreement",
    "coverage",
    "map_parity",
    "mean_map",
    "reach",
    "samples_label",
]


def reach(path_gain: np.ndarray, outdoor: np.ndarray) -> float:
    """Share of the ``outdoor`` cells ``[n_y, n_x]`` that ``path_gain`` ``[n_y, n_x]``
    reaches (gain > 0), in [0, 1]."""
    return float((path_gain[outdoor] > 0).mean())


def coverage(rss_dbm: np.ndarray, outdoor: np.ndarray, threshold_dbm: float) -> float:
    """Share of the ``outdoor`` cells whose RSS ``[n_y, n_x]`` [dBm] is at least
    ``threshold_dbm``, in [0, 1]."""
    return float((rss_dbm[outdoor] >= threshold_dbm).mean())


def agreement(
    rss_a_dbm: np.ndarray, rss_b_dbm: np.ndarray, outdoor: np.ndarray, threshold_dbm: float
) -> float:
    """Share of the ``outdoor`` cells where two maps ``[n_y, n_x]`` [dBm] make the same
    coverage decision (both at least ``threshold_dbm``, or both below), in [0, 1]."""
    same = (rss_a_dbm >= threshold_dbm) == (rss_b_dbm >= threshold_dbm)
    return float(same[outdoor].mean())


def abs_db(path_gain_a: np.ndarray, path_gain_b: np.ndarray, outdoor: np.ndarray) -> np.ndarray:
    """``[k]`` [dB] ``|10 log10(a / b)|`` of two path gains ``[n_y, n_x]`` over the ``k``
    outdoor cells both reach, in row-major order."""
    both = outdoor & (path_gain_a > 0) & (path_gain_b > 0)
    return np.abs(10.0 * np.log10(path_gain_a[both] / path_gain_b[both]))


def _median_p90(values: np.ndarray) -> tuple[float, float]:
    """The median and 90th percentile of ``values`` [dB]; NaN for none."""
    if values.size == 0:
        return float("nan"), float("nan")
    return float(np.median(values)), float(np.percentile(values, 90))


def _nanmean(values: Sequence[float]) -> float:
    """The mean of the finite ``values``; NaN where none is."""
    finite = [v for v in values if np.isfinite(v)]
    return float(np.mean(finite)) if finite else float("nan")


def mean_map(maps: Sequence[RadioMap]) -> RadioMap:
    """The mean path gain of ``maps`` (one transmitter, one grid): the reference of
    several seeds, with the first map's grid, transmitter, mask and clipping.

    Raises
    ------
    ValueError
        If no map is given, or their shapes differ.
    """
    if not maps:
        raise ValueError("a mean of no map")
    first = maps[0]
    if any(m.path_gain.shape != first.path_gain.shape for m in maps):
        raise ValueError("maps of different shapes")
    gain = np.mean([m.path_gain.astype(np.float64) for m in maps], axis=0)  # [n_y, n_x]
    metadata = {**first.metadata, "seeds_averaged": len(maps)}
    return RadioMap(first.grid, first.transmitter, gain, first.indoor, first.rss_clip_dbm, metadata)


@dataclass(frozen=True)
class MapParity:
    """One map against a reference of several seeds' maps.

    Shares are in [0, 1], differences in percentage points (ours minus the reference's),
    errors in dB over the outdoor cells both reach.

    Attributes
    ----------
    reach, coverage
        The map's own.
    ref_reach, ref_coverage
        The reference's: the mean over its seeds of one map's (``against="seeds"``), or
        its mean map's (``against="mean"``).
    ref_reach_std, ref_coverage_std
        Their standard deviation across the reference's seeds (its seed spread).
    reach_diff_pp, coverage_diff_pp
        ``100 * (reach - ref_reach)``, ``100 * (coverage - ref_coverage)`` [pp].
    agreement
        The share of outdoor cells whose coverage decision equals the mean map's.
    ref_agreement
        The reference's self-agreement: a seed's map against the mean of the others'.
    median_abs_db, p90_abs_db
        The median and 90th percentile of ``|dB|`` against the mean map.
    ref_median_abs_db, ref_p90_abs_db
        The same of a seed's map against the mean of the others'.
    cells_both
        The outdoor cells both the map and the mean map reach.
    """

    reach: float
    ref_reach: float
    ref_reach_std: float
    reach_diff_pp: float
    coverage: float
    ref_coverage: float
    ref_coverage_std: float
    coverage_diff_pp: float
    agreement: float
    ref_agreement: float
    median_abs_db: float
    p90_abs_db: float
    ref_median_abs_db: float
    ref_p90_abs_db: float
    cells_both: int


#: The columns of :class:`MapParity`, in its order (the study's per-position table).
PARITY_COLUMNS = tuple(MapParity.__dataclass_fields__)


def map_parity(
    radio_map: RadioMap,
    references: Sequence[RadioMap],
    threshold_dbm: float,
    against: Literal["seeds", "mean"],
) -> MapParity:
    """``radio_map`` against the reference of ``references`` (one map per seed, at least
    two), at the coverage threshold ``threshold_dbm`` [dBm]; see the module's docstring.

    Raises
    ------
    ValueError
        If fewer than two reference maps are given, or the maps' shapes differ.
    """
    n = len(references)
    if n < 2:
        raise ValueError(f"a reference of {n} map: its spread needs at least two seeds")
    mean = mean_map(references)
    if radio_map.path_gain.shape != mean.path_gain.shape:
        raise ValueError("the map and its reference are of different shapes")
    outdoor, threshold = ~mean.indoor, threshold_dbm
    reaches = np.array([reach(m.path_gain, outdoor) for m in references])
    covers = np.array([coverage(m.rss_dbm, outdoor, threshold) for m in references])
    total = np.sum([m.path_gain.astype(np.float64) for m in references], axis=0)
    self_agree, self_median, self_p90 = [], [], []
    for m in references:
        rest = (total - m.path_gain) / (n - 1)  # [n_y, n_x] the others' mean
        rest = np.where(rest > 0, rest, 0.0)  # float rounding of a difference
        others = RadioMap(m.grid, m.transmitter, rest, m.indoor, m.rss_clip_dbm)
        self_agree.append(agreement(m.rss_dbm, others.rss_dbm, outdoor, threshold))
        median, p90 = _median_p90(abs_db(m.path_gain, rest, outdoor))
        self_median.append(median)
        self_p90.append(p90)
    if against == "seeds":
        ref_reach, ref_coverage = float(reaches.mean()), float(covers.mean())
    else:
        ref_reach = reach(mean.path_gain, outdoor)
        ref_coverage = coverage(mean.rss_dbm, outdoor, threshold)
    own_reach = reach(radio_map.path_gain, outdoor)
    own_coverage = coverage(radio_map.rss_dbm, outdoor, threshold)
    errors = abs_db(radio_map.path_gain, mean.path_gain, outdoor)
    median, p90 = _median_p90(errors)
    return MapParity(
        reach=own_reach,
        ref_reach=ref_reach,
        ref_reach_std=float(reaches.std(ddof=1)),
        reach_diff_pp=100.0 * (own_reach - ref_reach),
        coverage=own_coverage,
        ref_coverage=ref_coverage,
        ref_coverage_std=float(covers.std(ddof=1)),
        coverage_diff_pp=100.0 * (own_coverage - ref_coverage),
        agreement=agreement(radio_map.rss_dbm, mean.rss_dbm, outdoor, threshold),
        ref_agreement=float(np.mean(self_agree)),
        median_abs_db=median,
        p90_abs_db=p90,
        ref_median_abs_db=_nanmean(self_median),
        ref_p90_abs_db=_nanmean(self_p90),
        cells_both=int(errors.size),
    )


def samples_label(samples: int) -> str:
    """``"100k"``, ``"1M"``, ``"10M"``, ``"2.5M"``: a sample count in a few characters."""
    for scale, suffix in ((1_000_000_000, "G"), (1_000_000, "M"), (1_000, "k")):
        if samples >= scale and samples % (scale // 10) == 0:
            return f"{samples / scale:g}{suffix}"
    return f"{samples:,}"
