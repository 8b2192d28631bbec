"""The probing grid: N_g x N_g cells over the region, indexed ``iy * N_g + ix``."""

from __future__ import annotations

import numpy as np

__all__ = ["cell_of", "occupied_cells"]


def cell_of(xy: np.ndarray, half_size_m: float, grid_size: int) -> np.ndarray:  # [n] int
    """Probing cell of each point ``xy`` [n, 2] (local ENU [m]) in ``[-h, h]^2``.

    The region is closed: points on its upper edges belong to the last row or column.
    """
    xy = np.asarray(xy, float)[:, :2]
    size = 2 * half_size_m / grid_size
    ij = np.clip(np.floor((xy + half_size_m) / size).astype(np.int64), 0, grid_size - 1)
    return ij[:, 1] * grid_size + ij[:, 0]


def occupied_cells(user_cells: np.ndarray, grid_size: int) -> np.ndarray:  # [N_g^2] bool
    """Cells holding at least one user: the arms of the bandit."""
    return np.bincount(user_cells, minlength=grid_size * grid_size) > 0
