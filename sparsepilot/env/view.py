"""The privileged view of the network that the full-information baselines may read."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["NetworkView"]


@dataclass(frozen=True)
class NetworkView:
    """The privileged view of one step (local ENU [m]): what Greedy, Open- and Closed-loop
    may use, never part of a belief observation."""

    uavs: np.ndarray  # [M, 3]
    users: np.ndarray  # [N_u, 2]
    covered: np.ndarray  # [N_u] bool
    limits: np.ndarray  # [3] max |dx|, |dy|, |dz| per step [m]
    half_m: float  # the region is [-half_m, half_m]^2 horizontally [m]
    z_range_m: tuple[float, float]  # the UAVs' altitude range [m]
