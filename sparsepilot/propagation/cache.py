"""Content-addressed radio-map cache under ``artifacts/radiomaps/<city>/``.

A map's key hashes everything that decides it: the scene's content hash, the engine and
its version, the fidelity and radio parameters, the grid, the transmitter and the seed.
Each entry is one ``.npz``; ``index.json`` records its key, what it holds and the file's
SHA-256. A read checks the hash: a corrupted or truncated entry is recomputed and
rewritten, never used; a changed input changes the key, so a stale map is never found.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from ..artifacts import json_bytes, sha256_bytes, sha256_file
from .geometry import SceneGeometry
from .grid import RadioGrid
from .radiomap import RadioMap
from .solver import ENGINE_VERSION
from .transmitter import Transmitter

__all__ = ["RadioMapCache", "map_key"]

INDEX = "index.json"


def map_key(scene_hash: str, solver: Any, tx: Transmitter, grid: RadioGrid, seed: int) -> str:
    """The cache key of a map (hex SHA-256)."""
    radio = asdict(solver.radio)
    radio.pop("fidelity")
    if solver.mode != "paper":
        radio.pop("samples_per_tx")
    return sha256_bytes(json_bytes({
        "scene": scene_hash, "engine": solver.engine, "engine_version": ENGINE_VERSION,
        "fidelity": solver.mode, "radio": radio, "grid": asdict(grid), "tx": tx.key(),
        "seed": seed if solver.mode == "paper" else None}))


def _atomic_write(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class RadioMapCache:
    """Maps of one scene, computed once and verified on every read.

    Parameters
    ----------
    directory
        ``artifacts/radiomaps/<city>``.
    """

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)
        self.recomputed_corrupt = 0

    @property
    def index(self) -> dict[str, Any]:
        path = self.directory / INDEX
        if not path.is_file():
            return {}
        try:
            return json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError:
            return {}  # an unreadable index only costs recomputation

    def _load(self, key: str, entry: dict[str, Any], tx: Transmitter, grid: RadioGrid,
              clip: tuple[float, float]) -> RadioMap | None:
        path = self.directory / entry["file"]
        if not path.is_file() or sha256_file(path) != entry["sha256"]:
            return None
        with np.load(path, allow_pickle=False) as data:
            gain = data["path_gain"].astype(np.float64)
            indoor = data["indoor"]
        return RadioMap(grid, tx, gain, indoor, clip, dict(entry["metadata"], cached=True))

    def get(self, solver: Any, geometry: SceneGeometry, tx: Transmitter, grid: RadioGrid,
            seed: int = 0) -> RadioMap:
        """The map from the cache, or computed (and stored) if absent or corrupted."""
        key = map_key(geometry.content_hash, solver, tx, grid, seed)
        entry = self.index.get(key)
        if entry is not None:
            cached = self._load(key, entry, tx, grid, solver.radio.rss_clip_dbm)
            if cached is not None:
                return cached
            self.recomputed_corrupt += 1
        radio_map = solver(geometry, tx, grid, seed)
        self.put(key, radio_map)
        return radio_map

    def put(self, key: str, radio_map: RadioMap) -> None:
        self.directory.mkdir(parents=True, exist_ok=True)
        buffer = io.BytesIO()
        # float32 keeps 7 digits of a gain that spans 1e-20..1e-5: ample for dB.
        np.savez(buffer, path_gain=radio_map.path_gain.astype(np.float32),
                 indoor=radio_map.indoor)
        data = buffer.getvalue()
        name = f"{radio_map.metadata['fidelity']}-{key[:20]}.npz"
        _atomic_write(self.directory / name, data)
        index = self.index
        index[key] = {"file": name, "sha256": sha256_bytes(data),
                      "transmitter": {"name": radio_map.transmitter.name,
                                      **radio_map.transmitter.key()},
                      "metadata": radio_map.metadata}
        _atomic_write(self.directory / INDEX, json_bytes(index))
