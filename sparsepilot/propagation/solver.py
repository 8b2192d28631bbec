"""The solver interface, :class:`RadioSolver`, and this package's engine on Embree.

Every engine (:class:`EmbreeSolver`; :class:`~.sionna_engine.SionnaSolver`) is a
callable ``solver(geometry, tx, grid, seed) -> RadioMap``, plus :meth:`~RadioSolver.rss_at`
for receivers anywhere and :meth:`~RadioSolver.cache_key`, what of the solver decides its
maps (the radio-map cache hashes it, and knows no engine by name). Fidelity ``"paper"``
is Sionna's Monte-Carlo estimator at ``samples_per_tx`` (:mod:`.paper`); ``"converged"``
evaluates the paths at each cell centre (:mod:`.converged`).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING, Any, Literal, Protocol, runtime_checkable

import numpy as np

from ..config import RadioParams
from ..errors import RadioMapError
from .converged import converged_path_gain
from .geometry import SceneGeometry
from .grid import RadioGrid
from .paper import paper_path_gain
from .radiomap import RadioMap
from .transmitter import Transmitter

if TYPE_CHECKING:
    from .cache import RadioMapCache

__all__ = ["ENGINE_VERSION", "EmbreeSolver", "RadioSolver", "check_transmitter",
           "map_rss_at", "radio_key"]

#: Bumped whenever the engine's results change, so that cached maps are recomputed.
ENGINE_VERSION = "embree-3"


@runtime_checkable
class RadioSolver(Protocol):
    """What an engine is to the rest of the package (the stages, the cache, the
    environment).

    Attributes
    ----------
    radio
        The radio parameters (the cache reads ``rss_clip_dbm`` from them).
    mode
        The fidelity in effect, ``"paper"`` or ``"converged"``.
    seeded
        Whether a map depends on the seed (the cache key holds it only then).
    """

    radio: RadioParams

    @property
    def mode(self) -> str: ...

    @property
    def seeded(self) -> bool: ...

    def __call__(self, geometry: SceneGeometry, tx: Transmitter, grid: RadioGrid,
                 seed: int = 0) -> RadioMap:
        """The map of ``tx`` over ``grid``."""
        ...

    def rss_at(self, geometry: SceneGeometry, tx: Transmitter, points: np.ndarray,
               grid: RadioGrid, seed: int = 0, cache: RadioMapCache | None = None
               ) -> np.ndarray:
        """RSS [dBm] at receivers ``points`` [m, 3]; a map it reads comes from ``cache``
        (computed into it if absent) where one is given."""
        ...

    def cache_key(self) -> dict[str, Any]:
        """Everything of the solver that decides its maps, as JSON-able data: the engine
        and its version, the fidelity, the radio parameters that matter to the path
        gain, and any engine-specific setting. Must not change for a solver whose maps
        do not (existing cache entries are found by it)."""
        ...

    def with_fidelity(self, fidelity: str) -> RadioSolver: ...


def radio_key(radio: RadioParams, mode: str) -> dict[str, Any]:
    """The radio parameters that decide a map's path gain at fidelity ``mode`` (what
    :meth:`RadioSolver.cache_key` of every engine holds under ``"radio"``)."""
    key = asdict(radio)
    # Power and clipping change the RSS read from a map, not the path gain it stores.
    for name in ("fidelity", "uav_lattice_xy_m", "uav_lattice_z_m", "tx_power_dbm",
                 "rss_clip_dbm"):
        key.pop(name)
    key.pop("samples_per_tx" if mode != "paper" else "converged_subsamples")
    return key


def map_rss_at(solver: RadioSolver, geometry: SceneGeometry, tx: Transmitter,
               points: np.ndarray, grid: RadioGrid, seed: int = 0,
               cache: RadioMapCache | None = None) -> np.ndarray:  # [m] [dBm]
    """RSS at ``points`` read from the cell each lies in, of the solver's map of ``tx``:
    from ``cache`` (computed and stored there if absent), or computed where no cache is
    given."""
    radio_map = (cache.get(solver, geometry, tx, grid, seed) if cache is not None
                 else solver(geometry, tx, grid, seed))
    return radio_map.rss_at(points)


def check_transmitter(geometry: SceneGeometry, tx: Transmitter, grid: RadioGrid) -> None:
    """Refuse a transmitter outside the region or inside a building."""
    x, y, z = tx.position
    h = grid.half_size_m
    if not (-h <= x <= h and -h <= y <= h) or not np.isfinite(z) or z <= 0:
        raise RadioMapError(f"transmitter {tx.name!r} at {tx.position} lies outside the "
                            f"region x, y in [{-h:g}, {h:g}] m, z > 0; move it inside.")
    if geometry.indoor_mask(np.array([tx.position], float))[0]:
        raise RadioMapError(f"transmitter {tx.name!r} at {tx.position} is inside a building; "
                            f"raise it above the roof or move it.")


@dataclass(frozen=True)
class EmbreeSolver:
    """The CPU engine on Embree.

    Parameters
    ----------
    radio
        Carrier, mechanisms, depth, samples, clipping.
    fidelity
        ``"paper"`` or ``"converged"``; ``None`` takes ``radio.fidelity``.
    """

    radio: RadioParams
    fidelity: Literal["paper", "converged"] | None = None
    engine: str = "embree"

    def __post_init__(self) -> None:
        if self.mode not in ("paper", "converged"):
            raise RadioMapError(f"fidelity {self.mode!r} is not one of paper, converged.")

    @property
    def mode(self) -> str:
        return self.fidelity or self.radio.fidelity

    def __call__(self, geometry: SceneGeometry, tx: Transmitter, grid: RadioGrid,
                 seed: int = 0) -> RadioMap:
        check_transmitter(geometry, tx, grid)
        start = time.perf_counter()
        if self.mode == "paper":
            gain, stats = paper_path_gain(geometry, tx, grid, self.radio, seed)
        else:
            gain = converged_path_gain(geometry, tx, grid.cell_points(), self.radio,
                                       grid).reshape(grid.shape)
            stats = {}
        seconds = time.perf_counter() - start
        indoor = geometry.indoor_mask(grid.cell_points()).reshape(grid.shape)
        metadata = {"engine": self.engine, "engine_version": ENGINE_VERSION,
                    "fidelity": self.mode, "seed": seed, "seconds": round(seconds, 4),
                    **self.mechanisms, **stats}
        return RadioMap(grid, tx, gain, indoor, self.radio.rss_clip_dbm, metadata)

    @property
    def mechanisms(self) -> dict:
        r = self.radio
        return {"max_depth": r.max_depth, "los": r.los,
                "specular_reflection": r.specular_reflection, "refraction": r.refraction,
                "samples_per_tx": r.samples_per_tx if self.mode == "paper" else None,
                "converged_subsamples": None if self.mode == "paper" else
                r.converged_subsamples,
                "carrier_frequency_hz": r.carrier_frequency_hz}

    @property
    def seeded(self) -> bool:
        """Only the paper estimator samples; converged maps are deterministic."""
        return self.mode == "paper"

    def cache_key(self) -> dict[str, Any]:
        return {"engine": self.engine, "engine_version": ENGINE_VERSION,
                "fidelity": self.mode, "radio": radio_key(self.radio, self.mode),
                "reference": None}

    def rss_at(self, geometry: SceneGeometry, tx: Transmitter, points: np.ndarray,
               grid: RadioGrid, seed: int = 0, cache: RadioMapCache | None = None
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
