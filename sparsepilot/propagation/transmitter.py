"""Transmitters: a BS or a UAV radio at a position, with its antenna."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import AntennaPattern, Polarization
from ..errors import RadioMapError
from .antenna import orientation_for, rotation_matrix

__all__ = ["Transmitter"]


@dataclass(frozen=True)
class Transmitter:
    """A transmitter in the local ENU frame.

    Attributes
    ----------
    name
        Identifier (``bs1``, ``uav0``...).
    position
        ``(x, y, z)`` [m], z above ground.
    kind
        ``"bs"`` or ``"uav"``: decides the antenna orientation (see :mod:`.antenna`).
    power_dbm
        Transmit power [dBm].
    pattern
        ``"tr38901"`` or ``"iso"``.
    polarization
        ``"V"`` or ``"H"``.

    The antenna and polarisation come from ``radio.antenna_pattern`` and
    ``radio.polarization``, which :mod:`sparsepilot.config` validates.
    """

    name: str
    position: tuple[float, float, float]
    kind: str
    power_dbm: float
    pattern: AntennaPattern = "tr38901"
    polarization: Polarization = "V"

    def __post_init__(self) -> None:
        if self.kind not in ("bs", "uav"):
            raise RadioMapError(
                f"transmitter {self.name!r}: kind {self.kind!r} is not one of 'bs', 'uav'."
            )

    @property
    def orientation(self) -> tuple[float, float, float]:
        """``(yaw, pitch, roll)`` [rad]."""
        return orientation_for(self.kind, np.asarray(self.position))

    @property
    def rotation(self) -> np.ndarray:  # [3, 3]
        return rotation_matrix(*self.orientation)

    def key(self) -> dict:
        """What determines this transmitter's map, for cache keys (positions to 1 mm)."""
        return {
            "position": [round(float(v), 3) for v in self.position],
            "kind": self.kind,
            "power_dbm": self.power_dbm,
            "pattern": self.pattern,
            "polarization": self.polarization,
        }
