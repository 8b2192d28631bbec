"""UAV maps at quantised positions, memoised: what keeps the environment's query fast.

A UAV moves continuously, but its radio map is computed at the nearest point of a
lattice (``quantum_xy_m`` in x and y, ``quantum_z_m`` in z), once, and then served from
memory (an LRU of recent maps) or from the content-addressed disk cache, which survives
runs. The lattice is the documented approximation: ``benchmarks/bench_radiomap.py``
measures its error against maps computed at the exact, held-out positions.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from .cache import RadioMapCache
from .geometry import SceneGeometry
from .grid import RadioGrid
from .radiomap import RadioMap
from .solver import RadioSolver
from .transmitter import Transmitter

__all__ = ["UAVMapProvider"]


@dataclass
class UAVMapProvider:
    """RSS of UAV transmitters at receiver cells, through quantised, memoised maps.

    Parameters
    ----------
    solver
        The engine and fidelity (a :class:`~.solver.RadioSolver`).
    geometry, grid
        The scene and the map grid.
    template
        A UAV transmitter: its kind, power and antenna are used, its position is not.
    cache
        Disk cache shared with the radio-map stage, or None for memory only.
    quantum_xy_m, quantum_z_m
        Lattice spacing [m].
    memory_maps
        Maps kept in memory.
    seed
        Seed of the paper-mode estimator (the same at every lattice point).
    """

    solver: RadioSolver
    geometry: SceneGeometry
    grid: RadioGrid
    template: Transmitter
    cache: RadioMapCache | None = None
    quantum_xy_m: float = 50.0
    quantum_z_m: float = 20.0
    memory_maps: int = 512
    seed: int = 0
    _memory: OrderedDict = field(default_factory=OrderedDict, repr=False)
    _outside: dict = field(default_factory=dict, repr=False)
    hits: int = 0
    misses: int = 0

    def snap(self, position: np.ndarray) -> tuple[float, float, float]:
        """The lattice point a position is served from [m].

        A lattice point inside a building (a UAV just above a roof, snapped down) moves up
        by whole quanta until it is outside.
        """
        q = np.array([self.quantum_xy_m, self.quantum_xy_m, self.quantum_z_m])
        snapped = np.floor(np.asarray(position, float) / q + 0.5) * q  # halves round up
        h = self.grid.half_size_m
        snapped[:2] = np.clip(snapped[:2], -h, h)
        snapped[2] = max(snapped[2], self.quantum_z_m)
        rounded = tuple(float(v) for v in snapped)
        # The indoor test casts a ray: done once per lattice point, not once per query.
        if rounded not in self._outside:
            while self.geometry.indoor_mask(snapped[None])[0]:
                snapped[2] += self.quantum_z_m
            self._outside[rounded] = tuple(float(v) for v in snapped)
        return self._outside[rounded]

    def transmitter_at(self, point: tuple[float, float, float]) -> Transmitter:
        """The UAV transmitter at lattice point ``point`` [m] (:meth:`snap`)."""
        return Transmitter(
            f"uav@{point}",
            point,
            self.template.kind,
            self.template.power_dbm,
            self.template.pattern,
            self.template.polarization,
        )

    def map_at(self, position: np.ndarray) -> RadioMap:
        key = self.snap(position)
        if key in self._memory:
            self._memory.move_to_end(key)
            self.hits += 1
            return self._memory[key]
        self.misses += 1
        tx = self.transmitter_at(key)
        radio_map = (
            self.cache.get(self.solver, self.geometry, tx, self.grid, self.seed)
            if self.cache is not None
            else self.solver(self.geometry, tx, self.grid, self.seed)
        )
        self._memory[key] = radio_map
        if len(self._memory) > self.memory_maps:
            self._memory.popitem(last=False)
        return radio_map

    def rss(self, positions: np.ndarray, cells: np.ndarray) -> np.ndarray:  # [k, n] [dBm]
        """RSS from UAVs at ``positions`` [k, 3] at flat cell indices ``cells`` [n]."""
        return np.stack([self.map_at(p).rss_at_cells(cells) for p in positions])
