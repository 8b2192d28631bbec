"""The radio-map grid: square cells at ground-user height over the region."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import RadioMapError

__all__ = ["RadioGrid"]


@dataclass(frozen=True)
class RadioGrid:
    """Cells of ``cell_size_m`` over ``[-h, h]^2`` at height ``height_m`` (local ENU [m]).

    Cell ``(iy, ix)`` spans x in ``[-h + ix c, -h + (ix + 1) c)`` and likewise in y;
    maps are arrays of shape ``[n, n]`` indexed ``[iy, ix]`` (rows run north), as
    Sionna's planar radio maps are.
    """

    half_size_m: float
    cell_size_m: float
    height_m: float

    def __post_init__(self) -> None:
        if self.cell_size_m <= 0 or self.half_size_m <= 0:
            raise RadioMapError(f"radio grid: cell size {self.cell_size_m} m and half size "
                                f"{self.half_size_m} m must be positive.")
        n = 2 * self.half_size_m / self.cell_size_m
        if abs(n - round(n)) > 1e-9:
            raise RadioMapError(f"radio.cell_size_m = {self.cell_size_m} m does not divide the "
                                f"{2 * self.half_size_m:g} m region; pick a divisor, e.g. 5.")

    @property
    def n(self) -> int:
        """Cells per side."""
        return int(round(2 * self.half_size_m / self.cell_size_m))

    @property
    def shape(self) -> tuple[int, int]:
        return (self.n, self.n)

    @property
    def cell_area_m2(self) -> float:
        return self.cell_size_m ** 2

    @cached_property
    def centers(self) -> np.ndarray:  # [n] cell-centre coordinates along x (and y) [m]
        return -self.half_size_m + (np.arange(self.n) + 0.5) * self.cell_size_m

    def cell_points(self) -> np.ndarray:  # [n * n, 3], row-major over [iy, ix]
        """Cell centres at the grid height."""
        y, x = np.meshgrid(self.centers, self.centers, indexing="ij")
        return np.column_stack([x.ravel(), y.ravel(), np.full(x.size, self.height_m)])

    def flat_index(self, xy: np.ndarray) -> np.ndarray:  # [m] int64, -1 outside
        """Flat cell index ``iy * n + ix`` of points ``xy`` [m, 2]; -1 outside the region."""
        xy = np.asarray(xy)[:, :2]
        ij = np.floor((xy + self.half_size_m) / self.cell_size_m).astype(np.int64)
        # The region is closed: its upper edge belongs to the last cell (as in Sionna).
        ij = np.where(xy == self.half_size_m, self.n - 1, ij)
        inside = np.all((ij >= 0) & (ij < self.n), axis=1)
        return np.where(inside, ij[:, 1] * self.n + ij[:, 0], -1)
