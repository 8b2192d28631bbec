"""Sionna RT as a second engine, a :class:`~.solver.RadioSolver` like Embree's.

Optional: ``pip install -e ".[sionna]"`` (PyPI ``sionna-rt``, with mitsuba and drjit).
On a CPU, Dr.Jit's LLVM backend needs LLVM >= 16 (Debian: ``apt-get install libllvm19``);
with the default libLLVM 15 the first real kernel aborts the process ("LLVM ERROR:
Cannot select ... fminimum"), so :func:`check_sionna` looks before anything runs.
Dr.Jit finds the library by itself, or through ``DRJIT_LIBLLVM_PATH``.

Fidelity ``paper`` is Sionna's radio map at ``samples_per_tx``; ``converged`` is the
reference of the parity study: the mean of ``reference_seeds`` maps at
``reference_samples`` each. The Sionna scenes a solver has loaded, and the per-call state
Sionna keeps on them, live in one explicit object, :class:`SionnaScenes`.
"""

from __future__ import annotations

import re
import threading
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..config import RadioParams
from ..errors import RadioMapError
from .geometry import SceneGeometry
from .grid import RadioGrid
from .radiomap import RadioMap
from .solver import MapSource, check_transmitter, map_rss_at, radio_key
from .transmitter import Transmitter

__all__ = [
    "SionnaSolver",
    "SionnaScenes",
    "check_sionna",
    "sionna_engine_version",
    "SIONNA_ENGINE_VERSION",
]

SIONNA_ENGINE_VERSION = "sionna-1"
_INSTALL = (
    'the fix: pip install -e ".[sionna]" and, on a CPU, Debian\'s LLVM 19 '
    "(apt-get install libllvm19), or DRJIT_LIBLLVM_PATH pointing at a libLLVM >= 16"
)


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
        raise RadioMapError(
            f"Dr.Jit loaded libLLVM {major}, which aborts in Sionna's kernels; {_INSTALL}."
        )
    return version("sionna-rt")


def sionna_engine_version() -> str:
    """What of the Sionna engine decides its maps: this wrapper's version and sionna-rt's."""
    from importlib.metadata import version

    return f"{SIONNA_ENGINE_VERSION}/sionna-rt {version('sionna-rt')}"


class SionnaScenes:
    """The Sionna scenes that :class:`SionnaSolver` calls trace in: each loaded once.

    Sionna RT holds a call's carrier, antenna arrays and transmitters on its ``Scene``,
    so a solver cannot trace without setting them there; loading a scene costs far more
    than a map, so it is kept. This object is where that state lives, in the open: one
    ``(Scene, RadioMapSolver)`` per scene, keyed by the geometry's content hash and XML
    path (a rebuilt scene, a new hash, is loaded afresh). :meth:`path_gain` sets the
    whole per-call state (carrier, both arrays, the one transmitter) and traces under
    one lock, so that no map depends on an earlier call, on the order of calls, or on
    another solver sharing these scenes (threads included); a scene's geometry and
    materials are never changed.

    Every scene loaded stays until :meth:`clear`. A solver and the solvers derived from
    it (``with_fidelity``, ``dataclasses.replace``) share one; a pickled copy (a solver
    sent to another process) arrives empty and loads its own.
    """

    #: ``(dx, dy)`` [m]: a point of the scene XML at ``p`` is at ``p + shift_m`` in our
    #: frame; the transmitter and the measurement plane are moved into the XML's frame.
    #: Zero for the XML the scene stage writes (it is in our frame).
    shift_m: tuple[float, float] = (0.0, 0.0)
    #: How to build a geometry that holds the scene XML (the fix a missing XML names).
    xml_hint = "build the geometry with geometry_from_scene from a scene artifact."

    def __init__(self) -> None:
        self._loaded: dict[tuple[str, str], tuple[Any, Any]] = {}
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._loaded)

    def __getstate__(self) -> dict[str, Any]:
        return {}

    def __setstate__(self, state: dict[str, Any]) -> None:
        SionnaScenes.__init__(self)

    def clear(self) -> None:
        with self._lock:
            self._loaded.clear()

    def _get(self, geometry: SceneGeometry) -> tuple[Any, Any]:  # under the lock
        key = (geometry.content_hash, geometry.scene_xml)
        if key not in self._loaded:
            check_sionna()
            import sionna.rt as rt

            self._loaded[key] = (rt.load_scene(geometry.scene_xml), rt.RadioMapSolver())
        return self._loaded[key]

    def path_gain(
        self,
        geometry: SceneGeometry,
        tx: Transmitter,
        grid: RadioGrid,
        radio: RadioParams,
        samples: int,
        seed: int,
    ) -> np.ndarray:
        """Sionna's path gain ``[n_y, n_x]`` of ``tx`` over ``grid`` at ``samples``."""
        if not geometry.scene_xml:
            raise RadioMapError(f"the Sionna engine needs the scene XML: {self.xml_hint}")
        import sionna.rt as rt

        dx, dy = self.shift_m
        x, y, z = tx.position
        with self._lock:
            scene, solver = self._get(geometry)
            scene.frequency = radio.carrier_frequency_hz
            scene.tx_array = rt.PlanarArray(
                num_rows=1, num_cols=1, pattern=tx.pattern, polarization=tx.polarization
            )
            scene.rx_array = rt.PlanarArray(
                num_rows=1, num_cols=1, pattern="iso", polarization=tx.polarization
            )
            for name in list(scene.transmitters):
                scene.remove(name)
            scene.add(
                rt.Transmitter(
                    tx.name,
                    position=[x - dx, y - dy, z],
                    orientation=list(tx.orientation),
                    power_dbm=tx.power_dbm,
                )
            )
            size = 2 * grid.half_size_m
            rm = solver(
                scene,
                center=[0.0 - dx, 0.0 - dy, grid.height_m],
                orientation=[0.0, 0.0, 0.0],
                size=[size, size],
                cell_size=[grid.cell_size_m, grid.cell_size_m],
                samples_per_tx=int(samples),
                max_depth=radio.max_depth,
                los=radio.los,
                specular_reflection=radio.specular_reflection,
                refraction=radio.refraction,
                seed=int(seed),
            )
            return np.array(rm.path_gain, dtype=np.float64)[0]  # [n_y, n_x]


