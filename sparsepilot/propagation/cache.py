"""Content-addressed radio-map cache under ``artifacts/radiomaps/<city>/``.

A map's key hashes everything that decides it: the scene's content hash and materials,
the solver's own part (its ``cache_key()``: engine and version, fidelity, radio
parameters), the grid, the transmitter and, for a sampled map, the seed.
Each entry is a record ``<fidelity>-<key>.json`` (the key, the transmitter, the metadata,
and the name and SHA-256 of its data file) and the data ``<fidelity>-<key>.<sha>.bin``,
named by its own content hash (one small file per entry, so that a lattice of thousands
of maps never rewrites an index). A read checks the hash: a corrupted or truncated entry
is recomputed and rewritten, never used; a changed input changes the key, so a stale map
is never found.

Concurrent writers (processes or nodes sharing the folder, computing the same key or
others) never leave an entry that reads wrong. Each file is written whole under a
temporary name and renamed into place (atomic on a POSIX file system), the data before
the record that names it; and since a data file's name carries its hash, no writer ever
replaces data that a record points to. A reader thus finds either no record or a record
whose data file is complete and matches it. Two writers of one key (Sionna's parallel
sums make its maps differ in the last bits from run to run) leave the record of the last
rename, pointing to its own data; the other's data file is an orphan, never read.

The data are raw little-endian arrays read back with ``frombuffer``, not a zipped npz:
the environment reads thousands of lattice maps, and a read must not inflate or unzip.
The gains ``[n_y, n_x]`` (float32) are stored as the reached cells' flat indices and
values where that is smaller (a paper-mode map at the paper's sample count leaves most
cells unreached), else dense (a converged map); then the indoor mask ``[n_y, n_x]`` as
bits. Entries in the older format (a compressed ``.npz`` of the dense arrays) still read.
"""

from __future__ import annotations

import io
import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..artifacts import atomic_write_bytes, json_bytes, sha256_bytes
from .geometry import SceneGeometry
from .grid import RadioGrid
from .radiomap import RadioMap
from .solver import RadioSolver
from .transmitter import Transmitter

__all__ = ["RadioMapCache", "map_key"]


def map_key(
    scene_hash: str,
    solver: RadioSolver,
    tx: Transmitter,
    grid: RadioGrid,
    seed: int,
    materials: tuple = (),
) -> str:
    """The cache key of a map (hex SHA-256); ``materials`` are the scene's radio materials.

    The solver's part is its :meth:`~.solver.RadioSolver.cache_key`, whatever the engine;
    the seed counts only for a solver whose maps are sampled (``solver.seeded``).
    """
    transmitter = tx.key()
    transmitter.pop("power_dbm")  # changes the RSS read from a map, not its path gain
    return sha256_bytes(
        json_bytes(
            {
                **solver.cache_key(),
                "scene": scene_hash,
                "materials": [(m.name, m.thickness_m) for m in materials],
                "grid": asdict(grid),
                "tx": transmitter,
                "seed": seed if solver.seeded else None,
            }
        )
    )


def _encode(path_gain: np.ndarray, indoor: np.ndarray) -> tuple[bytes, dict[str, Any]]:
    """An entry's data and its layout: float32 gains (7 digits of a gain spanning
    1e-20..1e-5 are ample for dB), as (int32 index, value) pairs of the reached cells where
    that is smaller, then the indoor mask as bits; raw bytes, read back with ``frombuffer``.
    """
    gain = path_gain.astype(np.float32).ravel()  # [n_y * n_x]
    reached = np.flatnonzero(gain).astype(np.int32)
    sparse = 2 * len(reached) < len(gain)
    parts = [reached, gain[reached]] if sparse else [gain]
    data = b"".join(a.astype(a.dtype.newbyteorder("<")).tobytes() for a in parts)
    data += np.packbits(indoor.ravel()).tobytes()
    return data, {"gain": "sparse" if sparse else "dense", "reached": len(reached)}


def _decode(
    data: bytes, layout: dict[str, Any], shape: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray]:
    """(path gain, indoor) ``[n_y, n_x]`` from an entry's bytes."""
    n = shape[0] * shape[1]
    if layout["gain"] == "sparse":
        k = int(layout["reached"])
        index = np.frombuffer(data, "<i4", k)
        gain = np.zeros(n, np.float32)
        gain[index] = np.frombuffer(data, "<f4", k, offset=4 * k)
        offset = 8 * k
    else:
        gain = np.frombuffer(data, "<f4", n).astype(np.float32)
        offset = 4 * n
    bits = np.frombuffer(data, np.uint8, offset=offset)
    if len(bits) != (n + 7) // 8:
        raise ValueError("size mismatch")
    return gain.reshape(shape), np.unpackbits(bits, count=n).astype(bool).reshape(shape)


