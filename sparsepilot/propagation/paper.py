"""Paper fidelity: Sionna RT's radio-map estimator, on Embree.

What Sionna RT (2.x) does and this module repeats (``RadioMapSolver._shoot_and_bounce``
and ``PlanarRadioMap.add_paths``):

- ``samples_per_tx`` rays leave the transmitter along a Fibonacci lattice warped to the
  unit sphere (the same directions for every seed); each stands for the solid angle
  ``Omega = 4 pi / N``;
- a ray crossing the measurement plane (the grid, at ground-user height) before hitting
  the scene adds ``|E|^2 Omega / |cos theta| (lambda / 4 pi)^2 / A_cell`` to the cell it
  crosses, ``E`` being its field (antenna pattern times every interaction so far, no
  distance term: the ray tube's spreading cancels it) and ``theta`` its angle to the
  plane's normal; the plane does not stop it. Line-of-sight crossings count only with
  ``los``; after a reflection or a refraction they always count;
- at a scene hit the ray is specularly reflected or refracted (straight through the
  slab), drawn with probability proportional to ``|r_te|^2 + |r_tm|^2`` and
  ``|t_te|^2 + |t_tm|^2``, and its field is divided by the square root of that
  probability so that the estimate stays unbiased; rays stop after ``max_depth``
  interactions (they still deposit on the way to the next hit) or when they leave.

The randomness (which event a ray takes) comes from ``numpy.random.Generator(seed)``,
so maps equal Sionna's in distribution, not bit for bit; line-of-sight deposits, being
deterministic, agree ray for ray.
"""

from __future__ import annotations

import threading
from functools import lru_cache

import numpy as np

from ..config import RadioParams
from .antenna import field_world, rotation_matrix
from .geometry import SURFACE_OFFSET_M, SceneGeometry
from .grid import RadioGrid
from .interaction import slab_tables
from .kernels import (
    crosses_plane,
    fill_rows,
    horizon,
    passes_over,
    settle,
    spread_hits,
    take_rows,
    trace_slice,
)
from .transmitter import Transmitter

__all__ = ["fibonacci_directions", "paper_path_gain"]


@lru_cache(maxsize=8)
def fibonacci_directions(n: int) -> np.ndarray:  # [n, 3], read-only
    """Sionna's ray directions: a Fibonacci lattice warped to the uniform sphere."""
    if n == 1:
        x, y = np.array([0.5]), np.array([0.5])
    else:
        k = np.arange(n, dtype=np.float64)
        golden = (1.0 + np.sqrt(5.0)) / 2.0
        x, y = np.mod(k / golden, 1.0), k / (n - 1)
    # Sionna hands the lattice on in float32.
    x, y = x.astype(np.float32).astype(np.float64), y.astype(np.float32).astype(np.float64)
    z = 1.0 - 2.0 * y
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    d = np.column_stack([r * np.cos(2 * np.pi * x), r * np.sin(2 * np.pi * x), z])
    d.setflags(write=False)
    return d


