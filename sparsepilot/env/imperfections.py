"""Feedback imperfections for the robustness study (the paper's Sec. V-D).

Applied to what probed users report, never to the hidden state that scores the episode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Imperfections"]


@dataclass(frozen=True)
class Imperfections:
    """How reports differ from the truth.

    Attributes
    ----------
    rss_noise_db
        Standard deviation of Gaussian noise added to each reported RSS [dB].
    delay_steps
        Reports describe the network this many steps ago (at most the steps so far).
    localisation_error
        Share of probed users whose report is attributed to a neighbouring probing cell.
    """

    rss_noise_db: float = 0.0
    delay_steps: int = 0
    localisation_error: float = 0.0

    def __post_init__(self) -> None:
        if self.rss_noise_db < 0 or self.delay_steps < 0 or not 0 <= self.localisation_error <= 1:
            raise ValueError(
                f"imperfections {self} are invalid: noise and delay must be "
                f">= 0 and the localisation error in [0, 1]."
            )

    def noisy(self, rss_dbm: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        if self.rss_noise_db == 0:
            return rss_dbm
        return rss_dbm + rng.normal(0.0, self.rss_noise_db, size=np.shape(rss_dbm))

    def mislocated(self, cells: np.ndarray, grid_size: int, rng: np.random.Generator) -> np.ndarray:
        """Each user's reported cell: its own, or with the error's probability a random
        4-neighbour inside the grid."""
        cells = np.asarray(cells, np.int64).copy()
        if self.localisation_error == 0 or len(cells) == 0:
            return cells
        moved = rng.random(len(cells)) < self.localisation_error
        iy, ix = np.divmod(cells[moved], grid_size)
        step = rng.integers(0, 4, size=int(moved.sum()))
        dy = np.array([-1, 1, 0, 0])[step]
        dx = np.array([0, 0, -1, 1])[step]
        # At the grid's edge the step bounces back inwards.
        iy = np.where((iy + dy < 0) | (iy + dy >= grid_size), iy - dy, iy + dy)
        ix = np.where((ix + dx < 0) | (ix + dx >= grid_size), ix - dx, ix + dx)
        cells[moved] = iy * grid_size + ix
        return cells