@dataclass(frozen=True)
class SionnaSolver:
    """Sionna RT's ``RadioMapSolver`` on the scene XML the scene stage writes.

    A :class:`~.solver.RadioSolver`. Its only state is :attr:`scenes`, the Sionna scenes
    it has loaded (:class:`SionnaScenes`), which it shares with the solvers derived from
    it; it takes no part in equality or the cache key.

    Parameters
    ----------
    radio
        The same parameters as the Embree engine's.
    fidelity
        ``"paper"`` or ``"converged"`` (the many-seed reference); None: ``radio.fidelity``.
    reference_samples, reference_seeds
        The reference: mean of this many maps of this many samples.
    scenes
        Where the Sionna scenes are loaded and traced; pass one to share it between
        solvers built apart.
    """

    radio: RadioParams
    fidelity: str | None = None
    reference_samples: int = 10_000_000
    reference_seeds: int = 10
    engine: str = "sionna"
    scenes: SionnaScenes = field(default_factory=SionnaScenes, compare=False, repr=False)

    @property
    def mode(self) -> str:
        return self.fidelity or self.radio.fidelity

    @property
    def seeded(self) -> bool:
        """Both fidelities sample (the reference is a mean of sampled maps)."""
        return True

    def cache_key(self) -> dict[str, Any]:
        reference = (
            {"samples": self.reference_samples, "seeds": self.reference_seeds}
            if self.mode != "paper"
            else None
        )
        return {
            "engine": self.engine,
            "engine_version": sionna_engine_version(),
            "fidelity": self.mode,
            "radio": radio_key(self.radio, self.mode),
            "reference": reference,
        }

    def with_fidelity(self, fidelity: str) -> SionnaSolver:
        return replace(self, fidelity=fidelity)

    def __call__(
        self, geometry: SceneGeometry, tx: Transmitter, grid: RadioGrid, seed: int = 0
    ) -> RadioMap:
        check_transmitter(geometry, tx, grid)
        start = time.perf_counter()
        if self.mode == "paper":
            gain = self.scenes.path_gain(
                geometry, tx, grid, self.radio, self.radio.samples_per_tx, seed
            )
            samples, seeds = self.radio.samples_per_tx, 1
        else:
            seeds = self.reference_seeds
            gain = np.mean(
                [
                    self.scenes.path_gain(
                        geometry, tx, grid, self.radio, self.reference_samples, seed * seeds + k
                    )
                    for k in range(seeds)
                ],
                axis=0,
            )
            samples = self.reference_samples
        seconds = time.perf_counter() - start
        indoor = geometry.indoor_mask(grid.cell_points()).reshape(grid.shape)
        metadata = {
            "engine": self.engine,
            "engine_version": SIONNA_ENGINE_VERSION,
            "fidelity": self.mode,
            "seed": seed,
            "seconds": round(seconds, 4),
            "max_depth": self.radio.max_depth,
            "los": self.radio.los,
            "specular_reflection": self.radio.specular_reflection,
            "refraction": self.radio.refraction,
            "samples_per_tx": samples,
            "seeds_averaged": seeds,
            "carrier_frequency_hz": self.radio.carrier_frequency_hz,
        }
        return RadioMap(grid, tx, gain, indoor, self.radio.rss_clip_dbm, metadata)

    def rss_at(
        self,
        geometry: SceneGeometry,
        tx: Transmitter,
        points: np.ndarray,
        grid: RadioGrid,
        seed: int = 0,
        cache: MapSource | None = None,
    ) -> np.ndarray:  # [m] [dBm]
        """RSS at receivers, read from the cell each lies in (as the paper reads users)
        of the map, which comes from ``cache`` where one is given."""
        return map_rss_at(self, geometry, tx, points, grid, seed, cache)
