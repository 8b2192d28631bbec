"""ITU-R P.2040 radio materials and single-layer slab coefficients.

The same model as Sionna RT (>= 1.0): permittivity ``a f^b``, conductivity ``c f^d``
(f in GHz), and the slab reflection/transmission coefficients of ITU-R P.2040-4 eqs.
(43)-(44) for a wave incident from vacuum. Refraction leaves a ray's direction unchanged
(a slab, not a half-space): what crosses a wall continues straight on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import RadioMapError
from ..itu import ITU_PARAMETERS

__all__ = ["RadioMaterial", "fresnel_coefficients", "slab_coefficients"]

EPSILON_0 = 8.8541878128e-12  # [F/m]
SPEED_OF_LIGHT = 299_792_458.0  # [m/s]


@dataclass(frozen=True)
class RadioMaterial:
    """An ITU material as a slab of given thickness.

    Attributes
    ----------
    name
        ITU name, with or without the ``itu_`` prefix.
    thickness_m
        Slab thickness [m].
    """

    name: str
    thickness_m: float

    @property
    def kind(self) -> str:
        return self.name.removeprefix("itu_")

    def permittivity(self, frequency_hz: float) -> complex:
        """Complex relative permittivity ``eta = eps_r - j sigma / (eps_0 omega)``.

        Raises
        ------
        RadioMapError
            For an unknown material, or a frequency outside its ITU-R P.2040 bands.
        """
        if self.kind not in ITU_PARAMETERS:
            raise RadioMapError(
                f"unknown ITU material {self.name!r}; known: {', '.join(ITU_PARAMETERS)}."
            )
        f_ghz = frequency_hz / 1e9
        for (low, high), (a, b, c, d) in ITU_PARAMETERS[self.kind].items():
            if low <= f_ghz <= high:
                eps_r, sigma = a * f_ghz**b, c * f_ghz**d
                return complex(eps_r, -sigma / (EPSILON_0 * 2 * np.pi * frequency_hz))
        bands = ", ".join(f"{lo:g}-{hi:g} GHz" for lo, hi in ITU_PARAMETERS[self.kind])
        raise RadioMapError(
            f"ITU material {self.name!r} is defined for {bands}, not at "
            f"{f_ghz:g} GHz; choose another material or carrier."
        )


def fresnel_coefficients(cos_theta: np.ndarray, eta: complex) -> tuple[np.ndarray, np.ndarray]:
    """Half-space Fresnel reflection coefficients ``(r_te, r_tm)`` from vacuum.

    Parameters
    ----------
    cos_theta
        Cosine of the angle of incidence, measured from the normal, in [0, 1].
    """
    a = np.sqrt(eta - (1.0 - cos_theta**2) + 0j)
    r_te = (cos_theta - a) / (cos_theta + a)
    r_tm = (eta * cos_theta - a) / (eta * cos_theta + a)
    return r_te, r_tm


def slab_coefficients(
    cos_theta: np.ndarray, eta: complex, thickness_m: float, wavelength_m: float
) -> tuple[np.ndarray, ...]:
    """Slab coefficients ``(r_te, r_tm, t_te, t_tm)``, ITU-R P.2040-4 eqs. (43)-(44)."""
    q = 2 * np.pi * thickness_m / wavelength_m * np.sqrt(eta - (1.0 - cos_theta**2) + 0j)
    r_te_p, r_tm_p = fresnel_coefficients(cos_theta, eta)
    e1, e2 = np.exp(-1j * q), np.exp(-2j * q)
    den_te, den_tm = 1 - r_te_p**2 * e2, 1 - r_tm_p**2 * e2
    return (
        r_te_p * (1 - e2) / den_te,
        r_tm_p * (1 - e2) / den_tm,
        (1 - r_te_p**2) * e1 / den_te,
        (1 - r_tm_p**2) * e1 / den_tm,
    )
