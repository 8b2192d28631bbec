"""The coverage belief map B_t: per cell outage, deficiency and uncertainty (the paper's
Sec. III-C)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BeliefMap"]


@dataclass(frozen=True)
class BeliefMap:
    """``b_m = [o^_m, d^_m, u^_m]`` over the N_g x N_g probing cells.

    Attributes
    ----------
    outage, deficiency, uncertainty
        ``[N_g^2]`` each, cell order ``iy * N_g + ix``.
    grid_size
        N_g.
    """

    outage: np.ndarray
    deficiency: np.ndarray
    uncertainty: np.ndarray
    grid_size: int

    @classmethod
    def initial(cls, grid_size: int, init: tuple[float, float, float]) -> BeliefMap:
        """Every cell at ``init`` = (outage, deficiency, uncertainty); the paper's is
        (0.5, 0, 1) (its Sec. V-A)."""
        m = grid_size * grid_size
        return cls(np.full(m, init[0]), np.full(m, init[1]), np.full(m, init[2]), grid_size)

    def update(
        self,
        cells: np.ndarray,
        outage: np.ndarray,
        deficiency: np.ndarray,
        counts: np.ndarray,
        eta: float,
    ) -> BeliefMap:
        """Blend the probed cells' statistics in with weight ``eta`` (1: replace); the
        uncertainty of every cell becomes ``1 / sqrt(n + 1)`` from the probe ``counts``."""
        o, d = self.outage.copy(), self.deficiency.copy()
        o[cells] = (1 - eta) * o[cells] + eta * outage
        d[cells] = (1 - eta) * d[cells] + eta * deficiency
        return BeliefMap(o, d, 1.0 / np.sqrt(np.asarray(counts, float) + 1.0), self.grid_size)

    def as_array(self) -> np.ndarray:  # [N_g, N_g, 3] float32
        """The map as the observation holds it (channels: outage, deficiency, uncertainty)."""
        n = self.grid_size
        return (
            np.stack([self.outage, self.deficiency, self.uncertainty], axis=-1)
            .reshape(n, n, 3)
            .astype(np.float32)
        )
