"""Sionna RT as a second engine, behind the same interface as :class:`EmbreeSolver`.

Optional: ``pip install -e ".[sionna]"`` (PyPI ``sionna-rt``, with mitsuba and drjit).
On a CPU, Dr.Jit's LLVM backend needs LLVM >= 16 (Debian: ``apt-get install libllvm19``);
with the default libLLVM 15 the first real kernel aborts the process ("LLVM ERROR:
Cannot select ... fminimum"), so :func:`check_sionna` looks before anything runs.
Dr.Jit finds the library by itself, or through ``DRJIT_LIBLLVM_PATH``.

Fidelity ``paper`` is Sionna's radio map at ``samples_per_tx``; ``converged`` is the
reference of the parity study: the mean of ``reference_seeds`` maps at
``reference_samples`` each.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from ..config import RadioParams
from ..errors import RadioMapError
from .geometry import SceneGeometry
from .grid import RadioGrid
from .radiomap import RadioMap
from .solver import check_transmitter
from .transmitter import Transmitter

__all__ = ["SionnaSolver", "check_sionna", "SIONNA_ENGINE_VERSION"]

SIONNA_ENGINE_VERSION = "sionna-1"
_INSTALL = ('the fix: pip install -e ".[sionna]" and, on a CPU, Debian\'s LLVM 19 '
            '(apt-get install libllvm19), or DRJIT_LIBLLVM_PATH pointing at a libLLVM >= 16')


# libLLVM-15.so.1, libLLVM.so.19.1, libLLVM-19.so: the major version after the name.
_LLVM_PATTERN = r"libLLVM[.-](?:so\.)?(\d+)"


def _loaded_llvm_major() -> int | None:
    try:
        maps = open("/proc/self/maps", encoding="utf-8").read()
    except OSError:
        return None
    versions = [int(v) for v in re.findall(_LLVM_PATTERN, maps)]
    return max(versions) if versions else None


def check_sionna() -> str:
    """Import Sionna RT and make sure Dr.Jit's LLVM backend can run; return its version.

    Raises
    ------
    RadioMapError
        If sionna-rt is missing, or Dr.Jit has no LLVM backend or only an LLVM < 16.
    """
    try:
        from importlib.metadata import version

        import drjit as dr
        import sionna.rt  # noqa: F401
    except ImportError as exc:
        raise RadioMapError(f"the Sionna engine needs sionna-rt ({exc}); {_INSTALL}.") from exc
    if not dr.has_backend(dr.JitBackend.LLVM):
        raise RadioMapError(f"Dr.Jit found no LLVM library for its CPU backend; {_INSTALL}.")
    major = _loaded_llvm_major()
    if major is not None and major < 16:
        raise RadioMapError(f"Dr.Jit loaded libLLVM {major}, which aborts in Sionna's kernels; "
                            f"{_INSTALL}.")
    return version("sionna-rt")


@dataclass(frozen=True)
class SionnaSolver:
    """Sionna RT's ``RadioMapSolver`` on the scene XML the scene stage writes.

    Parameters
    ----------
    radio
        The same parameters as the Embree engine's.
    fidelity
        ``"paper"`` or ``"converged"`` (the many-seed reference); None: ``radio.fidelity``.
    reference_samples, reference_seeds
        The reference: mean of this many maps of this many samples.
    """

    radio: RadioParams
    fidelity: Literal["paper", "converged"] | None = None
    reference_samples: int = 10_000_000
    reference_seeds: int = 10
    engine: str = "sionna"
    _scenes: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def mode(self) -> str:
        return self.fidelity or self.radio.fidelity

    def with_fidelity(self, fidelity: str) -> SionnaSolver:
        return replace(self, fidelity=fidelity, _scenes=self._scenes)

    def _scene(self, xml: str):
        if xml not in self._scenes:
            check_sionna()
            import sionna.rt as rt

            self._scenes[xml] = (rt.load_scene(xml), rt.RadioMapSolver())
        return self._scenes[xml]

    def _path_gain(self, geometry: SceneGeometry, tx: Transmitter, grid: RadioGrid,
                   samples: int, seed: int) -> np.ndarray:
        import sionna.rt as rt

        if not geometry.scene_xml:
            raise RadioMapError("the Sionna engine needs the scene XML: build the geometry "
                                "with geometry_from_scene from a scene artifact.")
        scene, solver = self._scene(geometry.scene_xml)
        # The scene is shared between calls (and solvers): set everything that varies.
        scene.frequency = self.radio.carrier_frequency_hz
        scene.tx_array = rt.PlanarArray(num_rows=1, num_cols=1, pattern=tx.pattern,
                                        polarization=tx.polarization)
        scene.rx_array = rt.PlanarArray(num_rows=1, num_cols=1, pattern="iso",
                                        polarization=tx.polarization)
        for name in list(scene.transmitters):
            scene.remove(name)
        scene.add(rt.Transmitter(tx.name, position=list(tx.position),
                                 orientation=list(tx.orientation), power_dbm=tx.power_dbm))
        r = self.radio
        size = 2 * grid.half_size_m
        rm = solver(scene, center=[0.0, 0.0, grid.height_m], orientation=[0.0, 0.0, 0.0],
                    size=[size, size], cell_size=[grid.cell_size_m, grid.cell_size_m],
                    samples_per_tx=int(samples), max_depth=r.max_depth, los=r.los,
                    specular_reflection=r.specular_reflection, refraction=r.refraction,
                    seed=int(seed))
        return np.array(rm.path_gain, dtype=np.float64)[0]  # [n_y, n_x]

    def __call__(self, geometry: SceneGeometry, tx: Transmitter, grid: RadioGrid,
                 seed: int = 0) -> RadioMap:
        check_transmitter(geometry, tx, grid)
        start = time.perf_counter()
        if self.mode == "paper":
            gain = self._path_gain(geometry, tx, grid, self.radio.samples_per_tx, seed)
            samples, seeds = self.radio.samples_per_tx, 1
        else:
            seeds = self.reference_seeds
            gain = np.mean([self._path_gain(geometry, tx, grid, self.reference_samples,
                                            seed * seeds + k) for k in range(seeds)], axis=0)
            samples = self.reference_samples
        seconds = time.perf_counter() - start
        indoor = geometry.indoor_mask(grid.cell_points()).reshape(grid.shape)
        metadata = {"engine": self.engine, "engine_version": SIONNA_ENGINE_VERSION,
                    "fidelity": self.mode, "seed": seed, "seconds": round(seconds, 4),
                    "max_depth": self.radio.max_depth, "los": self.radio.los,
                    "specular_reflection": self.radio.specular_reflection,
                    "refraction": self.radio.refraction, "samples_per_tx": samples,
                    "seeds_averaged": seeds,
                    "carrier_frequency_hz": self.radio.carrier_frequency_hz}
        return RadioMap(grid, tx, gain, indoor, self.radio.rss_clip_dbm, metadata)

    def rss_at(self, geometry: SceneGeometry, tx: Transmitter, points: np.ndarray,
               grid: RadioGrid, seed: int = 0) -> np.ndarray:
        """RSS at receivers, read from the cell each lies in (as the paper reads users)."""
        return self(geometry, tx, grid, seed).rss_at(points)
