"""Antenna element patterns and their orientation, as Sionna RT models them.

A pattern gives the far field of one element in its own frame, boresight along +x:
``E = C_theta(theta', phi') theta_hat'`` for vertical polarisation. The element frame
is rotated to the world by yaw (about z), pitch (about y, positive tilts boresight
down) and roll (about x), ``R = Rz(yaw) Ry(pitch) Rx(roll)``, Sionna's convention.

Orientation per transmitter kind (ours, documented): a UAV's boresight points straight
down (pitch 90 deg), it serves the ground below it; a BS's boresight is horizontal
towards the centre of the region with a mechanical downtilt of 10 deg.
"""

from __future__ import annotations

import numpy as np

__all__ = ["PATTERNS", "tr38901_gain_db", "rotation_matrix", "field_world", "orientation_for"]

BS_DOWNTILT_DEG = 10.0


def tr38901_gain_db(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """3GPP TR 38.901 Table 7.3-1 element gain [dBi]; zenith theta, azimuth phi [rad]."""
    phi = (phi + np.pi) % (2 * np.pi) - np.pi
    theta_3db = phi_3db = np.radians(65.0)
    a_v = -np.minimum(12.0 * ((theta - np.pi / 2) / theta_3db) ** 2, 30.0)
    a_h = -np.minimum(12.0 * (phi / phi_3db) ** 2, 30.0)
    return -np.minimum(-(a_v + a_h), 30.0) + 8.0


def _iso_gain_db(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    return np.zeros_like(theta)


PATTERNS = {"tr38901": tr38901_gain_db, "iso": _iso_gain_db}


def rotation_matrix(yaw: float, pitch: float, roll: float) -> np.ndarray:  # [3, 3]
    """``Rz(yaw) Ry(pitch) Rx(roll)`` [rad]."""
    cz, sz, cy, sy, cx, sx = (
        np.cos(yaw),
        np.sin(yaw),
        np.cos(pitch),
        np.sin(pitch),
        np.cos(roll),
        np.sin(roll),
    )
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    return rz @ ry @ rx


def orientation_for(kind: str, position: np.ndarray) -> tuple[float, float, float]:
    """``(yaw, pitch, roll)`` [rad] of a transmitter of the given kind ("uav" or "bs")."""
    if kind == "uav":
        return (0.0, np.pi / 2, 0.0)
    if kind == "bs":
        yaw = float(np.arctan2(-position[1], -position[0])) if np.hypot(*position[:2]) > 1 else 0.0
        return (yaw, np.radians(BS_DOWNTILT_DEG), 0.0)
    raise ValueError(f"unknown transmitter kind {kind!r}; use 'uav' or 'bs'")


def field_world(
    directions: np.ndarray, pattern: str, rotation: np.ndarray, polarization: str = "V"
) -> np.ndarray:  # [n, 3] complex
    """The element's far-field vector in world coordinates for unit ``directions`` [n, 3].

    ``|E|^2`` is the gain (linear); the vector is perpendicular to the direction, along
    the element's theta_hat (V) or phi_hat (H).
    """
    local = directions @ rotation  # R^T d, row-wise
    theta = np.arccos(np.clip(local[:, 2], -1.0, 1.0))
    phi = np.arctan2(local[:, 1], local[:, 0])
    amplitude = np.sqrt(10.0 ** (PATTERNS[pattern](theta, phi) / 10.0))
    ct, st, cp, sp = np.cos(theta), np.sin(theta), np.cos(phi), np.sin(phi)
    if polarization == "V":
        unit = np.column_stack([ct * cp, ct * sp, -st])  # theta_hat
    else:
        unit = np.column_stack([-sp, cp, np.zeros_like(sp)])  # phi_hat
    return ((unit * amplitude[:, None]) @ rotation.T).astype(np.complex128)
