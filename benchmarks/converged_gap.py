"""Where converged maps and Sionna RT's original scene part.

Raleigh's shared scene, three UAV positions (as ``bench_engines.py``: (37, -52) at 60, 120
and 200 m), isotropic transmitter. The reference is Sionna RT at ``--seeds`` x
``--samples`` (the mean of that many maps) on the shared scene XML, unmodified. Each
difference between that and our converged map is switched on alone:

- **geometry**: Sionna on our re-extruded scene, with the original's materials and slab
  thickness, against Sionna on the original XML;
- **thickness**: Sionna on our scene with our slabs (walls and roofs 0.2 m, ground 1 m:
  ``scene.building_thickness_m``, ``scene.ground_thickness_m``) against the same with the
  original's (every surface 0.1 m: Sionna's default for an XML that gives none);
- **materials**: Sionna on our scene with every building ITU concrete (what the importer
  did before it kept each surface's material) against the scene's own materials;
- **mechanisms and estimator**: our converged map against Sionna on the same scene, at
  ``max_depth`` 2 and 1. Converged mode evaluates every path of depth 1, and of depth 2
  all but wall-wall, ground-wall and reflection with refraction; so where the two agree
  at depth 1 and part at depth 2, the difference is those left-out paths;
- **cell means**: our converged map with 4 x 4 sub-points in a shadow edge's cells
  (``radio.converged_subsamples``; 2 x 2 by default), since Sionna's cell holds the mean
  over the cell.

For each map: the share of outdoor cells reached and covered (>= ``coverage.threshold_dbm``),
the share of outdoor cells whose coverage decision agrees with the reference's, and the
share reached by the map alone ("alone": cells the reference has no ray in) with its
median RSS (the far shadow wedges of the parity study).

With ``--wedges``, the far shadow wedges instead: on our scene with every building
concrete (where the parity study saw them) and the UAV at 60 m, the cells our converged map
reaches and a Sionna map does not, for single Sionna maps of more and more samples. Every
seed of a Sionna map shoots the same Fibonacci directions, so a mean over seeds fills no
cell that none of those directions reaches, and only more samples per map can tell a hole
of the estimator from a path that does not exist.

    python benchmarks/converged_gap.py [--shared ../shared] [--seeds 10] [--samples 1e7]
    python benchmarks/converged_gap.py --wedges [--wedge-samples 1e7 2e7 4e7]
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.cities import load_registry
from sparsepilot.config import load_params
from sparsepilot.propagation.embree_engine import EmbreeSolver
from sparsepilot.propagation.factory import grid_for, uav_transmitter
from sparsepilot.propagation.geometry import geometry_from_scene
from sparsepilot.propagation.materials import RadioMaterial
from sparsepilot.propagation.radiomap import RadioMap
from sparsepilot.propagation.sionna_engine import SionnaSolver, check_sionna
from sparsepilot.scene.export import read_scene
from sparsepilot.scene.stage import import_scene

CITY = "raleigh"
POSITIONS = ((37.0, -52.0, 60.0), (37.0, -52.0, 120.0), (37.0, -52.0, 200.0))
ORIGINAL_THICKNESS_M = 0.1  # what Sionna RT gives a material of the shared XML


def _variant_xml(
    scene_xml: Path,
    scene_params,
    name: str,
    *,
    thickness: float | None = None,
    concrete: bool = False,
) -> Path:
    """A copy of our scene XML (beside its meshes) with every slab ``thickness`` [m] and/or
    every building surface ITU concrete (``scene.building_thickness_m`` thick)."""
    text = scene_xml.read_text(encoding="utf-8")
    if thickness is not None:
        text = re.sub(r'(<float name="thickness" value=")[^"]*(")', rf"\g<1>{thickness}\g<2>", text)
    if concrete:
        ground = scene_params.ground_material.removeprefix("itu_")
        text = re.sub(
            rf'<ref id="mat-itu_(?!{ground}")[a-z_]+"', '<ref id="mat-itu_concrete"', text
        )
        if 'id="mat-itu_concrete"' not in text.split("<shape", 1)[0]:
            slab = thickness if thickness is not None else scene_params.building_thickness_m
            text = text.replace(
                "<shape",
                '<bsdf type="itu-radio-material" id="mat-itu_concrete">'
                '<string name="type" value="concrete"/><float name="thickness" '
                f'value="{slab}"/></bsdf>\n  <shape',
                1,
            )
    out = scene_xml.parent / f"scene-{name}.xml"
    out.write_text(text, encoding="utf-8")
    return out


def _variant_geometry(
    geometry, xml: Path, name: str, *, thickness: float | None = None, concrete: bool = False
):
    materials = tuple(
        RadioMaterial(
            "itu_concrete" if concrete and i > 0 else m.name,
            thickness if thickness is not None else m.thickness_m,
        )
        for i, m in enumerate(geometry.materials)
    )
    return dataclasses.replace(
        geometry,
        materials=materials,
        scene_xml=str(xml),
        content_hash=f"{geometry.content_hash}-{name}",
    )


def _figures(radio_map: RadioMap, reference: RadioMap, threshold: float) -> dict[str, float]:
    outdoor = ~reference.indoor
    covered = radio_map.rss_dbm >= threshold
    agree = covered == (reference.rss_dbm >= threshold)
    alone = radio_map.reached & ~reference.reached & outdoor
    return {
        "alone": float(alone.mean() / outdoor.mean()),
        "alone_dbm": float(np.median(radio_map.rss_dbm[alone])) if alone.any() else np.nan,
        "reached": float(radio_map.reached[outdoor].mean()),
        "covered": float(covered[outdoor].mean()),
        "agree": float(agree[outdoor].mean()),
    }


def _wedges(args, radio, geometry, grid, threshold: float) -> None:
    tx = uav_transmitter(POSITIONS[0], radio)
    ours = EmbreeSolver(radio, "converged")(geometry, tx, grid, 0)
    outdoor = ~ours.indoor
    weak = ours.reached & (ours.rss_dbm < -100.0) & outdoor
    print(
        f"Raleigh, all concrete, UAV at {POSITIONS[0]}; our converged map reaches "
        f"{weak.sum() / outdoor.sum():.1%} of outdoor cells at < -100 dBm\n"
    )
    print(
        f"{'Sionna samples':>15} {'reached':>8} {'ours alone':>11} {'its dBm':>8} "
        f"{'of ours < -100 dBm, Sionna reaches':>36}"
    )
    for samples in args.wedge_samples:
        sionna = SionnaSolver(dataclasses.replace(radio, samples_per_tx=int(samples)), "paper")
        radio_map = sionna(geometry, tx, grid, 0)
        f = _figures(ours, radio_map, threshold)
        print(
            f"{samples:15,.0f} {radio_map.reached[outdoor].mean():8.1%} "
            f"{f['alone']:11.1%} {f['alone_dbm']:8.1f} "
            f"{(radio_map.reached & weak).sum() / max(weak.sum(), 1):36.1%}",
            flush=True,
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--shared", type=Path, default=Path(__file__).resolve().parents[2] / "shared"
    )
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--samples", type=float, default=1e7)
    parser.add_argument(
        "--wedges",
        action="store_true",
        help="the far shadow wedges: ours against single Sionna maps of growing sample counts",
    )
    parser.add_argument("--wedge-samples", type=float, nargs="+", default=[1e7, 2e7, 4e7])
    args = parser.parse_args()
    check_sionna()
    params = load_params()
    radio = dataclasses.replace(params.radio, antenna_pattern="iso")
    threshold = params.coverage.threshold_dbm
    scratch = Path(tempfile.mkdtemp(prefix="converged-gap-"))
    try:
        _run(args, params, radio, ArtifactLayout(scratch), threshold)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _run(args, params, radio, layout: ArtifactLayout, threshold: float) -> None:
    place = load_registry()[CITY]
    original_xml = args.shared / "scenes" / place.scene.folder / place.scene.xml
    import_scene(place, params.scene, layout, original_xml)
    scene = read_scene(layout.scene(CITY))
    ours = geometry_from_scene(scene)
    xml = Path(ours.scene_xml)
    thin = _variant_geometry(
        ours,
        _variant_xml(xml, params.scene, "thin", thickness=ORIGINAL_THICKNESS_M),
        "thin",
        thickness=ORIGINAL_THICKNESS_M,
    )
    concrete = _variant_geometry(
        ours, _variant_xml(xml, params.scene, "concrete", concrete=True), "concrete", concrete=True
    )
    original = dataclasses.replace(
        ours, scene_xml=str(original_xml.resolve()), content_hash=f"{ours.content_hash}-original"
    )
    grid = grid_for(scene.half_size_m, radio)
    sionna = SionnaSolver(
        radio, "converged", reference_samples=int(args.samples), reference_seeds=args.seeds
    )
    embree = EmbreeSolver(radio, "converged")
    shallow = dataclasses.replace(radio, max_depth=1)
    sionna_1 = dataclasses.replace(sionna, radio=shallow)
    embree_1 = EmbreeSolver(shallow, "converged")
    finer = EmbreeSolver(dataclasses.replace(radio, converged_subsamples=4), "converged")
    if args.wedges:
        _wedges(args, radio, concrete, grid, threshold)
        return
    print(
        f"Raleigh, isotropic UAV; reference: Sionna RT, {args.seeds} x {args.samples:,.0f} "
        f"samples on the shared XML; shares of outdoor cells; 'agree' with the reference's "
        f"coverage decision at {threshold:g} dBm\n"
    )
    print(
        f"{'z [m]':>5} {'map':52} {'reached':>8} {'covered':>8} {'agree':>7} {'s':>7} "
        f"{'alone':>6} {'its dBm':>8}"
    )
    for position in POSITIONS:
        tx = uav_transmitter(position, radio)
        maps, seconds = {}, {}
        for name, solver, geometry in (
            ("Sionna, original XML (reference)", sionna, original),
            ("Sionna, our geometry, original slabs (0.1 m)", sionna, thin),
            ("Sionna, our geometry and slabs", sionna, ours),
            ("Sionna, our geometry and slabs, all concrete", sionna, concrete),
            ("ours converged, original slabs (0.1 m)", embree, thin),
            ("ours converged, our slabs", embree, ours),
            ("ours converged, our slabs, all concrete", embree, concrete),
            ("Sionna, our geometry and slabs, depth 1", sionna_1, ours),
            ("ours converged, our slabs, depth 1", embree_1, ours),
            ("ours converged, our slabs, 4 x 4 sub-points", finer, ours),
        ):
            start = time.perf_counter()
            maps[name] = solver(geometry, tx, grid, 0)
            seconds[name] = time.perf_counter() - start
        reference = maps["Sionna, original XML (reference)"]
        for name, radio_map in maps.items():
            f = _figures(radio_map, reference, threshold)
            print(
                f"{position[2]:5.0f} {name:52} {f['reached']:8.1%} {f['covered']:8.1%} "
                f"{f['agree']:7.1%} {seconds[name]:7.1f} {f['alone']:6.1%} "
                f"{f['alone_dbm']:8.1f}",
                flush=True,
            )
        # The same-scene comparisons that isolate the mechanisms and the estimator.
        for ours_name, sionna_name in (
            (
                "ours converged, original slabs (0.1 m)",
                "Sionna, our geometry, original slabs (0.1 m)",
            ),
            ("ours converged, our slabs", "Sionna, our geometry and slabs"),
            ("ours converged, our slabs, depth 1", "Sionna, our geometry and slabs, depth 1"),
        ):
            f = _figures(maps[ours_name], maps[sionna_name], threshold)
            print(
                f"{'':5} {ours_name + ' vs Sionna on it':52} {'':8} {'':8} {f['agree']:7.1%} "
                f"{'':7} {f['alone']:6.1%} {f['alone_dbm']:8.1f}"
            )
        print()


if __name__ == "__main__":
    main()
