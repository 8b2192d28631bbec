"""Scene stage throughput on the shared data.

For every OSM extract in ../shared/osm/ (built at the centre of its own buildings) and
every scene in ../shared/scenes/ (imported), the wall time of the whole stage (read,
clean, extrude, write every artifact), and buildings per second. Targets: the Boston
extract under 10 s, any shared city under 30 s. Also the CLI end to end for Boston,
interpreter start and imports included.

    python benchmarks/bench_scenes.py [--shared ../shared] [--repeat 3]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

import numpy as np
import shapely

from sparsepilot.cities import custom_place, load_registry
from sparsepilot.config import load_params
from sparsepilot.scene.osm import raw_buildings_from_file
from sparsepilot.scene.stage import ArtifactLayout, build_scene, import_scene

TARGET_BOSTON_S, TARGET_ANY_S = 10.0, 30.0


def _centre_of(path: Path) -> tuple[float, float]:
    raw = raw_buildings_from_file(path)
    points = shapely.get_coordinates(
        shapely.centroid(np.array([g for g in raw.geometry if g is not None], dtype=object))
    )
    lon, lat = np.median(points, axis=0)
    return float(lat), float(lon)


def _best(fn, repeat: int) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return min(times), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--shared", type=Path, default=Path(__file__).resolve().parents[2] / "shared"
    )
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    params = load_params().scene
    registry = load_registry()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        layout = ArtifactLayout(Path(tmp))
        for path in sorted((args.shared / "osm").glob("*.osm*")):
            city = path.name.split(".")[0]
            place = custom_place(
                f"{city.replace('_', '-')}-extract",
                center=_centre_of(path),
                default_building_height_m=12.0,
            )
            seconds, (scene, _) = _best(
                partial(build_scene, place, params, layout, osm_file=path), args.repeat
            )
            rows.append(
                (
                    f"osm/{path.name}",
                    seconds,
                    scene.footprints.n_buildings,
                    TARGET_BOSTON_S if city == "boston" else TARGET_ANY_S,
                )
            )
        for name, place in registry.items():
            xml = args.shared / "scenes" / place.scene.folder / place.scene.xml
            if not xml.is_file():
                continue
            seconds, (scene, _) = _best(
                partial(import_scene, place, params, layout, xml), args.repeat
            )
            rows.append((f"scenes/{name}", seconds, scene.footprints.n_buildings, TARGET_ANY_S))

        boston = args.shared / "osm" / "boston.osm"
        cli = None
        if boston.is_file():
            lat, lon = _centre_of(boston)
            start = time.perf_counter()
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "sparsepilot.cli",
                    "scenes",
                    "build",
                    "--name",
                    "boston-downtown",
                    "--center",
                    f"{lat},{lon}",
                    "--osm-file",
                    str(boston),
                    "--artifacts",
                    tmp,
                ],
                check=True,
                capture_output=True,
            )
            cli = time.perf_counter() - start

    print(
        f"{'input':34} {'best of ' + str(args.repeat):>10} {'buildings':>10} "
        f"{'bldg/s':>8} {'target':>8}  ok"
    )
    for name, seconds, buildings, target in rows:
        print(
            f"{name:34} {seconds:9.2f}s {buildings:10d} {buildings / seconds:8.0f} "
            f"{target:7.0f}s  {'yes' if seconds < target else 'NO'}"
        )
    if cli is not None:
        print(
            f"\nCLI end to end, Boston extract (python start + imports + stage): {cli:.2f} s "
            f"(target {TARGET_BOSTON_S:.0f} s: {'yes' if cli < TARGET_BOSTON_S else 'NO'})"
        )


if __name__ == "__main__":
    main()
