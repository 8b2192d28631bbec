"""The executors against serial, in the same run.

The serial baseline traces rays on one thread (``SPARSEPILOT_RAY_THREADS=1``), as each
worker does; a serial run with the default tracing threads (every CPU) is shown beside it,
since that is what ``--jobs 1`` gives on this machine.

- ``eval --study cross-city`` on two cities, serial and on 2 local worker processes
  (target: at least 1.7x faster), each from a cold UAV-map memo;
- Ray's overhead per task: the same study on a one-CPU local Ray cluster against serial,
  (Ray - serial) / tasks, against the median task (target: at most 5 %);
- a subset of Raleigh's UAV lattice (paper maps), serial and on 2 processes (target: at
  least 1.7x), extrapolated to the whole lattice.

    python benchmarks/bench_executor.py [--artifacts artifacts] [--cities raleigh boston]
        [--episodes 4] [--lattice-points 96]

It needs the cities' scenes and BS maps and the trained models of sac.seeds in
``--artifacts``; the evaluated methods are the cross-city study's with a model there.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.config import load_params
from sparsepilot.evaluation.stage import evaluate_study
from sparsepilot.evaluation.studies import studies_from_params
from sparsepilot.executor import ProcessExecutor, RayExecutor, SerialExecutor
from sparsepilot.methods import METHODS
from sparsepilot.propagation.factory import uav_provider
from sparsepilot.propagation.lattice import build_uav_lattice, lattice_points
from sparsepilot.studies.executors import makespan


@contextlib.contextmanager
def _ray_threads(value: str | None):
    """Tracing threads of this process: ``value`` (None: the default, every CPU)."""
    old = os.environ.pop("SPARSEPILOT_RAY_THREADS", None)
    if value is not None:
        os.environ["SPARSEPILOT_RAY_THREADS"] = value
    try:
        yield
    finally:
        os.environ.pop("SPARSEPILOT_RAY_THREADS", None)
        if old is not None:
            os.environ["SPARSEPILOT_RAY_THREADS"] = old


def _copy(artifacts: Path, cities: list[str], root: Path) -> Path:
    """Scenes, BS maps and models, with an empty UAV-map memo (every run starts cold)."""
    src, dst = ArtifactLayout(artifacts), ArtifactLayout(root)
    for city in cities:
        shutil.copytree(src.scene(city), dst.scene(city))
        shutil.copytree(src.radiomaps(city), dst.radiomaps(city))
    shutil.copytree(artifacts / "models", root / "models")
    return root


def _eval(executor, args, params, methods, scratch: Path, name: str):
    root = _copy(args.artifacts, args.cities, scratch / name)
    study = studies_from_params(params)["cross-city"]
    stamps: list[float] = []
    start = time.perf_counter()
    result = evaluate_study(
        study,
        params,
        root,
        cities=args.cities,
        methods=methods,
        episodes=args.episodes,
        executor=executor,
        logs=False,
        progress=lambda done, total: stamps.append(time.perf_counter()),
    )
    seconds = time.perf_counter() - start
    return seconds, result, np.diff([start, *stamps])


def _lattice(executor, args, params, scratch: Path, name: str) -> tuple[float, int, int]:
    """Seconds for the first ``--lattice-points`` lattice points of Raleigh, cold."""
    from sparsepilot.propagation.factory import grid_for
    from sparsepilot.propagation.geometry import geometry_from_scene
    from sparsepilot.scene.export import read_scene

    layout = ArtifactLayout(args.artifacts)
    scene = read_scene(layout.scene("raleigh"))
    geometry = geometry_from_scene(scene)
    provider = uav_provider(
        geometry, grid_for(scene.half_size_m, params.radio), params.radio, "paper", None
    )
    z = params.episode.uav_z_range_m
    points = lattice_points(provider, z)
    # A subset spread over the lattice (every k-th point: every region and height).
    subset = points[:: max(1, len(points) // args.lattice_points)][: args.lattice_points]
    start = time.perf_counter()
    summary = build_uav_lattice(
        layout.scene("raleigh"),
        scratch / name,
        params.radio,
        z,
        "paper",
        executor=executor,
        only=subset,
    )
    seconds = time.perf_counter() - start
    assert summary["computed"] == len(subset)
    return seconds, len(points), len(subset)


def _default_threads() -> int:
    from sparsepilot.propagation.geometry import ray_threads

    with _ray_threads(None):
        return ray_threads()


def _projection(
    params,
    layout: ArtifactLayout,
    per_episode: float,
    per_map: float | None,
    nodes=(1, 4, 16),
    workers_per_node: int = 2,
) -> None:
    """The full profile's wall time on ``nodes`` nodes of this machine's size, from the
    measured tasks: training (the models' manifests), every study but fidelity (tasks x
    episodes x the measured time per episode) and the UAV lattices of every city."""
    import json

    full = load_params(profile="full")
    trainings = []
    for method in ("sparsepilot", "sparsepilot-random", "raw-sac"):
        for seed in full.sac.seeds:
            path = layout.model(method, seed) / "manifest.json"
            if path.is_file():
                trainings.append(json.loads(path.read_text())["summary"]["seconds"])
    train_task = float(np.median(trainings)) if trainings else float("nan")
    stages = {"train": [train_task] * 3 * len(full.sac.seeds)}
    for name, study in studies_from_params(full).items():
        if study.derived_from is not None or name == "fidelity":
            continue
        cities = study.cities or full.eval.cities
        n = sum(len(full.sac.seeds) if METHODS[m].learned else 1 for m in study.methods)
        stages[f"eval {name}"] = [per_episode * full.eval.episodes] * (
            n * len(cities) * len(study.variants)
        )
    if per_map is not None:
        stages["UAV lattices (7 cities)"] = [per_map * 32] * (7 * 15_313 // 32)
    print(
        f"projection, full profile without the fidelity study: median training task "
        f"{train_task / 60:.1f} min ({len(trainings)} manifests), "
        f"{per_episode:.2f} s per episode, "
        + (f"{per_map:.3f} s per lattice map" if per_map else "no lattice")
    )
    print(f"{'stage':26} {'tasks':>6} " + " ".join(f"{f'{k} node(s)':>12}" for k in nodes))
    totals = dict.fromkeys(nodes, 0.0)
    for stage, tasks in stages.items():
        spans = {k: makespan(tasks, k * workers_per_node) for k in nodes}
        for k in nodes:
            totals[k] += spans[k]
        print(
            f"{stage:26} {len(tasks):>6} " + " ".join(f"{spans[k] / 3600:>10.2f} h" for k in nodes)
        )
    print(f"{'total':26} {'':>6} " + " ".join(f"{totals[k] / 3600:>10.2f} h" for k in nodes))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--artifacts", type=Path, default=Path("artifacts"))
    parser.add_argument("--cities", nargs="+", default=["raleigh", "boston"])
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--lattice-points", type=int, default=96)
    parser.add_argument("--skip", nargs="*", default=[], choices=["eval", "ray", "lattice"])
    args = parser.parse_args()
    params = load_params()
    layout = ArtifactLayout(args.artifacts)
    study = studies_from_params(params)["cross-city"]
    methods = [
        m
        for m in study.methods
        if not METHODS[m].learned
        or all(
            (layout.model(METHODS[m].model, s) / "model.zip").is_file() for s in params.sac.seeds
        )
    ]
    print(
        f"methods: {', '.join(methods)}; seeds {list(params.sac.seeds)}; cities "
        f"{', '.join(args.cities)}; {args.episodes} episodes per task"
    )
    scratch = Path(tempfile.mkdtemp(prefix="bench-executor-"))
    per_episode, per_map = None, None
    try:
        if "eval" not in args.skip:
            with _ray_threads("1"):
                serial, reference, per_task = _eval(
                    SerialExecutor(), args, params, methods, scratch, "serial"
                )
            with _ray_threads(None):
                threaded, _, _ = _eval(
                    SerialExecutor(), args, params, methods, scratch, "serial-threads"
                )
            pool, result, _ = _eval(ProcessExecutor(2), args, params, methods, scratch, "processes")
            same = result.episodes.equals(reference.episodes)
            per_episode = serial / len(reference.episodes)
            print(
                f"eval cross-city, {len(per_task)} tasks: serial {serial:.1f} s (with "
                f"{_default_threads()} tracing threads {threaded:.1f} s), 2 processes "
                f"{pool:.1f} s: {serial / pool:.2f}x (target >= 1.7x; {threaded / pool:.2f}x "
                f"the threaded serial run); same episodes: {same}",
                flush=True,
            )
        if "ray" not in args.skip:
            with _ray_threads("1"):
                serial, reference, per_task = _eval(
                    SerialExecutor(), args, params, methods, scratch, "serial-ray"
                )
            import ray

            ray.init(
                num_cpus=1, include_dashboard=False, log_to_driver=False, configure_logging=False
            )
            ray_s, result, _ = _eval(RayExecutor(), args, params, methods, scratch, "ray")
            ray.shutdown()
            overhead = (ray_s - serial) / len(per_task)
            median = float(np.median(per_task))
            print(
                f"Ray, one CPU, {len(per_task)} tasks: serial {serial:.1f} s, Ray "
                f"{ray_s:.1f} s; overhead {overhead:.3f} s per task = "
                f"{100 * overhead / median:.1f} % of the median task ({median:.2f} s; "
                f"target <= 5 %); same episodes: {result.episodes.equals(reference.episodes)}"
            )
        if "lattice" not in args.skip:
            with _ray_threads("1"):
                serial, total, n = _lattice(SerialExecutor(), args, params, scratch, "l-serial")
            with _ray_threads(None):
                threaded, _, _ = _lattice(SerialExecutor(), args, params, scratch, "l-threads")
            per_map = serial / n
            pool, _, _ = _lattice(ProcessExecutor(2), args, params, scratch, "l-pool")
            print(
                f"Raleigh UAV lattice, {n} of {total} paper maps: serial {serial:.1f} s "
                f"({serial / n:.3f} s/map; with {_default_threads()} tracing threads "
                f"{threaded:.1f} s), 2 processes {pool:.1f} s: {serial / pool:.2f}x "
                f"(target >= 1.7x; {threaded / pool:.2f}x the threaded run); whole "
                f"lattice extrapolated: serial {serial / n * total / 60:.1f} min, threaded "
                f"{threaded / n * total / 60:.1f} min, 2 processes "
                f"{pool / n * total / 60:.1f} min",
                flush=True,
            )
        if per_episode is not None:
            _projection(params, layout, per_episode, per_map)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
