"""Specular reflection and slab transmission of a polarised field at a surface: the
slab coefficients as the compiled kernels read them (:mod:`.kernels` does the rest).

The field travels as a complex 3-vector perpendicular to its direction. At a surface
of unit normal ``n`` (facing the incoming wave), it splits into the TE component along
``s = k x n / |k x n|`` and the TM component along ``p = s x k``; reflection maps them
to ``r_te s + r_tm (s x k_r)`` with ``k_r = k - 2 (k.n) n``, transmission through the
slab to ``t_te s + t_tm p`` with the direction unchanged. The coefficients ``r_te, r_tm,
t_te, t_tm`` (ITU-R P.2040 slabs, :func:`.materials.slab_coefficients`) are tabulated
over cos(theta) and interpolated.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .materials import RadioMaterial, slab_coefficients

__all__ = ["slab_tables"]


# The slab coefficients are smooth in cos(theta): tabulated finely and interpolated they
# cost a tenth of the complex arithmetic, within 1e-5 of it (tests/test_propagation.py).
_COS_GRID = np.linspace(0.0, 1.0, 8193)


@lru_cache(maxsize=16)
def _slab_table(
    material: RadioMaterial, frequency_hz: float, wavelength: float
) -> np.ndarray:  # [4, len(_COS_GRID)] complex: r_te, r_tm, t_te, t_tm
    table = np.array(
        slab_coefficients(
            _COS_GRID, material.permittivity(frequency_hz), material.thickness_m, wavelength
        )
    )
    table.setflags(write=False)
    return table


@lru_cache(maxsize=16)
def slab_tables(
    materials: tuple[RadioMaterial, ...], frequency_hz: float
) -> np.ndarray:  # [len(materials), len(_COS_GRID), 4] complex, read-only
    """The slab tables of ``materials`` stacked, for the compiled kernels
    (:mod:`.kernels`): ``[k, i, c]`` is coefficient ``c`` (r_te, r_tm, t_te, t_tm) of
    material ``k`` at ``cos(theta) = _COS_GRID[i]`` (the four side by side: one lookup
    reads two neighbouring cache lines)."""
    wavelength = 299_792_458.0 / frequency_hz
    tables = np.ascontiguousarray(
        np.stack([_slab_table(m, frequency_hz, wavelength).T for m in materials])
    )
    tables.setflags(write=False)
    return tables
