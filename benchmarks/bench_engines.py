"""Our Embree engine against Sionna RT, both fidelities, same run (issue 4 targets).

For the shared Raleigh and Boston scenes and UAVs at 60, 120 and 200 m:

- paper fidelity at 100k samples: time per map, ours and Sionna's (target: ours at most
  Sionna's), with cells reached and coverage share;
- converged fidelity against a Sionna reference of 10 seeds x 10M samples: ours, and a
  Sionna 10M map of another seed (target: ours closer to the reference than Sionna at
  10M, in less time).

    python benchmarks/bench_engines.py [--shared ../shared] [--seeds 10] [--samples 1e7]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from sparsepilot.cities import load_registry
from sparsepilot.config import load_params
from sparsepilot.propagation.compare import compare_engines
from sparsepilot.scene.stage import ArtifactLayout, import_scene

HEIGHTS = (60.0, 120.0, 200.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=Path,
                        default=Path(__file__).resolve().parents[2] / "shared")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--samples", type=float, default=1e7)
    args = parser.parse_args()
    params = load_params()
    layout = ArtifactLayout(Path(tempfile.mkdtemp()))
    registry = load_registry()
    print(f"{'scene':8} {'z [m]':>5} {'run':34} {'s/map':>7} {'med|d|':>7} {'p90|d|':>7} "
          f"{'agree':>6} {'reached':>8} {'cover':>6}")
    for city in ("raleigh", "boston"):
        place = registry[city]
        import_scene(place, params.scene, layout,
                     args.shared / "scenes" / place.scene.folder / place.scene.xml)
        for z in HEIGHTS:
            result = compare_engines(layout.scene(city), params.radio, params.coverage,
                                     (37.0, -52.0, z), int(args.samples), args.seeds)
            for row in result.rows:
                print(f"{city:8} {z:5.0f} {row['run']:34} {row['seconds_per_map']:7.3f} "
                      f"{row['median_abs_drss_db']:7.2f} {row['p90_abs_drss_db']:7.2f} "
                      f"{row['coverage_decision_agreement']:6.1%} {row['reached_share']:8.1%} "
                      f"{row['coverage_share']:6.1%}")
    print("\nErrors are against the mean of the Sionna reference maps; the Sionna row at the "
          "reference's sample count compares one seed with the mean of the other seeds.")


if __name__ == "__main__":
    main()
