"""Which users report, and what a cell's reports say (the paper's Sec. III-B)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["probe_users", "CellReport", "report_cells"]


def probe_users(
    user_cells: np.ndarray, cells: np.ndarray, users_per_cell: int, rng: np.random.Generator
) -> list[np.ndarray]:
    """In each probed cell, ``users_per_cell`` users drawn uniformly without replacement
    (all of them where fewer). The draw sees only where users are, never their RSS."""
    chosen = []
    for cell in cells:
        members = np.flatnonzero(user_cells == cell)
        if len(members) > users_per_cell:
            members = np.sort(rng.choice(members, size=users_per_cell, replace=False))
        chosen.append(members)
    return chosen


@dataclass(frozen=True)
class CellReport:
    """Statistics of the probed cells, one entry per cell.

    Attributes
    ----------
    cells
        ``[k]`` probed cells.
    outage
        ``o_m``: share of probed users below the threshold.
    deficiency
        ``d_m``: mean of ``clip(max(0, tau - r) / D_max, 0, 1)``.
    badness
        ``q~_m = alpha o_m + (1 - alpha) d_m``.
    reports
        ``[k]`` how many users reported in each cell (the measurement count's terms).
    """

    cells: np.ndarray
    outage: np.ndarray
    deficiency: np.ndarray
    badness: np.ndarray
    reports: np.ndarray

    @property
    def measurements(self) -> int:
        return int(self.reports.sum())


def report_cells(
    cells: np.ndarray,
    rss_dbm: list[np.ndarray],
    threshold_dbm: float,
    deficiency_max_db: float,
    alpha: float,
) -> CellReport:
    """Per-cell outage, deficiency and badness from the probed users' reported RSS [dBm].

    A cell with no report (it cannot happen for an occupied cell, but a report can be
    lost to delay) keeps zero badness and zero reports.
    """
    k = len(cells)
    outage, deficiency, reports = np.zeros(k), np.zeros(k), np.zeros(k, np.int64)
    for i, rss in enumerate(rss_dbm):
        rss = np.asarray(rss, float)
        reports[i] = len(rss)
        if len(rss):
            outage[i] = np.mean(rss < threshold_dbm)
            deficiency[i] = np.mean(
                np.clip(np.maximum(0.0, threshold_dbm - rss) / deficiency_max_db, 0.0, 1.0)
            )
    badness = alpha * outage + (1 - alpha) * deficiency
    return CellReport(np.asarray(cells, np.int64), outage, deficiency, badness, reports)
