"""The twin-parity study: our engine's UAV maps against Sionna RT's on the original scenes.

The twin's maps come from our Embree engine, in two modes: ``paper`` (Sionna's
Monte-Carlo estimator at ``samples_per_tx``) and ``converged`` (every path evaluated at
each cell). Neither is Sionna RT, and our scene is not the XML Sionna reads: the importer
rebuilds it (:mod:`sparsepilot.scene.importer`: duplicate parts dropped, a ground added
where the XML has none, vegetation dropped, heights from the local ground). This study
measures what both differences together do to the maps the paper's UAVs are served,
against Sionna RT 2.x on the unmodified shared XML
(:mod:`~sparsepilot.propagation.original_scene`, traced in our frame).

Per city of ``twin_parity.cities`` (each imported from its original XML),
``positions_per_city`` UAV positions are drawn (:func:`draw_positions`: uniform over the
region and ``z_range_m``, seeded by ``seed`` and the city's name, none inside or less than
``roof_clearance_m`` above a footprint). At each, on the scene's grid (``grid_for``) with
the environment's UAV transmitter (``uav_transmitter``: ``radio.antenna_pattern``, the
paper's TR 38.901 element looking down, so that the parity is that of the maps the
environment serves, pattern included; both engines take the same element):

- paper mode, at each of ``paper_samples``: our map (estimator seed 0) against Sionna's
  ``paper_seeds`` maps (seeds 0, 1, ...) at the same samples: its reach and coverage
  against the mean of one Sionna map's, with Sionna's seed spread (their std);
- converged mode: our map against the mean of Sionna's ``reference_seeds`` maps at
  ``reference_samples`` (the reference), whose reach and coverage it is compared with;

each with its cell decisions and dB errors against the mean map, and the reference's own
self-agreement and errors (a seed's map against the mean of the others):
:mod:`sparsepilot.propagation.parity` defines every metric. Every map, Sionna's and ours,
goes through the content-addressed UAV-map memo (``artifacts/uav-maps/<city>/``,
:class:`~sparsepilot.propagation.cache.RadioMapCache`: keyed by the scene's hash, the
solver, the transmitter, the grid and the seed), so that a rerun reads them; it is no
stage output and is never committed.

Each (city, position) is one task of the executor: it reads the memo, computes what is
missing and returns its rows and the maps it computed; the driver alone writes (the maps
into the memo as tasks finish, then the artifact). The study writes ``eval/twin-parity/``:
``positions.parquet`` (a row per city, position and compared map: :data:`ROW_KEYS`, then
:data:`~sparsepilot.propagation.parity.PARITY_COLUMNS`), ``summary.csv`` (per city and
map: the median and worst position of each metric, and the shares within Sionna's seed
spread and within the coverage target), ``table.md`` and a manifest (the scenes' and the
original XMLs' hashes, the parameters, the seconds a map took per city, engine and samples).
"""

from __future__ import annotations

import dataclasses
import time
import zlib
from collections import defaultdict
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import shapely

from ..artifacts import ArtifactLayout, atomic_directory, write_manifest
from ..config import Params, RadioParams, TwinParityParams
from ..errors import ConfigError, SceneError
from ..evaluation.tables import markdown
from ..executor import Executor
from ..propagation.cache import EncodedMap, RadioMapCache, map_key
from ..propagation.embree_engine import EmbreeSolver
from ..propagation.factory import grid_for, scene_grid, uav_transmitter
from ..propagation.geometry import SceneGeometry, geometry_from_scene
from ..propagation.grid import RadioGrid
from ..propagation.original_scene import (
    OriginalScene,
    ShiftedSionnaScenes,
    original_geometry,
    original_scene,
    original_solver,
)
from ..propagation.parity import PARITY_COLUMNS, map_parity, samples_label
from ..propagation.radiomap import RadioMap
from ..propagation.sionna_engine import check_sionna
from ..propagation.solver import RadioSolver
from ..propagation.transmitter import Transmitter
from ..scene.export import SceneArtifact, read_scene
from .result import StudyRequest, StudyResult, params_read

__all__ = [
    "ParityInputs",
    "PositionResult",
    "PositionTask",
    "ROW_KEYS",
    "SECTIONS",
    "draw_positions",
    "originals_of",
    "run",
    "run_position",
    "summarise",
]

