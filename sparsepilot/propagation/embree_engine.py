"""This package's engine, on Embree: a :class:`~.solver.RadioSolver` on the CPU.

Fidelity ``"paper"`` is Sionna's Monte-Carlo estimator at ``samples_per_tx``
(:mod:`.paper`); ``"converged"`` evaluates the paths at each cell centre
(:mod:`.converged`). Maps are path gain ``[n_y, n_x]`` over the grid; RSS is in dBm.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..config import RadioParams
from ..errors import RadioMapError
from .converged import converged_path_gain
from .geometry import SceneGeometry
from .grid import RadioGrid
from .paper import paper_path_gain
from .radiomap import RadioMap
from .solver import MapSource, check_transmitter, map_rss_at, radio_key
from .transmitter import Transmitter

__all__ = ["ENGINE_VERSION", "EmbreeSolver"]

#: Bumped whenever the engine's results change, so that cached maps are recomputed.
ENGINE_VERSION = "embree-3"


@dataclass(frozen=True)
class EmbreeSolver:
    """The CPU engine on Embree.

    Parameters
    ----------
    radio
        Carrier, mechanisms, depth, samples, clipping.
    fidelity
        ``"paper"`` or ``"converged"``; ``None`` takes ``radio.fidelity``.

    Raises
    ------
    RadioMapError
        If the fidelity in effect is neither.
    """

    radio: RadioParams
    fidelity: str | None = None
    engine: str = "embree"

    def __post_init__(self) -> None:
        if self.mode not in ("paper", "converged"):
            raise RadioMapError(f"fidelity {self.mode!r} is not one of paper, converged.")

    @property
    def mode(self) -> str:
        return self.fidelity or self.radio.fidelity

    def __call__(
        self, geometry: SceneGeometry, tx: Transmitter, grid: RadioGrid, seed: int = 0
    ) -> RadioMap:
        check_transmitter(geometry, tx, grid)
        start = time.perf_counter()
        if self.mode == "paper":
            gain, stats = paper_path_gain(geometry, tx, grid, self.radio, seed)
        else:
            gain = converged_path_gain(geometry, tx, grid.cell_points(), self.radio, grid).reshape(
                grid.shape
            )
            stats = {}
        seconds = time.perf_counter() - start
        indoor = geometry.indoor_mask(grid.cell_points()).reshape(grid.shape)
        metadata = {
            "engine": self.engine,
            "engine_version": ENGINE_VERSION,
            "fidelity": self.mode,
            "seed": seed,
            "seconds": round(seconds, 4),
            **self.mechanisms,
            **stats,
        }
        return RadioMap(grid, tx, gain, indoor, self.radio.rss_clip_dbm, metadata)

    @property
    def mechanisms(self) -> dict:
        r = self.radio
        return {
            "max_depth": r.max_depth,
            "los": r.los,
            "specular_reflection": r.specular_reflection,
            "refraction": r.refraction,
            "samples_per_tx": r.samples_per_tx if self.mode == "paper" else None,
            "converged_subsamples": None if self.mode == "paper" else r.converged_subsamples,
            "carrier_frequency_hz": r.carrier_frequency_hz,
        }

    @property
    def seeded(self) -> bool:
        """Only the paper estimator samples; converged maps are deterministic."""
        return self.mode == "paper"

    def cache_key(self) -> dict[str, Any]:
        return {
            "engine": self.engine,
            "engine_version": ENGINE_VERSION,
            "fidelity": self.mode,
            "radio": radio_key(self.radio, self.mode),
            "reference": None,
        }

    def rss_at(
        self,
        geometry: SceneGeometry,
        tx: Transmitter,
        points: np.ndarray,
        grid: RadioGrid,
        seed: int = 0,
        cache: MapSource | None = None,
    ) -> np.ndarray:  # [m] [dBm]
        """RSS at receivers ``points`` [m, 3]: evaluated there (converged; ``cache`` is
        not used, as there is no map), or read from the cell they lie in (paper, as the
        paper reads user RSS) of the map, which comes from ``cache`` where one is given."""
        if self.mode == "paper":
            return map_rss_at(self, geometry, tx, points, grid, seed, cache)
        check_transmitter(geometry, tx, grid)
        gain = converged_path_gain(geometry, tx, np.asarray(points, float), self.radio)
        with np.errstate(divide="ignore"):
            rss = tx.power_dbm + 10 * np.log10(gain)
        return np.clip(rss, *self.radio.rss_clip_dbm)

    def with_fidelity(self, fidelity: str) -> EmbreeSolver:
        return replace(self, fidelity=fidelity)
