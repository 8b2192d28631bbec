"""Write evaluation episodes to one MCAP file per run, with Foxglove views.

Channels (all JSON messages, JSON-Schema schemas, see :mod:`.schemas`):

- ``/run``: the run's metadata, once;
- ``/episode``: each episode's start and metrics;
- ``/step``: every :class:`~sparsepilot.records.StepRecord` field, and ``reports``, the
  number of reports its probe took;
- ``/scene/buildings``: the buildings as a ``foxglove.SceneUpdate``, once (if a scene is given);
- ``/scene/network``: users and UAVs as a ``foxglove.SceneUpdate``, at t = 0 and every step;
- ``/belief``: the belief map as a ``foxglove.Grid``, every step.

Time is synthetic: step t of an episode is logged at ``start + t`` seconds, where ``start``
is the sum of ``T + 1`` over the earlier episodes (``episode_index * (T + 1)`` for a constant
horizon), so that a file plays back episode after episode in Foxglove. The layout of
:func:`~sparsepilot.logs.layout.layout_path` opens these views (``docs/logs.md``).
"""

from __future__ import annotations

import base64
import json
import math
from contextlib import ExitStack
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
from mcap.writer import Writer

from ..artifacts import atomic_file
from ..errors import ArtifactError
from ..records import EpisodeRecord, StepRecord
from ..scene.mesh import GROUND
from .schemas import RUN_KEYS, SCHEMAS, TOPIC_SCHEMAS

__all__ = ["EpisodeLogWriter", "FRAME_ID", "PROFILE"]

#: Foxglove frame of every view: the scene's local ENU frame (x east, y north, z up) [m].
FRAME_ID = "enu"
PROFILE = "sparsepilot-episodes"
NS = 1_000_000_000

GREY = {"r": 0.62, "g": 0.62, "b": 0.62, "a": 1.0}
GREEN = {"r": 0.1, "g": 0.75, "b": 0.2, "a": 1.0}
RED = {"r": 0.9, "g": 0.15, "b": 0.1, "a": 1.0}
BLUE = {"r": 0.15, "g": 0.35, "b": 0.95, "a": 1.0}
WHITE = {"r": 1.0, "g": 1.0, "b": 1.0, "a": 1.0}
IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
USER_DIAMETER_M = 8.0
UAV_DIAMETER_M = 30.0
#: Belief channels as packed float32 fields of a Grid cell.
BELIEF_FIELDS = ("outage", "deficiency", "uncertainty")
FLOAT32 = 7  # foxglove.NumericType


def _json(message: dict[str, Any]) -> bytes:
    # NaN is not JSON; the caller maps non-finite metrics to null, anything else is a bug.
    return json.dumps(message, separators=(",", ":"), allow_nan=False).encode()