#: The sections the study reads, recorded in its manifest.
SECTIONS = ("radio", "coverage", "twin_parity")
#: The per-position table's leading columns, before the metrics.
ROW_KEYS = (
    "city",
    "surfaces",
    "position",
    "x_m",
    "y_m",
    "z_m",
    "map",
    "mode",
    "samples",
    "seeds",
    "coverage_target_pp",
    "reach_target_pp",
    "agreement_margin_pp",
)
# Candidates drawn at a time: fixed, so that the first k of n positions are the k drawn alone.
_BATCH = 64
_MAX_DRAWS = 100_000


def draw_positions(
    scene: SceneArtifact, params: TwinParityParams, city: str | None = None
) -> np.ndarray:  # [n, 3] [m]
    """``params.positions_per_city`` UAV positions over the scene's region, local frame.

    Uniform in x, y over the region and in z over ``z_range_m``, from a generator seeded by
    ``params.seed`` and the city's name (another city's list or order changes nothing);
    a candidate inside a footprint is kept only if it is at least ``roof_clearance_m``
    above the part's top, so no position is inside or under a building.

    Raises
    ------
    SceneError
        If too few candidates clear the buildings (a region almost all building).
    """
    name = city or scene.name
    rng = np.random.default_rng([params.seed, zlib.crc32(name.encode("utf-8"))])
    h = scene.half_size_m
    (z0, z1), n = params.z_range_m, params.positions_per_city
    parts = scene.footprints.parts
    polygons = np.asarray(parts["footprint"].to_numpy(), dtype=object)
    tops = parts["height_m"].to_numpy(float)  # [n_parts] [m] a part's top above ground
    tree = shapely.STRtree(polygons)
    kept: list[np.ndarray] = []
    drawn = 0
    while sum(len(k) for k in kept) < n:
        if drawn >= _MAX_DRAWS:
            raise SceneError(
                f"scene {name!r}: only {sum(len(k) for k in kept)} of {drawn} UAV positions "
                f"drawn clear the buildings; lower twin_parity.positions_per_city or raise "
                f"twin_parity.z_range_m."
            )
        batch = rng.uniform([-h, -h, z0], [h, h, z1], size=(_BATCH, 3))
        drawn += _BATCH
        point, part = tree.query(shapely.points(batch[:, :2]), predicate="intersects")
        clear = np.ones(_BATCH, bool)
        clear[point[batch[point, 2] < tops[part] + params.roof_clearance_m]] = False
        kept.append(batch[clear])
    return np.concatenate(kept)[:n]


@dataclass(frozen=True)
class PositionTask:
    """One task: a city's position ``index`` at ``position`` [m], local frame."""

    city: str
    index: int
    position: tuple[float, float, float]

    @property
    def name(self) -> str:
        x, y, z = self.position
        return f"twin-parity {self.city} {self.index} ({x:.0f}, {y:.0f}, {z:.0f})"


@dataclass(frozen=True)
class ParityInputs:
    """What every task reads, sent once per worker: values, and the memo's folders."""

    params: Params
    scenes: dict[str, SceneArtifact]
    originals: dict[str, OriginalScene]
    memo: dict[str, str]  # city -> UAV-map memo folder (read only in a task)


@dataclass(frozen=True)
class PositionResult:
    """What one task returns to the driver, which alone writes."""

    rows: tuple[dict[str, Any], ...]  # one per compared map: ROW_KEYS, then PARITY_COLUMNS
    entries: tuple[EncodedMap, ...]  # the maps this task computed, for the memo
    maps: dict[str, int]  # maps read from the memo and computed
    seconds: dict[str, list[float]]  # [s] per computed map, by city, engine and samples
    elapsed: float  # [s] the task's


@dataclass
class _CityState:
    """A worker's geometries of a city and its loaded Sionna scene: built once per worker."""

    ours: SceneGeometry
    original: SceneGeometry
    scenes: ShiftedSionnaScenes


_WORKER: dict[str, _CityState] = {}


def _state(city: str, inputs: ParityInputs) -> _CityState:
    scene, original = inputs.scenes[city], inputs.originals[city]
    key = f"{scene.content_hash}/{original.content_hash}"
    if key not in _WORKER:
        if len(_WORKER) >= 4:  # bounded: a worker serves one study's few cities
            _WORKER.clear()
        ours = geometry_from_scene(scene)
        _WORKER[key] = _CityState(
            ours, original_geometry(ours, original), ShiftedSionnaScenes(original.shift_m)
        )
    return _WORKER[key]


