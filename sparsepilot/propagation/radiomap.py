"""The radio map: an immutable result of a solver, with its derived quantities."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .grid import RadioGrid
from .transmitter import Transmitter

__all__ = ["RadioMap"]


@dataclass(frozen=True, eq=False)
class RadioMap:
    """Path gain of one transmitter over a grid.

    Attributes
    ----------
    grid
        The cells.
    transmitter
        The source.
    path_gain
        ``[n_y, n_x]`` linear path gain (received over transmitted power, isotropic
        receiver), 0 where nothing arrives; read-only.
    indoor
        ``[n_y, n_x]`` cells whose centre lies inside a building; read-only.
    rss_clip_dbm
        ``(low, high)`` [dBm] applied to :attr:`rss_dbm`.
    metadata
        Engine, fidelity, samples, seed, depth, mechanisms, timing.
    """

    grid: RadioGrid
    transmitter: Transmitter
    path_gain: np.ndarray
    indoor: np.ndarray
    rss_clip_dbm: tuple[float, float]
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for array in (self.path_gain, self.indoor):
            array.setflags(write=False)

    @property
    def path_gain_db(self) -> np.ndarray:  # [n_y, n_x] [dB], -inf where not reached
        with np.errstate(divide="ignore"):
            return 10.0 * np.log10(self.path_gain)

    @property
    def rss_dbm(self) -> np.ndarray:  # [n_y, n_x] [dBm], clipped
        low, high = self.rss_clip_dbm
        return np.clip(self.transmitter.power_dbm + self.path_gain_db, low, high)

    @property
    def reached(self) -> np.ndarray:  # [n_y, n_x] bool
        return self.path_gain > 0

    def coverage_share(self, threshold_dbm: float, outdoor_only: bool = True) -> float:
        """Share of (outdoor) cells with RSS at or above ``threshold_dbm``."""
        covered = self.rss_dbm >= threshold_dbm
        if outdoor_only:
            return float(covered[~self.indoor].mean())
        return float(covered.mean())

    def rss_at_cells(self, cells: np.ndarray) -> np.ndarray:  # [m] [dBm]
        """RSS at flat cell indices (``iy * n + ix``): the per-user read of the environment,
        without converting the whole map."""
        gain = self.path_gain.reshape(-1)[cells]
        with np.errstate(divide="ignore"):
            rss = self.transmitter.power_dbm + 10.0 * np.log10(gain)
        return np.clip(rss, *self.rss_clip_dbm)

    def rss_at(self, points: np.ndarray) -> np.ndarray:  # [m] [dBm]
        """RSS of receivers at ``points`` [m, 2+], read from the cell each lies in.

        Points outside the region get the lower clip.
        """
        index = self.grid.flat_index(points)
        values = self.rss_dbm.reshape(-1)[np.maximum(index, 0)]
        return np.where(index >= 0, values, self.rss_clip_dbm[0])
