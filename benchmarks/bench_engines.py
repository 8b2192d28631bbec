"""Our Embree engine against Sionna RT, both fidelities, same run.

For the shared Raleigh and Boston scenes and UAVs at 60, 120 and 200 m:

- paper fidelity at 100k samples: time per map, ours and Sionna's (target: ours at most
  0.7x Sionna's), with cells reached and coverage share;
- converged fidelity against a Sionna reference of 10 seeds x 10M samples: ours, and a
  Sionna 10M map of another seed (target: ours closer to the reference than Sionna at
  10M, in less time).

With ``--paper-only`` only the 100k paper maps are timed (no 10M references), each the
median of ``--repeats`` calls, ours and Sionna's alternating in the same run, with the
share of raw Embree throughput our engine uses: the rays it casts for one map, cast
again by a bare ``EmbreeScene.run`` in the same run, over the map's time.

Each engine is timed in blocks of back-to-back calls (the first call of a block not
counted), with a pause between blocks: a Sionna call leaves Dr.Jit's workers busy for a
few tens of ms after it returns (measured: a bare Embree cast right after one takes
twice as long, and as long as ever 50 ms later), which would land on whatever is timed
next; within a block each engine pays for its own.

    python benchmarks/bench_engines.py [--shared ../shared] [--seeds 10] [--samples 1e7]
    python benchmarks/bench_engines.py --paper-only [--repeats 7] [--threads N] [--converged]
    python benchmarks/bench_engines.py --sweep [--repeats 5]
        [--sionna-variant llvm_ad_mono_polarized | cuda_ad_mono_polarized]

``--sweep`` gives maps per second at 100k, 1M and 10M samples (Raleigh, 120 m), ours on
the CPU and Sionna RT's on Mitsuba's ``--sionna-variant`` (the CPU by default; on a GPU
machine run it again with ``cuda_ad_mono_polarized`` for Sionna on the GPU).
Sionna RT takes the GPU whenever one exists unless a variant is set before it
is imported, so every mode here sets one first.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from sparsepilot.cities import load_registry
from sparsepilot.config import load_params
from sparsepilot.propagation.compare import compare_engines
from sparsepilot.propagation.embree_engine import EmbreeSolver
from sparsepilot.propagation.factory import grid_for, uav_transmitter
from sparsepilot.propagation.geometry import geometry_from_scene, ray_threads, split_run
from sparsepilot.propagation.paper import paper_path_gain
from sparsepilot.propagation.sionna_engine import SionnaSolver, check_sionna
from sparsepilot.scene.export import read_scene
from sparsepilot.scene.stage import ArtifactLayout, import_scene

HEIGHTS = (60.0, 120.0, 200.0)
CITIES = ("raleigh", "boston")
POSITION_XY = (37.0, -52.0)
# --paper-only: calls per engine in a row, and the pause between blocks [s].
_BLOCK, _PAUSE_S = 3, 0.2


class _RecordingScene:
    """An Embree scene that keeps a copy of every batch of rays it is asked to cast."""

    def __init__(self, scene):
        self.scene, self.batches = scene, []

    def run(self, origins, directions, **kwargs):
        self.batches.append((np.array(origins), np.array(directions), kwargs))
        return self.scene.run(origins, directions, **kwargs)


def _rays_of_one_map(geometry, tx, grid, radio, seed):
    """The batches of rays our paper estimator casts for one map (one per depth)."""
    probe = dataclasses.replace(geometry)  # same scene, empty caches
    recorder = _RecordingScene(geometry.scene)
    probe.__dict__["scene"] = recorder
    threads = os.environ.get("SPARSEPILOT_RAY_THREADS")
    os.environ["SPARSEPILOT_RAY_THREADS"] = "1"  # whole batches, in order
    try:
        paper_path_gain(probe, tx, grid, radio, seed)
    finally:
        if threads is None:
            del os.environ["SPARSEPILOT_RAY_THREADS"]
        else:
            os.environ["SPARSEPILOT_RAY_THREADS"] = threads
    return recorder.batches


def _median_seconds(fn, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def paper_only(args, params, layout) -> None:
    check_sionna()
    radio = params.radio
    threads = ray_threads()
    print(
        f"paper maps at {radio.samples_per_tx:,} samples, median of "
        f"{-(-args.repeats // _BLOCK) * _BLOCK} (blocks of {_BLOCK}), ours "
        f"with {threads} tracing thread(s) (SPARSEPILOT_RAY_THREADS); 'map' is the whole "
        "solver call (with the indoor mask), 'est' the estimator alone (the solver's own "
        "'seconds'); cast: the rays our map casts; raw: the same rays by bare "
        "EmbreeScene.run calls, on one thread "
        f"(raw 1) and split over {threads} (raw {threads})"
    )
    print(
        f"{'scene':8} {'z [m]':>5} {'ours map':>9} {'sionna map':>10} {'ratio':>6} "
        f"{'ours est':>9} {'sionna est':>10} {'ratio':>6} {'cast':>9} {'raw 1':>7} "
        f"{'Mray/s':>7} {'share':>6} {f'raw {threads}':>7} {'share':>6}"
        + (f" {'converged':>9}" if args.converged else "")
    )
    for city in CITIES:
        scene = read_scene(layout.scene(city))
        geometry = geometry_from_scene(scene)
        grid = grid_for(scene.half_size_m, radio)
        ours, sionna = EmbreeSolver(radio, "paper"), SionnaSolver(radio, "paper")
        for z in HEIGHTS:
            tx = uav_transmitter((*POSITION_XY, z), radio)
            ours(geometry, tx, grid, args.seed), sionna(geometry, tx, grid, args.seed)  # warm
            calls = {"ours": [], "sionna": []}
            estimator = {"ours": [], "sionna": []}
            blocks = -(-args.repeats // _BLOCK)
            for _ in range(blocks):  # alternating blocks: both see the same load
                for name, solver in (("ours", ours), ("sionna", sionna)):
                    time.sleep(_PAUSE_S)
                    for k in range(_BLOCK + 1):
                        start = time.perf_counter()
                        radio_map = solver(geometry, tx, grid, args.seed)
                        if k:  # the first call of a block may pay for the other engine
                            calls[name].append(time.perf_counter() - start)
                            estimator[name].append(radio_map.metadata["seconds"])
            batches = _rays_of_one_map(geometry, tx, grid, radio, args.seed)
            segments = sum(len(o) for o, _, _ in batches)
            raw1 = _median_seconds(
                lambda scene=geometry.scene, batches=batches: [
                    scene.run(o, d, **kw) for o, d, kw in batches
                ],
                args.repeats,
            )
            raw_t = _median_seconds(
                lambda scene=geometry.scene, batches=batches: [
                    split_run(scene, o, d, **kw) for o, d, kw in batches
                ],
                args.repeats,
            )
            m = {k: statistics.median(v) for k, v in calls.items()}
            e = {k: statistics.median(v) for k, v in estimator.items()}
            converged = ""
            if args.converged:
                solver = ours.with_fidelity("converged")
                seconds = _median_seconds(
                    lambda s=solver, g=geometry, t=tx, c=grid: s(g, t, c), args.repeats
                )
                converged = f" {seconds:9.3f}"
            print(
                f"{city:8} {z:5.0f} {m['ours']:9.4f} {m['sionna']:10.4f} "
                f"{m['ours'] / m['sionna']:5.2f}x {e['ours']:9.4f} {e['sionna']:10.4f} "
                f"{e['ours'] / e['sionna']:5.2f}x {segments:9,d} {raw1:7.4f} "
                f"{segments / raw1 / 1e6:7.2f} {raw1 / e['ours']:6.1%} {raw_t:7.4f} "
                f"{raw_t / e['ours']:6.1%}{converged}",
                flush=True,
            )
    print(
        "\nshare: raw Embree time of the same rays over our estimator's time, i.e. our "
        "segments/s over bare Embree's (target >= 40 %); ratio: ours over Sionna's "
        "(target <= 0.7x)."
    )


def sweep(args, params, layout) -> None:
    """Maps per second at 100k, 1M and 10M samples, Raleigh, UAV at 120 m: ours on this CPU
    and Sionna RT in the Mitsuba variant chosen before it was imported (``--sionna-variant``:
    ``llvm_ad_mono_polarized``, the CPU, by default; ``cuda_ad_mono_polarized`` on a GPU).
    Each engine is timed in its own block per sample count."""
    check_sionna()
    import mitsuba as mi

    scene = read_scene(layout.scene("raleigh"))
    geometry = geometry_from_scene(scene)
    tx = uav_transmitter((*POSITION_XY, 120.0), params.radio)
    print(
        f"paper maps per second, Raleigh, UAV at 120 m, median of {args.repeats} (one "
        f"warm-up call each); ours on the CPU, Sionna RT on Mitsuba's {mi.variant()}"
    )
    print(f"{'samples':>11} {'ours':>9} {'Sionna':>9} {'time ours/Sionna':>17}")
    for samples in (100_000, 1_000_000, 10_000_000):
        radio = dataclasses.replace(params.radio, samples_per_tx=samples)
        grid = grid_for(scene.half_size_m, radio)
        rates = {}
        for name, solver in (
            ("ours", EmbreeSolver(radio, "paper")),
            ("sionna", SionnaSolver(radio, "paper")),
        ):
            solver(geometry, tx, grid, args.seed)
            rates[name] = 1.0 / _median_seconds(
                lambda s=solver, g=grid: s(geometry, tx, g, args.seed), args.repeats
            )
        print(
            f"{samples:11,d} {rates['ours']:9.2f} {rates['sionna']:9.2f} "
            f"{rates['sionna'] / rates['ours']:16.2f}x",
            flush=True,
        )


def full(args, params, layout) -> None:
    print(
        f"{'scene':8} {'z [m]':>5} {'run':34} {'s/map':>7} {'med|d|':>7} {'p90|d|':>7} "
        f"{'agree':>6} {'reached':>8} {'cover':>6}"
    )
    for city in CITIES:
        for z in HEIGHTS:
            result = compare_engines(
                layout.scene(city),
                params.radio,
                params.coverage,
                (*POSITION_XY, z),
                int(args.samples),
                args.seeds,
            )
            for row in result.rows:
                print(
                    f"{city:8} {z:5.0f} {row['run']:34} {row['seconds_per_map']:7.3f} "
                    f"{row['median_abs_drss_db']:7.2f} {row['p90_abs_drss_db']:7.2f} "
                    f"{row['coverage_decision_agreement']:6.1%} {row['reached_share']:8.1%} "
                    f"{row['coverage_share']:6.1%}"
                )
    print(
        "\nErrors are against the mean of the Sionna reference maps; the Sionna row at the "
        "reference's sample count compares one seed with the mean of the other seeds."
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--shared", type=Path, default=Path(__file__).resolve().parents[2] / "shared"
    )
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--samples", type=float, default=1e7)
    parser.add_argument(
        "--paper-only",
        action="store_true",
        help="time only the 100k paper maps, ours against Sionna's",
    )
    parser.add_argument(
        "--repeats",
        type=int,
        default=7,
        help="timings per map with --paper-only (the median is printed)",
    )
    parser.add_argument(
        "--converged",
        action="store_true",
        help="with --paper-only: also time our converged map (s/map)",
    )
    parser.add_argument(
        "--sweep",
        action="store_true",
        help="maps per second at 100k, 1M and 10M samples (Raleigh, 120 m), ours and Sionna's",
    )
    parser.add_argument(
        "--sionna-variant",
        default="llvm_ad_mono_polarized",
        help="the Mitsuba variant Sionna RT runs on, set before it is "
        "imported (cuda_ad_mono_polarized: the GPU)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--threads",
        type=int,
        default=None,
        help="our tracing threads (sets SPARSEPILOT_RAY_THREADS)",
    )
    args = parser.parse_args()
    import mitsuba as mi

    # Sionna RT takes the GPU whenever one exists unless a variant is set before its import.
    mi.set_variant(args.sionna_variant)
    if args.threads is not None:
        os.environ["SPARSEPILOT_RAY_THREADS"] = str(args.threads)
    params = load_params()
    layout = ArtifactLayout(Path(tempfile.mkdtemp()))
    registry = load_registry()
    for city in CITIES:
        place = registry[city]
        import_scene(
            place,
            params.scene,
            layout,
            args.shared / "scenes" / place.scene.folder / place.scene.xml,
        )
    if args.sweep:
        sweep(args, params, layout)
    elif args.paper_only:
        paper_only(args, params, layout)
    else:
        full(args, params, layout)


if __name__ == "__main__":
    main()