def _finite_or_none(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _time(ns: int) -> dict[str, int]:
    return {"sec": ns // NS, "nsec": ns % NS}


def _pose(x: float, y: float, z: float) -> dict[str, Any]:
    return {"position": {"x": float(x), "y": float(y), "z": float(z)}, "orientation": IDENTITY}


def _entity(entity_id: str, ns: int, **primitives: list) -> dict[str, Any]:
    """A SceneEntity with every primitive array present (Foxglove's schema requires them)."""
    out: dict[str, Any] = {
        "timestamp": _time(ns),
        "frame_id": FRAME_ID,
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": primitives.pop("metadata", []),
    }
    for name in (
        "arrows",
        "cubes",
        "spheres",
        "cylinders",
        "lines",
        "triangles",
        "texts",
        "models",
    ):
        out[name] = primitives.get(name, [])
    return out


def _sphere(x: float, y: float, z: float, diameter: float, color: dict) -> dict[str, Any]:
    return {
        "pose": _pose(x, y, z),
        "size": {"x": diameter, "y": diameter, "z": diameter},
        "color": color,
    }


def buildings_update(mesh, ns: int = 0) -> dict[str, Any]:
    """The walls and roofs of ``mesh`` (a SceneMesh, local ENU [m]) as one triangle list."""
    faces = mesh.faces[mesh.material != GROUND]
    used, inverse = np.unique(faces, return_inverse=True)
    # Centimetres are plenty for a view and keep the JSON of a city mesh small.
    points = [{"x": x, "y": y, "z": z} for x, y, z in np.round(mesh.vertices[used], 2).tolist()]
    triangles = {
        "pose": _pose(0, 0, 0),
        "points": points,
        "color": GREY,
        "colors": [],
        "indices": inverse.ravel().tolist(),
    }
    return {"deletions": [], "entities": [_entity("buildings", ns, triangles=[triangles])]}


def network_update(
    users: np.ndarray,
    uavs: np.ndarray,
    best_rss_dbm: np.ndarray,
    threshold_dbm: float,
    ns: int,
    coverage: float,
) -> dict[str, Any]:
    """Users (green if covered, else red) and labelled UAVs, local ENU [m].

    Entity ids are the same at every step (``users``, ``uav/<k>``) so that Foxglove replaces
    the previous step's entities instead of piling them up.
    """
    covered = np.asarray(best_rss_dbm) >= threshold_dbm
    spheres = [
        _sphere(x, y, USER_DIAMETER_M / 2, USER_DIAMETER_M, GREEN if ok else RED)
        for (x, y), ok in zip(np.asarray(users, float).tolist(), covered)
    ]
    entities = [
        _entity(
            "users",
            ns,
            spheres=spheres,
            metadata=[{"key": "coverage", "value": f"{100 * coverage:.1f}%"}],
        )
    ]
    for k, (x, y, z) in enumerate(np.asarray(uavs, float).tolist()):
        label = {
            "pose": _pose(x, y, z + UAV_DIAMETER_M),
            "billboard": True,
            "font_size": 14.0,
            "scale_invariant": True,
            "color": WHITE,
            "text": f"UAV {k} ({z:.0f} m)",
        }
        entities.append(
            _entity(f"uav/{k}", ns, texts=[label], spheres=[_sphere(x, y, z, UAV_DIAMETER_M, BLUE)])
        )
    return {"deletions": [], "entities": entities}


def belief_grid(belief: np.ndarray, half_size_m: float, grid_size: int, ns: int) -> dict[str, Any]:
    """The belief map [N_g, N_g, 3] (rows along y, from the south) as a ``foxglove.Grid``
    over the region ``[-h, h]^2`` of the local ENU frame."""
    belief = np.asarray(belief)
    if belief.shape != (grid_size, grid_size, len(BELIEF_FIELDS)):
        raise ValueError(
            f"belief of shape {belief.shape} does not match the run's grid_size {grid_size}"
        )
    cell = 2 * half_size_m / grid_size
    stride = 4 * len(BELIEF_FIELDS)
    # C order of [iy, ix, channel] is what Foxglove reads: y-major rows of interleaved cells.
    data = np.ascontiguousarray(belief, dtype="<f4").tobytes()
    return {
        "timestamp": _time(ns),
        "frame_id": FRAME_ID,
        "pose": _pose(-half_size_m, -half_size_m, 0.0),
        "column_count": grid_size,
        "cell_size": {"x": cell, "y": cell},
        "row_stride": stride * grid_size,
        "cell_stride": stride,
        "fields": [
            {"name": name, "offset": 4 * k, "type": FLOAT32} for k, name in enumerate(BELIEF_FIELDS)
        ],
        "data": base64.b64encode(data).decode("ascii"),
    }


def episode_message(
    index: int, city: str, record: EpisodeRecord, metrics: dict[str, float]
) -> dict[str, Any]:
    return {
        "episode": index,
        "seed": int(record.seed),
        "method": record.method,
        "city": city,
        "horizon": len(record.steps),
        "users": np.asarray(record.users, float).tolist(),
        "initial_uavs": np.asarray(record.initial_uavs, float).tolist(),
        "initial_best_rss_dbm": np.asarray(record.initial_best_rss_dbm, float).tolist(),
        "initial_serving": np.asarray(record.initial_serving, int).tolist(),
        "initial_coverage": float(record.initial_coverage),
        "n_transmitters": int(record.n_transmitters),
        "probing_measurements": int(record.probing_measurements),
        "metrics": {k: _finite_or_none(v) for k, v in metrics.items()},
    }


def step_message(index: int, seed: int, step: StepRecord) -> dict[str, Any]:
    return {
        "episode": index,
        "seed": int(seed),
        "t": int(step.t),
        # float32 values widen to doubles exactly, so they read back bit for bit
        "action": np.asarray(step.action).tolist(),
        "uavs": np.asarray(step.uavs, float).tolist(),
        "probed_cells": [int(c) for c in step.probed_cells],
        "probed_users": [int(u) for u in step.probed_users],
        "reported_rss_dbm": [float(r) for r in step.reported_rss_dbm],
        "reports": len(step.probed_users),
        "distinct_cells": int(step.distinct_cells),
        "belief": np.asarray(step.belief).tolist(),
        "best_rss_dbm": np.asarray(step.best_rss_dbm, float).tolist(),
        "serving": np.asarray(step.serving, int).tolist(),
        "coverage": float(step.coverage),
        "reward": float(step.reward),
        "reward_terms": {k: float(v) for k, v in step.reward_terms.items()},
        "invalid": int(step.invalid),
    }


class EpisodeLogWriter:
    """Context manager writing one run's episodes to an MCAP file.

    The file is written through :func:`~sparsepilot.artifacts.atomic_file`, held open for
    the writer's lifetime: a temporary sibling renamed into place on a clean exit and
    removed on an exception, so no half-written log is ever left.

    Parameters
    ----------
    path
        The ``.mcap`` file to write (replaced if it exists).
    scene
        The scene artifact, for the ``/scene/buildings`` view; None skips that channel.
    run
        ``study, city, method, variant, params_hash, code_version, load_users`` (str),
        ``threshold_dbm``, ``rss_floor_dbm`` [dBm], ``percentile``, ``half_size_m`` [m]
        (float), ``train_seed`` (-1 for a baseline) and ``grid_size`` (int); extra keys are
        kept.

    Examples
    --------
    >>> with EpisodeLogWriter(path, scene=scene, run=run) as log:   # doctest: +SKIP
    ...     log.write_episode(record, episode_metrics(record, -90.0, 10, floor_dbm=-140.0,
    ...                                                  load_users="all"))
    """

    def __init__(self, path: str | Path, *, scene, run: dict[str, Any]) -> None:
        missing = [k for k in RUN_KEYS if k not in run]
        if missing:
            raise ArtifactError(
                f"episode log {str(path)!r}: the run metadata lacks {', '.join(missing)}."
            )
        self.path, self.scene = Path(path), scene
        self.run = {
            **run,
            "threshold_dbm": float(run["threshold_dbm"]),
            "percentile": float(run["percentile"]),
            "rss_floor_dbm": float(run["rss_floor_dbm"]),
            "train_seed": int(run["train_seed"]),
            "half_size_m": float(run["half_size_m"]),
            "grid_size": int(run["grid_size"]),
        }
        self.episodes = 0
        self._next_s = 0  # start of the next episode [s of synthetic time]
        self._open = ExitStack()  # holds the atomic file from __enter__ to __exit__
        self._writer: Writer | None = None
        self._channels: dict[str, int] = {}

    # --- context -------------------------------------------------------------------------
    def __enter__(self) -> EpisodeLogWriter:
        with ExitStack() as opening:  # a failed start discards the file at once
            file = opening.enter_context(atomic_file(self.path))
            self._start(file)
            self._open = opening.pop_all()
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        """Finish the log and move it into place, or, on an exception, discard it."""
        if exc_type is not None:
            return bool(self._open.__exit__(exc_type, exc, tb))
        assert self._writer is not None  # __enter__ started it
        with self._open:  # an error while finishing discards the file too
            self._writer.finish()
        return False

    def _start(self, file: BinaryIO) -> None:
        from .. import __version__

        self._writer = Writer(file)
        self._writer.start(profile=PROFILE, library=f"sparsepilot {__version__}")
        schema_ids: dict[str, int] = {}
        for topic, name in TOPIC_SCHEMAS.items():
            if topic == "/scene/buildings" and self.scene is None:
                continue
            if name not in schema_ids:
                schema_ids[name] = self._writer.register_schema(
                    name=name,
                    encoding="jsonschema",
                    data=json.dumps(SCHEMAS[name], indent=1).encode(),
                )
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding="json", schema_id=schema_ids[name]
            )
        self._write("/run", 0, self.run)
        if self.scene is not None:
            self._write("/scene/buildings", 0, buildings_update(self.scene.mesh(), 0))

    def _write(self, topic: str, ns: int, message: dict[str, Any]) -> None:
        if self._writer is None:
            raise RuntimeError("EpisodeLogWriter must be used as a context manager")
        self._writer.add_message(
            self._channels[topic], log_time=ns, publish_time=ns, data=_json(message)
        )

    # --- episodes ------------------------------------------------------------------------
    def write_episode(self, record: EpisodeRecord, metrics: dict[str, float]) -> None:
        """Append one episode: ``/episode`` and the t = 0 network view at its start, then
        ``/step``, ``/scene/network`` and ``/belief`` at every step t = 1..T."""
        run, index = self.run, self.episodes
        start = self._next_s
        ns = start * NS
        self._write("/episode", ns, episode_message(index, run["city"], record, metrics))
        self._write(
            "/scene/network",
            ns,
            network_update(
                record.users,
                record.initial_uavs,
                record.initial_best_rss_dbm,
                run["threshold_dbm"],
                ns,
                record.initial_coverage,
            ),
        )
        for step in record.steps:
            ns = (start + step.t) * NS
            self._write("/step", ns, step_message(index, record.seed, step))
            self._write(
                "/scene/network",
                ns,
                network_update(
                    record.users,
                    step.uavs,
                    step.best_rss_dbm,
                    run["threshold_dbm"],
                    ns,
                    step.coverage,
                ),
            )
            self._write(
                "/belief", ns, belief_grid(step.belief, run["half_size_m"], run["grid_size"], ns)
            )
        self.episodes += 1
        self._next_s = start + len(record.steps) + 1