@lru_cache(maxsize=8)
def _initial_rays(
    n: int,
    pattern: str,
    orientation: tuple[float, float, float],
    polarization: str,
    downwards: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The first generation's directions (float64 and float32) and fields, all of the
    lattice or only the rays that leave downwards. Private and never written (left
    writable: numba compiles read-only arrays as another type)."""
    d = fibonacci_directions(n)
    e = field_world(d, pattern, rotation_matrix(*orientation), polarization)
    if downwards:
        down = np.flatnonzero(d[:, 2] < 0)
        d, e = d[down], e[down]
    rays = (np.array(d), np.ascontiguousarray(d, np.float32), np.ascontiguousarray(e))
    return rays


#: Azimuth sectors of the first generation's horizon (:func:`.kernels.horizon`), and the
#: margin [m] by which it is widened against float32 rounding in Embree.
_SECTORS, _HORIZON_MARGIN_M = 512, 0.05


@lru_cache(maxsize=8)
def _lattice_slopes(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Each lattice direction's azimuth sector and upward slope ``dz / |d_xy|`` (-1 for
    directions not upwards, infinite straight up)."""
    d = fibonacci_directions(n)
    azimuth = np.arctan2(d[:, 1], d[:, 0])
    sector = np.clip(np.floor((azimuth + np.pi) / (2 * np.pi / _SECTORS)), 0, _SECTORS - 1)
    with np.errstate(divide="ignore"):
        slope = np.where(d[:, 2] > 0, d[:, 2] / np.hypot(d[:, 0], d[:, 1]), -1.0)
    return sector.astype(np.int64), slope


def _first_cast(geometry: SceneGeometry, tx: Transmitter, n: int) -> np.ndarray | None:
    """The first generation's rays that may meet the scene, or None for all: rays
    leaving upwards more steeply than every triangle around them are known misses."""
    x0, y0, z0 = (float(v) for v in tx.position)
    top, lo, hi = geometry.tall_triangles(z0 - _HORIZON_MARGIN_M)
    slope = np.empty(_SECTORS)
    horizon(top, lo, hi, x0, y0, z0, _HORIZON_MARGIN_M, slope)
    keep = passes_over(*_lattice_slopes(n), slope)
    return None if keep.all() else np.flatnonzero(keep)


def _cast(
    geometry: SceneGeometry,
    o32: np.ndarray,
    d32: np.ndarray,
    index: np.ndarray | None,
    one_origin: bool,
    scratch,
):
    """:meth:`SceneGeometry.cast_slices` over a generation's rays; with ``index`` only
    those rays are cast, the others count as misses (``one_origin``: all rows of
    ``o32`` are the same). Slices ``(start, stop, tfar, triangle)`` cover all rays, in
    order (views of ``scratch``'s arrays where ``index`` is given)."""
    if index is None:
        yield from geometry.cast_slices(o32, d32)
        return
    m, start = len(d32), 0
    o_cast, d_cast, all_tfar, all_prim = scratch
    if len(index) == 0:
        all_prim[:m] = -1
        yield 0, m, all_tfar[:m], all_prim[:m]
        return
    origins = o32[: len(index)] if one_origin else take_rows(o32, index, o_cast)
    for a, b, tfar, prim in geometry.cast_slices(origins, take_rows(d32, index, d_cast)):
        stop = int(index[b - 1]) + 1 if b < len(index) else m
        spread_hits(index[a:b], tfar, prim, all_tfar, all_prim, start, stop)
        yield start, stop, all_tfar[start:stop], all_prim[start:stop]
        start = stop


class _Buffers(threading.local):
    """Two generations of rays and a deposit buffer, reused between maps (per thread)."""

    def __init__(self) -> None:
        self.size, self.cells = 0, 0

    def get(self, n: int, cells: int):
        if n > self.size:
            self.size = n
            self.rays = [
                (
                    np.empty((n, 3)),
                    np.empty((n, 3)),
                    np.empty((n, 3), complex),
                    np.empty((n, 3), np.float32),
                    np.empty((n, 3), np.float32),
                )
                for _ in range(2)
            ]
            # For the casts of a subset of a generation (_cast).
            self.scratch = (
                np.empty((n, 3), np.float32),
                np.empty((n, 3), np.float32),
                np.empty(n, np.float32),
                np.empty(n, np.int32),
            )
        if cells != self.cells:
            self.cells, self.acc = cells, np.empty(cells)
        return self.rays, self.acc, self.scratch


_BUFFERS = _Buffers()
_NO_DRAWS = np.zeros(0)


def paper_path_gain(
    geometry: SceneGeometry,
    tx: Transmitter,
    grid: RadioGrid,
    radio: RadioParams,
    seed: int,
    samples: int | None = None,
) -> tuple[np.ndarray, dict[str, int]]:
    """Monte-Carlo path gain ``[n_y, n_x]`` (linear) and ray statistics.

    Embree casts each depth's rays in one batch, in slices over the tracing threads
    (:meth:`SceneGeometry.cast_slices`); the work between two casts is compiled
    (:func:`.kernels.trace_slice`), and runs on each slice while the next is traced.
    The draws come from ``numpy.random.Generator(seed)``, one per ray that hits the
    scene, in ray order.
    """
    n = samples or radio.samples_per_tx
    rng = np.random.default_rng(seed)
    wavelength = 299_792_458.0 / radio.carrier_frequency_hz
    weight = 4 * np.pi / n * (wavelength / (4 * np.pi)) ** 2 / grid.cell_area_m2
    # Rays leaving upwards from above every building and the plane meet nothing.
    downwards = bool(tx.position[2] > max(geometry.top_z, grid.height_m))
    d0, d0_32, e0 = _initial_rays(n, tx.pattern, tuple(tx.orientation), tx.polarization, downwards)
    m = len(d0)
    (current, following), acc, scratch = _BUFFERS.get(m, grid.n * grid.n)
    o, _, _, o32, _ = current
    fill_rows(o[:m], o32[:m], *(float(v) for v in tx.position))
    o, d, e, o32, d32 = o[:m], d0, e0, o32[:m], d0_32
    normals, material = geometry.normals, geometry.triangle_material
    tables = slab_tables(geometry.materials, radio.carrier_frequency_hz)
    gain = np.zeros(grid.n * grid.n)
    stats = {"rays": n, "segments": 0, "deposits": 0}
    deposited = False
    for depth in range(radio.max_depth + 1):
        stats["segments"] += len(o)
        last = depth == radio.max_depth
        deposit = depth > 0 or radio.los
        # The first depth that deposits adds to the zeros of gain; later ones in a
        # buffer added to it after (the sums numpy's bincount formed, in that order).
        into = gain
        if deposited:
            into = acc
            acc[:] = 0.0
        o_out, d_out, e_out, o32_out, d32_out = following
        front, back = 0, len(o_out)
        # Known without a cast: the first generation's steep upward rays pass over all;
        # at the last depth, only the hits of rays that cross the plane matter.
        index = None
        if depth == 0 and not downwards:
            index = _first_cast(geometry, tx, n)
        if last:
            keep = (
                crosses_plane(o, d, grid.height_m, grid.half_size_m, grid.cell_size_m, grid.n)
                if deposit
                else np.zeros(len(o), bool)
            )
            if index is not None:
                keep[np.setdiff1d(np.arange(len(o)), index)] = False
            index = None if keep.all() else np.flatnonzero(keep)
        for a, b, tfar, prim in _cast(geometry, o32, d32, index, depth == 0, scratch):
            # One draw per ray that hits, in ray order (slice by slice: the same stream).
            hits = 0 if last else int(np.count_nonzero(prim >= 0))
            u = rng.random(hits) if hits else _NO_DRAWS
            count, front, back = trace_slice(
                o[a:b],
                d[a:b],
                e[a:b],
                tfar,
                prim,
                deposit,
                grid.height_m,
                grid.half_size_m,
                grid.cell_size_m,
                grid.n,
                weight,
                into,
                u,
                normals,
                material,
                tables,
                radio.specular_reflection,
                radio.refraction,
                SURFACE_OFFSET_M,
                o_out,
                d_out,
                e_out,
                front,
                back,
            )
            stats["deposits"] += count
        if deposited:
            gain += acc
        deposited = deposited or deposit
        if last:
            break
        m = settle(o_out, d_out, e_out, o32_out, d32_out, front, back)
        if m == 0:
            break
        o, d, e, o32, d32 = o_out[:m], d_out[:m], e_out[:m], o32_out[:m], d32_out[:m]
        current, following = following, current
    return gain.reshape(grid.shape), stats