class _Maps:
    """A task's maps: read from the memo (never written here), else computed, kept in the
    stored precision (float32 gains, as :class:`RadioMapCache` stores them) so that a run
    that computes a map and one that reads it go on identically, and returned to the
    driver for the memo."""

    def __init__(self, memo: str, grid: RadioGrid, tx: Transmitter) -> None:
        self.cache, self.grid, self.tx = RadioMapCache(memo), grid, tx
        self.entries: list[EncodedMap] = []
        self.counts: dict[str, int] = {"read": 0, "computed": 0}
        self.seconds: dict[str, list[float]] = defaultdict(list)
        self._seen: dict[str, RadioMap] = {}  # key -> a map this task read or computed

    def get(self, solver: RadioSolver, geometry: SceneGeometry, seed: int, kind: str) -> RadioMap:
        """The map of the task's transmitter by ``solver`` at ``seed``; ``kind`` names it
        for the timings."""
        key = map_key(geometry.content_hash, solver, self.tx, self.grid, seed, geometry.materials)
        if key in self._seen:  # asked for again (a paper sample count that is the reference's)
            return self._seen[key]
        found = self.cache.find(solver, geometry, self.tx, self.grid, seed)
        if found is not None:
            self.counts["read"] += 1
            self._seen[key] = found
            return found
        start = time.perf_counter()
        computed = solver(geometry, self.tx, self.grid, seed)
        self.seconds[kind].append(time.perf_counter() - start)
        self.entries.append(EncodedMap.of(key, computed))
        self.counts["computed"] += 1
        gain = computed.path_gain.astype(np.float32)  # [n_y, n_x] as stored
        self._seen[key] = RadioMap(
            self.grid, self.tx, gain, computed.indoor, computed.rss_clip_dbm, computed.metadata
        )
        return self._seen[key]


def _radio(params: Params, samples: int) -> RadioParams:
    return dataclasses.replace(params.radio, samples_per_tx=int(samples))


def run_position(task: PositionTask, inputs: ParityInputs) -> PositionResult:
    """One position's maps and their parity rows, a task of the executor: pure (it reads
    the memo, writes nothing)."""
    start = time.perf_counter()
    params, tp = inputs.params, inputs.params.twin_parity
    state = _state(task.city, inputs)
    grid = grid_for(inputs.scenes[task.city].half_size_m, params.radio)
    tx = uav_transmitter(task.position, params.radio)
    maps = _Maps(inputs.memo[task.city], grid, tx)
    threshold = params.coverage.threshold_dbm
    x, y, z = task.position
    surfaces = inputs.scenes[task.city].manifest["summary"].get("surfaces", "extruded")
    head = {"city": task.city, "surfaces": surfaces, "position": task.index}
    head |= {"x_m": x, "y_m": y, "z_m": z}
    rows = []
    for samples in tp.paper_samples:
        label = samples_label(samples)
        ours = maps.get(
            EmbreeSolver(_radio(params, samples), "paper"),
            state.ours,
            0,
            f"{task.city} ours {label}",
        )
        sionna = original_solver(params.radio, samples, state.scenes)
        references = [
            maps.get(sionna, state.original, k, f"{task.city} sionna {label}")
            for k in range(tp.paper_seeds)
        ]
        parity = map_parity(ours, references, threshold, against="seeds")
        rows.append(
            {
                **head,
                "map": f"paper {label}",
                "mode": "paper",
                "samples": int(samples),
                "seeds": tp.paper_seeds,
                "coverage_target_pp": tp.coverage_target_pp,
                "reach_target_pp": tp.reach_target_pp,
                "agreement_margin_pp": float("nan"),
                **dataclasses.asdict(parity),
            }
        )
    ours = maps.get(
        EmbreeSolver(params.radio, "converged"), state.ours, 0, f"{task.city} ours converged"
    )
    label = samples_label(tp.reference_samples)
    sionna = original_solver(params.radio, tp.reference_samples, state.scenes)
    references = [
        maps.get(sionna, state.original, k, f"{task.city} sionna {label}")
        for k in range(tp.reference_seeds)
    ]
    parity = map_parity(ours, references, threshold, against="mean")
    rows.append(
        {
            **head,
            "map": "converged",
            "mode": "converged",
            "samples": int(tp.reference_samples),
            "seeds": tp.reference_seeds,
            "coverage_target_pp": tp.coverage_target_pp,
            "reach_target_pp": float("nan"),
            "agreement_margin_pp": tp.agreement_margin_pp,
            **dataclasses.asdict(parity),
        }
    )
    return PositionResult(
        tuple(rows),
        tuple(maps.entries),
        dict(maps.counts),
        dict(maps.seconds),
        time.perf_counter() - start,
    )


