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

from functools import lru_cache

import numpy as np

from ..config import RadioParams
from .antenna import field_world, rotation_matrix
from .geometry import SURFACE_OFFSET_M, SceneGeometry
from .grid import RadioGrid
from .interaction import reflect, surface_coefficients, transmit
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
def _initial_field(n: int, pattern: str, orientation: tuple[float, float, float],
                   polarization: str) -> np.ndarray:  # [n, 3] complex, read-only
    e = field_world(fibonacci_directions(n), pattern, rotation_matrix(*orientation),
                    polarization)
    e.setflags(write=False)
    return e


def paper_path_gain(geometry: SceneGeometry, tx: Transmitter, grid: RadioGrid,
                    radio: RadioParams, seed: int, samples: int | None = None
                    ) -> tuple[np.ndarray, dict[str, int]]:
    """Monte-Carlo path gain ``[n_y, n_x]`` (linear) and ray statistics."""
    n = samples or radio.samples_per_tx
    rng = np.random.default_rng(seed)
    wavelength = 299_792_458.0 / radio.carrier_frequency_hz
    weight = 4 * np.pi / n * (wavelength / (4 * np.pi)) ** 2 / grid.cell_area_m2
    d = fibonacci_directions(n)
    e = _initial_field(n, tx.pattern, tx.orientation, tx.polarization)
    o = np.broadcast_to(np.asarray(tx.position, np.float64), (n, 3))
    gain = np.zeros(grid.n * grid.n)
    stats = {"rays": n, "segments": 0, "deposits": 0}
    if tx.position[2] > max(geometry.top_z, grid.height_m):
        # Rays leaving upwards from above every building and the plane meet nothing.
        down = np.flatnonzero(d[:, 2] < 0)
        o, d, e = o[down], d[down], e[down]
    for depth in range(radio.max_depth + 1):
        t_hit, prim = geometry.intersect(o, d)
        stats["segments"] += len(o)
        if depth > 0 or radio.los:
            with np.errstate(divide="ignore", invalid="ignore"):
                t_plane = (grid.height_m - o[:, 2]) / d[:, 2]
            crossing = np.flatnonzero((t_plane > 0) & (t_plane < t_hit))
            dc = d[crossing]
            cell = grid.flat_index(o[crossing] + t_plane[crossing, None] * dc)
            inside = cell >= 0
            ec = e[crossing]
            power = (ec.real ** 2 + ec.imag ** 2).sum(axis=1) / np.abs(dc[:, 2])
            gain += np.bincount(cell[inside], weights=power[inside] * weight,
                                minlength=gain.size)
            stats["deposits"] += int(inside.sum())
        keep = np.flatnonzero(prim >= 0)
        if depth == radio.max_depth or len(keep) == 0:
            break
        o, d, e, t_hit, prim = o[keep], d[keep], e[keep], t_hit[keep], prim[keep]
        c = surface_coefficients(geometry, prim, d, radio.carrier_frequency_hz)
        p_reflect = c.reflectance if radio.specular_reflection else np.zeros(len(d))
        p_refract = c.transmittance if radio.refraction else np.zeros(len(d))
        total = p_reflect + p_refract
        pr = np.divide(p_reflect, total, out=np.zeros_like(total), where=total > 0)
        u = rng.random(len(d))
        reflected = np.flatnonzero((u < pr) & (total > 0))
        refracted = np.flatnonzero((u >= pr) & (total > 0) & (pr < 1))
        hit = o + t_hit[:, None] * d
        c_r, c_t = c.take(reflected), c.take(refracted)
        e_r, d_r = reflect(e[reflected], d[reflected], c_r)
        e_t = transmit(e[refracted], d[refracted], c_t)
        e = np.concatenate([e_r / np.sqrt(pr[reflected])[:, None],
                            e_t / np.sqrt(1.0 - pr[refracted])[:, None]])
        d = np.concatenate([d_r / np.linalg.norm(d_r, axis=1, keepdims=True), d[refracted]])
        o = np.concatenate([hit[reflected] + SURFACE_OFFSET_M * c_r.normal,
                            hit[refracted] - SURFACE_OFFSET_M * c_t.normal])
    return gain.reshape(grid.shape), stats
