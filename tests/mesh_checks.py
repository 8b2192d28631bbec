"""Mesh checks shared by the scene tests."""

from __future__ import annotations

import numpy as np

from sparsepilot.scene.mesh import SceneMesh


def is_closed(mesh: SceneMesh) -> bool:
    """No boundary: every edge bounds an even number of faces, each direction equally often.

    This is trimesh's watertightness, relaxed for one valid case: where a hole touches its
    shell at a vertex, the vertical edge there bounds four walls (a pinch, not a leak).
    """
    edges = np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]], mesh.faces[:, [2, 0]]])
    forward = edges[:, 0] < edges[:, 1]
    key = np.sort(edges, axis=1)
    _, inverse = np.unique(key, axis=0, return_inverse=True)
    balance = np.bincount(inverse.reshape(-1), weights=np.where(forward, 1, -1))
    return bool(np.all(balance == 0))