def _worst(values: pd.Series, largest_magnitude: bool = True) -> float:
    """The value of largest magnitude (its sign kept), or the smallest."""
    v = values.to_numpy(float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan")
    return float(v[np.argmax(np.abs(v))]) if largest_magnitude else float(v.min())


def _share(ok: pd.Series, target: pd.Series) -> float:
    """The share of ``ok`` over the rows with a ``target``; NaN where none has one."""
    has = target.notna()
    return float(ok[has].mean()) if has.any() else float("nan")


def summarise(frame: pd.DataFrame) -> pd.DataFrame:
    """Per city and compared map (in the table's order): the median and worst position of
    each metric, and how many positions lie within the reference's spread and the targets.

    Columns: ``city``, ``surfaces`` (what our engine traced), ``map``, ``positions``;
    ``reach_diff_pp`` and ``coverage_diff_pp`` [pp], median and worst (largest magnitude,
    sign kept); ``within_std``: the share of positions whose reach and coverage both
    differ by at most one of Sionna's seed spread (std across its seeds);
    ``within_target``: whose coverage differs by at most ``coverage_target_pp``;
    ``within_reach_target``: whose reach differs by at most ``reach_target_pp`` (paper
    maps; NaN for converged ones); ``agreement_within_target``: whose agreement is at
    least Sionna's self-agreement minus ``agreement_margin_pp`` (converged maps; NaN for
    paper ones); ``agreement`` median and worst (lowest), ``ref_agreement`` median;
    ``median_abs_db`` and ``p90_abs_db`` [dB] median and worst (largest);
    ``ref_reach_std_pp``, ``ref_coverage_std_pp``: Sionna's seed spread [pp], median.
    """
    rows = []
    for (city, name), group in frame.groupby(["city", "map"], sort=False):
        reach_ok = group["reach_diff_pp"].abs() <= 100 * group["ref_reach_std"]
        cover_ok = group["coverage_diff_pp"].abs() <= 100 * group["ref_coverage_std"]
        target = group["coverage_diff_pp"].abs() <= group["coverage_target_pp"]
        # NaN targets (a paper map has no agreement target, a converged one no reach
        # target) give NaN shares.
        reach_target = group["reach_diff_pp"].abs() <= group["reach_target_pp"]
        agreeing = group["agreement"] >= group["ref_agreement"] - group["agreement_margin_pp"] / 100
        rows.append(
            {
                "city": city,
                "surfaces": str(group["surfaces"].iloc[0]),
                "map": name,
                "positions": len(group),
                "reach_diff_pp_median": float(group["reach_diff_pp"].median()),
                "reach_diff_pp_worst": _worst(group["reach_diff_pp"]),
                "coverage_diff_pp_median": float(group["coverage_diff_pp"].median()),
                "coverage_diff_pp_worst": _worst(group["coverage_diff_pp"]),
                "within_std": float((reach_ok & cover_ok).mean()),
                "within_target": float(target.mean()),
                "within_reach_target": _share(reach_target, group["reach_target_pp"]),
                "agreement_within_target": _share(agreeing, group["agreement_margin_pp"]),
                "agreement_median": float(group["agreement"].median()),
                "agreement_worst": _worst(group["agreement"], largest_magnitude=False),
                "ref_agreement_median": float(group["ref_agreement"].median()),
                "median_abs_db_median": float(group["median_abs_db"].median()),
                "median_abs_db_worst": _worst(group["median_abs_db"]),
                "p90_abs_db_median": float(group["p90_abs_db"].median()),
                "p90_abs_db_worst": _worst(group["p90_abs_db"]),
                "ref_reach_std_pp_median": float(100 * group["ref_reach_std"].median()),
                "ref_coverage_std_pp_median": float(100 * group["ref_coverage_std"].median()),
            }
        )
    return pd.DataFrame(rows)


def _percent(share: float) -> str:
    return "-" if not np.isfinite(share) else f"{100 * share:.0f}"


def _table(summary: pd.DataFrame) -> pd.DataFrame:
    """The summary as the Markdown table shows it."""

    def pair(a: float, b: float, digits: int = 1) -> str:
        return f"{a:+.{digits}f} / {b:+.{digits}f}"

    def plain(a: float, b: float, digits: int = 2) -> str:
        return f"{a:.{digits}f} / {b:.{digits}f}"

    return pd.DataFrame(
        {
            "city": summary["city"],
            "our surfaces": summary["surfaces"],
            "map": summary["map"],
            "positions": summary["positions"],
            "reach Δ [pp] median / worst": [
                pair(a, b)
                for a, b in zip(summary.reach_diff_pp_median, summary.reach_diff_pp_worst)
            ],
            "coverage Δ [pp] median / worst": [
                pair(a, b)
                for a, b in zip(summary.coverage_diff_pp_median, summary.coverage_diff_pp_worst)
            ],
            "within Sionna's ±1 std [%]": [f"{100 * v:.0f}" for v in summary.within_std],
            "reach within target [%]": [_percent(v) for v in summary.within_reach_target],
            "coverage within target [%]": [f"{100 * v:.0f}" for v in summary.within_target],
            "agreement within target [%]": [_percent(v) for v in summary.agreement_within_target],
            "agreement [%] median / worst": [
                plain(100 * a, 100 * b, 1)
                for a, b in zip(summary.agreement_median, summary.agreement_worst)
            ],
            "Sionna self-agreement [%]": [f"{100 * v:.1f}" for v in summary.ref_agreement_median],
            "cells' median error [dB] median / worst": [
                plain(a, b)
                for a, b in zip(summary.median_abs_db_median, summary.median_abs_db_worst)
            ],
            "cells' p90 error [dB] median / worst": [
                plain(a, b) for a, b in zip(summary.p90_abs_db_median, summary.p90_abs_db_worst)
            ],
            "Sionna seed std of reach [pp]": [f"{v:.2f}" for v in summary.ref_reach_std_pp_median],
        }
    )


def originals_of(
    layout: ArtifactLayout,
    cities: list[str],
    radio: RadioParams,
    named_by: str = "twin_parity.cities",
) -> tuple[dict[str, SceneArtifact], dict[str, OriginalScene]]:
    """The cities' scenes (each with a grid at ``radio``'s cells) and the original XMLs
    they were imported from, verified; ``named_by`` is where the cities come from, for the
    errors.

    Raises
    ------
    ArtifactError
        If a scene is missing, or its original XML is missing or has changed.
    ConfigError
        If a city's scene was not imported from an original Sionna scene.
    RadioMapError
        If a scene's region is no whole number of cells.
    """
    scenes, originals = {}, {}
    for city in cities:
        scene = read_scene(layout.require_scene(city))
        scene_grid(scene, radio)  # a region that is no whole number of cells fails here
        source = scene.manifest["inputs"].get("source", {})
        original = original_scene(source)
        if original is None:
            raise ConfigError(
                f"{named_by} names {city!r}, which has no original Sionna scene: its scene "
                f"in {str(scene.directory)!r} was made from {source.get('kind', 'an unknown')!r} "
                f"input, not imported from a scene XML. Import it ('sparsepilot scenes fetch "
                f"--city {city} --source scene --scene-dir ../shared/scenes', then "
                f"'sparsepilot scenes build --city {city}'), or leave {city!r} out of "
                f"{named_by}."
            )
        original.verify()
        scenes[city], originals[city] = scene, original
    return scenes, originals


def run(
    params: Params, layout: ArtifactLayout, executor: Executor, request: StudyRequest
) -> StudyResult:
    """Run the study in ``request.cities`` (default ``twin_parity.cities``); write
    ``eval/twin-parity/``.

    Raises
    ------
    ConfigError
        If a city's scene was not imported from an original Sionna scene.
    ArtifactError
        If a city's scene is missing, or its original XML is missing or has changed.
    RadioMapError
        If Sionna RT cannot run here (the error says how to install it).
    """
    tp = params.twin_parity
    cities = list(request.cities or tp.cities)
    named_by = "--city" if request.cities else "twin_parity.cities"
    scenes, originals = originals_of(layout, cities, params.radio, named_by)
    version = check_sionna()
    tasks = [
        PositionTask(city, i, (float(x), float(y), float(z)))
        for city in cities
        for i, (x, y, z) in enumerate(draw_positions(scenes[city], tp, city))
    ]
    memo = {c: str(layout.uav_maps(c).resolve()) for c in cities}
    caches = {c: RadioMapCache(memo[c]) for c in cities}
    inputs = ParityInputs(params, scenes, originals, memo)
    results: dict[int, PositionResult] = {}

    def store(index: int, result: PositionResult) -> None:
        cache = caches[tasks[index].city]
        for entry in result.entries:
            cache.store(entry)
        results[index] = dataclasses.replace(result, entries=())  # the maps are stored

    start = time.perf_counter()
    executor.map(
        run_position,
        tasks,
        names=[t.name for t in tasks],
        shared=inputs,
        progress=lambda done: request.progress(done, len(tasks)),
        on_result=store,
    )
    ordered = [results[i] for i in range(len(tasks))]
    frame = pd.DataFrame(
        [row for r in ordered for row in r.rows], columns=[*ROW_KEYS, *PARITY_COLUMNS]
    )
    summary = summarise(frame)
    table = _table(summary)
    caption = _caption(params, version)
    seconds: dict[str, list[float]] = defaultdict(list)
    for r in ordered:
        for kind, values in r.seconds.items():
            seconds[kind] += values
    out = layout.eval("twin-parity")
    with atomic_directory(out) as tmp:
        frame.to_parquet(tmp / "positions.parquet", index=False)
        summary.to_csv(tmp / "summary.csv", index=False)
        (tmp / "table.md").write_text(markdown(table, caption), encoding="utf-8")
        write_manifest(
            tmp,
            stage="twin-parity",
            inputs={
                "cities": cities,
                "scenes": {c: s.content_hash for c, s in scenes.items()},
                "originals": {
                    c: {"xml": o.xml, "shift_m": list(o.shift_m), "hash": o.content_hash}
                    for c, o in originals.items()
                },
                "sionna_rt": version,
            },
            params=params_read(params, SECTIONS),
            summary={
                "positions": len(tasks),
                "rows": len(frame),
                "seconds": round(time.perf_counter() - start, 1),
                "executor": executor.describe(),
                "maps": {k: sum(r.maps.get(k, 0) for r in ordered) for k in ("read", "computed")},
                "seconds_per_map": {
                    k: round(float(np.mean(v)), 3) for k, v in sorted(seconds.items())
                },
                "maps_computed": {k: len(v) for k, v in sorted(seconds.items())},
                "task_seconds": [round(r.elapsed, 1) for r in ordered],
            },
        )
    return StudyResult("twin-parity", out, ((caption, table),))


def _caption(params: Params, version: str) -> str:
    """The table's caption: what was compared with what."""
    tp, radio = params.twin_parity, params.radio
    paper = ", ".join(samples_label(n) for n in tp.paper_samples)
    return (
        f"Twin parity: our maps against Sionna RT {version} on the original scene XML, "
        f"{tp.positions_per_city} UAV positions per city (z {tp.z_range_m[0]:g}-"
        f"{tp.z_range_m[1]:g} m, seed {tp.seed}), {radio.antenna_pattern} antenna, "
        f"threshold {params.coverage.threshold_dbm:g} dBm; shares of outdoor cells. Paper "
        f"mode at {paper} samples: one map of ours against {tp.paper_seeds} of Sionna's "
        f"(Δ: ours - the mean of one Sionna map's; within: both Δ within one std of "
        f"Sionna's across seeds; reach target ±{tp.reach_target_pp:g} pp). Converged: ours "
        f"against the mean of {tp.reference_seeds} Sionna maps at "
        f"{samples_label(tp.reference_samples)} (Δ: ours - that mean map's; coverage target "
        f"±{tp.coverage_target_pp:g} pp; agreement target: Sionna's self-agreement minus "
        f"{tp.agreement_margin_pp:g} pp). Agreement: cells with the mean map's "
        f"coverage decision; errors: |dB| over the cells both reach; Sionna's "
        f"self-agreement: one seed's map against the mean of the others'. Worst: the "
        f"position farthest from zero "
        f"(lowest agreement, largest |dB|)."
    )
