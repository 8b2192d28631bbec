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

__all__ = ["ITU_PARAMETERS", "RadioMaterial", "fresnel_coefficients", "slab_coefficients"]

EPSILON_0 = 8.8541878128e-12  # [F/m]
SPEED_OF_LIGHT = 299_792_458.0  # [m/s]

#: ``(f_min, f_max) [GHz] -> (a, b, c, d)`` per material: ITU-R P.2040 Table 3, the bands
#: below 100 GHz that Sionna RT uses.
ITU_PARAMETERS = {
    "vacuum": {(0.001, 100.0): (1.0, 0.0, 0.0, 0.0)},
    "concrete": {(1.0, 100.0): (5.24, 0.0, 0.0462, 0.7822)},
    "brick": {(1.0, 40.0): (3.91, 0.0, 0.0238, 0.16)},
    "plasterboard": {(1.0, 100.0): (2.73, 0.0, 0.0085, 0.9395)},
    "wood": {(0.001, 100.0): (1.99, 0.0, 0.0047, 1.0718)},
    "glass": {(0.1, 100.0): (6.31, 0.0, 0.0036, 1.3394)},
    "ceiling_board": {(1.0, 100.0): (1.48, 0.0, 0.0011, 1.0750)},
    "chipboard": {(1.0, 100.0): (2.58, 0.0, 0.0217, 0.7800)},
    "plywood": {(1.0, 40.0): (2.71, 0.0, 0.33, 0.0)},
    "marble": {(1.0, 60.0): (7.074, 0.0, 0.0055, 0.9262)},
    "floorboard": {(50.0, 100.0): (3.66, 0.0, 0.0044, 1.3515)},
    "vinyl_tile": {(1.0, 40.0): (3.62, 0.0, 0.0051, 0.8422)},
    "carpet_tile": {(1.0, 40.0): (2.08, 0.0, 0.0009, 0.8200)},
    "asphalt_concrete": {(1.0, 40.0): (4.83, 0.0, 0.0108, 1.3969)},
    "metal": {(1.0, 100.0): (1.0, 0.0, 1e7, 0.0)},
    "very_dry_ground": {(1.0, 10.0): (3.0, 0.0, 0.00015, 2.52)},
    "medium_dry_ground": {(1.0, 10.0): (15.0, -0.1, 0.035, 1.63)},
    "wet_ground": {(1.0, 10.0): (30.0, -0.4, 0.15, 1.30)},
}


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
            raise RadioMapError(f"unknown ITU material {self.name!r}; known: "
                                f"{', '.join(ITU_PARAMETERS)}.")
        f_ghz = frequency_hz / 1e9
        for (low, high), (a, b, c, d) in ITU_PARAMETERS[self.kind].items():
            if low <= f_ghz <= high:
                eps_r, sigma = a * f_ghz ** b, c * f_ghz ** d
                return complex(eps_r, -sigma / (EPSILON_0 * 2 * np.pi * frequency_hz))
        bands = ", ".join(f"{lo:g}-{hi:g} GHz" for lo, hi in ITU_PARAMETERS[self.kind])
        raise RadioMapError(f"ITU material {self.name!r} is defined for {bands}, not at "
                            f"{f_ghz:g} GHz; choose another material or carrier.")


def fresnel_coefficients(cos_theta: np.ndarray, eta: complex
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Half-space Fresnel reflection coefficients ``(r_te, r_tm)`` from vacuum.

    Parameters
    ----------
    cos_theta
        Cosine of the angle of incidence, measured from the normal, in [0, 1].
    """
    a = np.sqrt(eta - (1.0 - cos_theta ** 2) + 0j)
    r_te = (cos_theta - a) / (cos_theta + a)
    r_tm = (eta * cos_theta - a) / (eta * cos_theta + a)
    return r_te, r_tm


def slab_coefficients(cos_theta: np.ndarray, eta: complex, thickness_m: float,
                      wavelength_m: float) -> tuple[np.ndarray, ...]:
    """Slab coefficients ``(r_te, r_tm, t_te, t_tm)``, ITU-R P.2040-4 eqs. (43)-(44)."""
    q = 2 * np.pi * thickness_m / wavelength_m * np.sqrt(eta - (1.0 - cos_theta ** 2) + 0j)
    r_te_p, r_tm_p = fresnel_coefficients(cos_theta, eta)
    e1, e2 = np.exp(-1j * q), np.exp(-2j * q)
    den_te, den_tm = 1 - r_te_p ** 2 * e2, 1 - r_tm_p ** 2 * e2
    return (r_te_p * (1 - e2) / den_te, r_tm_p * (1 - e2) / den_tm,
            (1 - r_te_p ** 2) * e1 / den_te, (1 - r_tm_p ** 2) * e1 / den_tm)
