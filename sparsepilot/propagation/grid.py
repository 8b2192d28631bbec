"""The radio-map grid: square cells at ground-user height over the region."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import RadioMapError

__all__ = ["RadioGrid", "cells_fit", "grid_misfit"]

#: Slack [cells] within which ``2 h / c`` counts as a whole number.
_FIT_TOLERANCE = 1e-9


def cells_fit(half_size_m: float, cell_size_m: float) -> bool:
    """Whether cells of ``cell_size_m`` tile the region ``[-h, h]^2`` exactly."""
    n = 2 * half_size_m / cell_size_m
    return abs(n - round(n)) <= _FIT_TOLERANCE and round(n) >= 1


def _short(value: float) -> str:
    return f"{value:.6f}".rstrip("0").rstrip(".")


def _dividing_cell(side_m: float, cell_size_m: float) -> float | None:
    """The cell size closest to ``cell_size_m`` (within a factor of 2, and among the
    10,000 nearest cell counts) that divides ``side_m`` and is written with at most three
    decimals, or None."""
    target = side_m / cell_size_m
    for step in range(min(int(target) + 1, 5_000)):
        for n in (int(target) - step, int(target) + 1 + step):
            if n < 1 or not target / 2 <= n <= 2 * target:
                continue
            candidate = round(side_m / n, 3)
            if candidate > 0 and cells_fit(side_m / 2, candidate):
                return candidate
    return None


def grid_misfit(half_size_m: float, cell_size_m: float) -> str | None:
    """Why cells of ``cell_size_m`` cannot tile ``[-h, h]^2`` and what to set instead,
    or None where they do.

    The suggestions are values that do tile: the region half-sizes next to ``h`` that
    are multiples of ``c / 2`` (so that ``2 h / c`` is whole), and, where one exists, a
    cell size near ``c`` that divides the region as it is.
    """
    if cells_fit(half_size_m, cell_size_m):
        return None
    side, half_cell = 2 * half_size_m, cell_size_m / 2
    below = math.floor(half_size_m / half_cell) * half_cell
    above = math.ceil(half_size_m / half_cell) * half_cell
    sizes = " or ".join(_short(h) for h in (below, above) if h > 0)
    cell = _dividing_cell(side, cell_size_m)
    other_cell = (
        f", or use --set radio.cell_size_m={_short(cell)}, which divides it"
        if cell is not None
        else ""
    )
    return (
        f"radio.cell_size_m = {_short(cell_size_m)} m does not divide the {_short(side)} m "
        f"wide region ({_short(side / cell_size_m)} cells a side): set "
        f"scene.region_half_size_m to a multiple of {_short(half_cell)} m, e.g. {sizes}, "
        f"and build the scene again ('scenes build --bbox' rounds a box to whole cells "
        f"of the radio.cell_size_m it is given){other_cell}."
    )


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
            raise RadioMapError(
                f"radio grid: cell size {self.cell_size_m} m and half size "
                f"{self.half_size_m} m must be positive."
            )
        problem = grid_misfit(self.half_size_m, self.cell_size_m)
        if problem is not None:
            raise RadioMapError(problem)

    @property
    def n(self) -> int:
        """Cells per side."""
        return int(round(2 * self.half_size_m / self.cell_size_m))

    @property
    def shape(self) -> tuple[int, int]:
        return (self.n, self.n)

    @property
    def cell_area_m2(self) -> float:
        return self.cell_size_m**2

    @cached_property
    def centers(self) -> np.ndarray:  # [n] cell-centre coordinates along x (and y) [m]
        return -self.half_size_m + (np.arange(self.n) + 0.5) * self.cell_size_m

    def cell_points(self) -> np.ndarray:  # [n * n, 3], row-major over [iy, ix]
        """Cell centres at the grid height (a fresh copy of the grid's own)."""
        return self._cell_points.copy()

    @cached_property
    def _cell_points(self) -> np.ndarray:
        y, x = np.meshgrid(self.centers, self.centers, indexing="ij")
        points = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, self.height_m)])
        points.setflags(write=False)
        return points

    def flat_index(self, xy: np.ndarray) -> np.ndarray:  # [m] int64, -1 outside
        """Flat cell index ``iy * n + ix`` of points ``xy`` [m, 2]; -1 outside the region."""
        xy = np.asarray(xy)[:, :2]
        ij = np.floor((xy + self.half_size_m) / self.cell_size_m).astype(np.int64)
        # The region is closed: its upper edge belongs to the last cell (as in Sionna).
        ij = np.where(xy == self.half_size_m, self.n - 1, ij)
        inside = np.all((ij >= 0) & (ij < self.n), axis=1)
        return np.where(inside, ij[:, 1] * self.n + ij[:, 0], -1)