def _decode_legacy_npz(data: bytes, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Entries in the older format: a compressed npz of the dense arrays."""
    with np.load(io.BytesIO(data), allow_pickle=False) as arrays:
        gain, indoor = arrays["path_gain"].astype(np.float32), arrays["indoor"]
    if gain.shape != shape or indoor.shape != shape:
        raise ValueError("shape mismatch")
    return gain, indoor


@dataclass(frozen=True)
class EncodedMap:
    """A cache entry's content: the key, the encoded data and layout (:func:`_encode`),
    the transmitter and the map's metadata."""

    key: str
    data: bytes
    layout: dict[str, Any]
    transmitter: dict[str, Any]
    metadata: dict[str, Any]

    @classmethod
    def of(cls, key: str, radio_map: RadioMap) -> EncodedMap:
        data, layout = _encode(radio_map.path_gain, radio_map.indoor)
        return cls(
            key,
            data,
            layout,
            {"name": radio_map.transmitter.name, **radio_map.transmitter.key()},
            radio_map.metadata,
        )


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

    def _record_path(self, key: str, fidelity: str) -> Path:
        return self.directory / f"{fidelity}-{key[:32]}.json"

    def entries(self) -> list[dict[str, Any]]:
        """The records of every entry (for manifests and listings)."""
        records = []
        for path in sorted(self.directory.glob("*.json")):
            try:
                records.append(json.loads(path.read_text(encoding="utf-8")))
            except json.JSONDecodeError:
                continue
        return records

    def _load(
        self, key: str, fidelity: str, tx: Transmitter, grid: RadioGrid, clip: tuple[float, float]
    ) -> RadioMap | None:
        record_path = self._record_path(key, fidelity)
        if not record_path.is_file():
            return None
        try:
            record = json.loads(record_path.read_text(encoding="utf-8"))
            data = (self.directory / record["file"]).read_bytes()
            if record["key"] != key or sha256_bytes(data) != record["sha256"]:
                raise ValueError("mismatch")
            gain, indoor = (
                _decode(data, record["layout"], grid.shape)
                if "layout" in record
                else _decode_legacy_npz(data, grid.shape)
            )
        except (ValueError, KeyError, TypeError, OSError, json.JSONDecodeError):
            self.recomputed_corrupt += 1
            return None
        return RadioMap(grid, tx, gain, indoor, clip, dict(record["metadata"], cached=True))

    def find(
        self,
        solver: RadioSolver,
        geometry: SceneGeometry,
        tx: Transmitter,
        grid: RadioGrid,
        seed: int = 0,
    ) -> RadioMap | None:
        """The map if the cache holds it intact, else None (nothing is computed)."""
        key = map_key(geometry.content_hash, solver, tx, grid, seed, geometry.materials)
        return self._load(key, solver.mode, tx, grid, solver.radio.rss_clip_dbm)

    def get(
        self,
        solver: RadioSolver,
        geometry: SceneGeometry,
        tx: Transmitter,
        grid: RadioGrid,
        seed: int = 0,
    ) -> RadioMap:
        """The map from the cache, or computed (and stored) if absent or corrupted."""
        key = map_key(geometry.content_hash, solver, tx, grid, seed, geometry.materials)
        cached = self._load(key, solver.mode, tx, grid, solver.radio.rss_clip_dbm)
        if cached is not None:
            return cached
        radio_map = solver(geometry, tx, grid, seed)
        entry = self.put(key, radio_map)
        # What later reads will see (the stored precision), so that a run that computed
        # a map and one that read it go on identically.
        gain, indoor = _decode(entry.data, entry.layout, grid.shape)
        return RadioMap(grid, tx, gain, indoor, radio_map.rss_clip_dbm, radio_map.metadata)

    def put(self, key: str, radio_map: RadioMap) -> EncodedMap:
        """Store ``radio_map`` under ``key``; return the entry as stored."""
        entry = EncodedMap.of(key, radio_map)
        self.store(entry)
        return entry

    def store(self, entry: EncodedMap) -> None:
        """Write an entry encoded elsewhere (a worker's, so that the driver only writes)."""
        self.directory.mkdir(parents=True, exist_ok=True)
        digest = sha256_bytes(entry.data)
        record_path = self._record_path(entry.key, entry.metadata["fidelity"])
        data_path = record_path.with_suffix(f".{digest[:16]}.bin")
        atomic_write_bytes(data_path, entry.data)
        # No timing in the record: the BS maps' folder is a stage output that must rebuild
        # byte for byte (see artifacts.write_manifest).
        record = {
            "key": entry.key,
            "file": data_path.name,
            "sha256": digest,
            "layout": entry.layout,
            "transmitter": entry.transmitter,
            "metadata": {k: v for k, v in entry.metadata.items() if k != "seconds"},
        }
        atomic_write_bytes(record_path, json_bytes(record))
