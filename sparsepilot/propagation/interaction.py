"""Specular reflection and slab transmission of a polarised field at a surface.

The field travels as a complex 3-vector perpendicular to its direction. At a surface
of unit normal ``n`` (facing the incoming wave), it splits into the TE component along
``s = k x n / |k x n|`` and the TM component along ``p = s x k``; reflection maps them
to ``r_te s + r_tm (s x k_r)`` with ``k_r = k - 2 (k.n) n``, transmission through the
slab to ``t_te s + t_tm p`` with the direction unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .geometry import SceneGeometry
from .materials import RadioMaterial, slab_coefficients

__all__ = ["Coefficients", "surface_coefficients", "reflect", "transmit", "slab_tables"]


@dataclass(frozen=True)
class Coefficients:
    """Per-hit quantities: oriented normal, TE basis vector and slab coefficients."""

    normal: np.ndarray  # [n, 3], facing the incoming wave
    cos_theta: np.ndarray  # [n]
    s: np.ndarray  # [n, 3]
    r_te: np.ndarray  # [n] complex
    r_tm: np.ndarray
    t_te: np.ndarray
    t_tm: np.ndarray

    def take(self, index: np.ndarray) -> Coefficients:
        """The coefficients of a subset of the hits."""
        return Coefficients(*(getattr(self, f)[index] for f in
                              ("normal", "cos_theta", "s", "r_te", "r_tm", "t_te", "t_tm")))

    @property
    def reflectance(self) -> np.ndarray:
        return np.abs(self.r_te) ** 2 + np.abs(self.r_tm) ** 2

    @property
    def transmittance(self) -> np.ndarray:
        return np.abs(self.t_te) ** 2 + np.abs(self.t_tm) ** 2


def surface_coefficients(geometry: SceneGeometry, triangles: np.ndarray,
                         directions: np.ndarray, frequency_hz: float) -> Coefficients:
    """Coefficients for waves travelling along ``directions`` that hit ``triangles``."""
    wavelength = 299_792_458.0 / frequency_hz
    normal = geometry.normals[triangles]
    facing = np.sum(normal * directions, axis=1)
    normal = normal * -np.sign(np.where(facing == 0, -1.0, facing))[:, None]
    cos_theta = np.clip(-np.sum(normal * directions, axis=1), 0.0, 1.0)
    s = np.cross(directions, normal)
    norm = np.linalg.norm(s, axis=1)
    # At normal incidence TE is any direction in the surface.
    fallback = np.cross(normal, np.where(np.abs(normal[:, :1]) < 0.9, [[1.0, 0, 0]],
                                         [[0, 1.0, 0]]))
    s = np.where(norm[:, None] > 1e-9, s, fallback)
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    coefficients = [np.zeros(len(triangles), complex) for _ in range(4)]
    kinds = geometry.material_index[triangles]
    for k, material in enumerate(geometry.materials):
        sel = kinds == k
        if sel.any():
            table = _slab_table(material, frequency_hz, wavelength)  # [4, m]
            x = cos_theta[sel] * (len(_COS_GRID) - 1)
            i = np.minimum(x.astype(np.int64), len(_COS_GRID) - 2)
            f = x - i
            values = table[:, i] * (1 - f) + table[:, i + 1] * f
            for out, value in zip(coefficients, values):
                out[sel] = value
    return Coefficients(normal, cos_theta, s, *coefficients)


# The slab coefficients are smooth in cos(theta): tabulated finely and interpolated they
# cost a tenth of the complex arithmetic, within 1e-5 of it (tests/test_propagation.py).
_COS_GRID = np.linspace(0.0, 1.0, 8193)


@lru_cache(maxsize=16)
def _slab_table(material: RadioMaterial, frequency_hz: float, wavelength: float
                ) -> np.ndarray:  # [4, len(_COS_GRID)] complex: r_te, r_tm, t_te, t_tm
    table = np.array(slab_coefficients(_COS_GRID, material.permittivity(frequency_hz),
                                       material.thickness_m, wavelength))
    table.setflags(write=False)
    return table


@lru_cache(maxsize=16)
def slab_tables(materials: tuple[RadioMaterial, ...], frequency_hz: float
                ) -> np.ndarray:  # [len(materials), len(_COS_GRID), 4] complex, read-only
    """The slab tables of ``materials`` stacked, for the compiled kernels
    (:mod:`.kernels`): ``[k, i, c]`` is coefficient ``c`` (r_te, r_tm, t_te, t_tm) of
    material ``k`` at ``cos(theta) = _COS_GRID[i]`` (the four side by side: one lookup
    reads two neighbouring cache lines)."""
    wavelength = 299_792_458.0 / frequency_hz
    tables = np.ascontiguousarray(np.stack([_slab_table(m, frequency_hz, wavelength).T
                                            for m in materials]))
    tables.setflags(write=False)
    return tables


def _components(field: np.ndarray, directions: np.ndarray, c: Coefficients):
    p_in = np.cross(c.s, directions)
    return (np.einsum("ij,ij->i", field, c.s), np.einsum("ij,ij->i", field, p_in), p_in)


def reflect(field: np.ndarray, directions: np.ndarray, c: Coefficients
            ) -> tuple[np.ndarray, np.ndarray]:
    """Reflected ``(field, direction)``."""
    e_s, e_p, _ = _components(field, directions, c)
    out = directions + 2.0 * c.cos_theta[:, None] * c.normal
    p_out = np.cross(c.s, out)
    return (c.r_te * e_s)[:, None] * c.s + (c.r_tm * e_p)[:, None] * p_out, out


def transmit(field: np.ndarray, directions: np.ndarray, c: Coefficients) -> np.ndarray:
    """Field after crossing the slab (the direction does not change)."""
    e_s, e_p, p_in = _components(field, directions, c)
    return (c.t_te * e_s)[:, None] * c.s + (c.t_tm * e_p)[:, None] * p_in
