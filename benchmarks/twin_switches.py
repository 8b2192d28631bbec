"""Which difference between an original scene and ours moves paper-mode reach, one at a time.

The twin-parity study (``sparsepilot eval --study twin-parity``) compares our engine on our
re-extruded scene with Sionna RT on the shared XML. On the same geometry the two engines
agree to about a tenth of a point of reach, so the difference is the geometry; this script
finds which part of it. Every map here is Sionna RT's (paper mode, TR 38.901 UAV antenna,
the study's positions and grid), on a variant of the original XML with one difference to
ours switched on, and on our scene's XML with one switched off:

- ``original``: the shared XML as it is;
- ``+ground``: with our ground (``scene.ground_material``, a ``scene.ground_thickness_m``
  slab over the region) in place of its own, or added where it has none;
- ``-vegetation``: without the meshes the importer drops as vegetation or water;
- ``-duplicates``: without the second copy of a mesh the export holds twice (a mesh whose
  name is another's with ``_001``);
- ``slabs 0.2``: every building surface a ``scene.building_thickness_m`` slab (Sionna gives
  the XML's materials, which name none, 0.1 m);
- ``ours``: our scene's XML (``artifacts/scenes/<city>/scene.xml``), and ``ours, slabs 0.1``
  with every slab 0.1 m;
- ``ours (our engine)``: our paper-mode map on our scene, estimator seed 0.

Reach and coverage are shares of our scene's outdoor cells; each Sionna row is the mean over
``--seeds`` seeds (their spread is a few hundredths of a point). Differences are printed
against ``original``.

    python benchmarks/twin_switches.py [--city raleigh boston] [--positions 8] [--seeds 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pandas as pd

from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.config import load_params
from sparsepilot.propagation.embree_engine import EmbreeSolver
from sparsepilot.propagation.factory import grid_for, uav_transmitter
from sparsepilot.propagation.geometry import geometry_from_scene
from sparsepilot.propagation.original_scene import ShiftedSionnaScenes, original_scene
from sparsepilot.propagation.sionna_engine import SionnaSolver
from sparsepilot.scene.export import read_scene
from sparsepilot.scene.importer import material_kind
from sparsepilot.scene.mesh import ground_plane, ply_bytes
from sparsepilot.studies.twin_parity import draw_positions


def _radio_bsdf(material: str, thickness: float) -> ET.Element:
    bsdf = ET.Element("bsdf", {"type": "itu-radio-material", "id": f"mat-itu_{material}"})
    ET.SubElement(bsdf, "string", {"name": "type", "value": material})
    ET.SubElement(bsdf, "float", {"name": "thickness", "value": str(thickness)})
    return bsdf


def original_variant(xml: Path, out: Path, switch: str, shift_m, params) -> Path:
    """The original XML with one ``switch`` applied, written to ``out`` (meshes by
    absolute path)."""
    tree = ET.parse(xml)
    root = tree.getroot()
    shapes = list(root.iter("shape"))
    names = {s.find("string").get("value") for s in shapes}
    for shape in shapes:
        filename = shape.find("string")
        value = filename.get("value")
        ref = shape.find("ref")
        kind, _ = material_kind(
            ref.get("id") if ref is not None else "", f"{shape.get('id')} {value}"
        )
        drop = (
            (switch == "-vegetation" and kind in ("vegetation", "water"))
            or (switch == "+ground" and kind == "ground")
            or (switch == "-duplicates" and "_001" in value and value.replace("_001", "") in names)
        )
        if drop:
            root.remove(shape)
        filename.set("value", str((xml.parent / value).resolve()))
    if switch == "slabs 0.2":
        for bsdf in list(root.findall("bsdf")):
            name = bsdf.get("id", "").removeprefix("mat-itu_")
            if not name.endswith("ground"):
                root.remove(bsdf)
                root.insert(0, _radio_bsdf(name, params.scene.building_thickness_m))
    if switch == "+ground":
        h = params.scene.region_half_size_m
        dx, dy = shift_m
        ply = out.with_suffix(".ground.ply")
        ply.write_bytes(ply_bytes(ground_plane((-h - dx, -h - dy, h - dx, h - dy)), False))
        ground = params.scene.ground_material.removeprefix("itu_")
        for bsdf in list(root.findall("bsdf")):
            if bsdf.get("id") == f"mat-itu_{ground}":
                root.remove(bsdf)
        root.insert(0, _radio_bsdf(ground, params.scene.ground_thickness_m))
        shape = ET.SubElement(root, "shape", {"type": "ply", "id": "our-ground"})
        ET.SubElement(shape, "string", {"name": "filename", "value": str(ply)})
        ET.SubElement(shape, "boolean", {"name": "face_normals", "value": "true"})
        ET.SubElement(shape, "ref", {"id": f"mat-itu_{ground}", "name": "bsdf"})
    tree.write(out)
    return out


def ours_variant(xml: Path, out: Path, thickness: float | None) -> Path:
    """Our scene's XML, every slab ``thickness`` [m] if given (meshes by absolute path)."""
    tree = ET.parse(xml)
    root = tree.getroot()
    for shape in root.iter("shape"):
        filename = shape.find("string")
        filename.set("value", str((xml.parent / filename.get("value")).resolve()))
    if thickness is not None:
        for value in root.iter("float"):
            if value.get("name") == "thickness":
                value.set("value", str(thickness))
    tree.write(out)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--city", nargs="+", default=["raleigh", "boston"])
    parser.add_argument("--positions", type=int, default=8)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--samples", type=float, nargs="+", default=[1e5, 1e6])
    parser.add_argument("--artifacts", default="artifacts")
    args = parser.parse_args()
    params = load_params()
    layout = ArtifactLayout(args.artifacts)
    rows = []
    tmp = Path(tempfile.mkdtemp(prefix="twin-switches-"))
    for city in args.city:
        scene = read_scene(layout.require_scene(city))
        original = original_scene(scene.manifest["inputs"]["source"])
        ours = geometry_from_scene(scene)
        grid = grid_for(scene.half_size_m, params.radio)
        positions = draw_positions(scene, params.twin_parity, city)[: args.positions]
        xml = Path(original.xml)
        variants: dict[str, tuple[Path, tuple[float, float]]] = {}
        for switch in ("original", "+ground", "-vegetation", "-duplicates", "slabs 0.2"):
            out = original_variant(
                xml, tmp / f"{city}-{switch.replace(' ', '')}.xml", switch, original.shift_m, params
            )
            variants[switch] = (out, original.shift_m)
        variants["ours, slabs 0.1"] = (
            ours_variant(Path(ours.scene_xml), tmp / f"{city}-ours01.xml", 0.1),
            (0.0, 0.0),
        )
        variants["ours"] = (
            ours_variant(Path(ours.scene_xml), tmp / f"{city}-ours.xml", None),
            (0.0, 0.0),
        )
        outdoor = None
        for samples in args.samples:
            radio = dataclasses.replace(params.radio, samples_per_tx=int(samples))
            for name, (path, shift) in variants.items():
                scenes = ShiftedSionnaScenes(shift)
                solver = SionnaSolver(radio, "paper", scenes=scenes)
                geometry = dataclasses.replace(
                    ours, scene_xml=str(path), content_hash=f"{city}-{name}"
                )
                start = time.perf_counter()
                for i, position in enumerate(positions):
                    tx = uav_transmitter(tuple(position), params.radio)
                    for seed in range(args.seeds):
                        m = solver(geometry, tx, grid, seed)
                        outdoor = ~m.indoor
                        rows.append(
                            {
                                "city": city,
                                "samples": int(samples),
                                "variant": name,
                                "position": i,
                                "seed": seed,
                                "reach": 100 * float(m.reached[outdoor].mean()),
                                "coverage": 100
                                * float(
                                    (m.rss_dbm[outdoor] >= params.coverage.threshold_dbm).mean()
                                ),
                            }
                        )
                print(
                    f"{city} {samples:.0e} {name}: {time.perf_counter() - start:.0f} s", flush=True
                )
                scenes.clear()
            engine = EmbreeSolver(radio, "paper")
            for i, position in enumerate(positions):
                m = engine(ours, uav_transmitter(tuple(position), params.radio), grid, 0)
                outdoor = ~m.indoor
                rows.append(
                    {
                        "city": city,
                        "samples": int(samples),
                        "variant": "ours (our engine)",
                        "position": i,
                        "seed": 0,
                        "reach": 100 * float(m.reached[outdoor].mean()),
                        "coverage": 100
                        * float((m.rss_dbm[outdoor] >= params.coverage.threshold_dbm).mean()),
                    }
                )
    frame = (
        pd.DataFrame(rows)
        .groupby(["city", "samples", "variant", "position"], sort=False)[["reach", "coverage"]]
        .mean()
        .reset_index()
    )
    base = frame[frame.variant == "original"].set_index(["city", "samples", "position"])
    frame = frame.join(
        base[["reach", "coverage"]], on=["city", "samples", "position"], rsuffix="_original"
    )
    frame["reach_diff_pp"] = frame.reach - frame.reach_original
    frame["coverage_diff_pp"] = frame.coverage - frame.coverage_original
    table = frame.groupby(["city", "samples", "variant"], sort=False).agg(
        reach_median=("reach_diff_pp", "median"),
        reach_min=("reach_diff_pp", "min"),
        reach_max=("reach_diff_pp", "max"),
        coverage_median=("coverage_diff_pp", "median"),
        coverage_max=("coverage_diff_pp", "max"),
    )
    with pd.option_context("display.width", 200, "display.max_rows", 200):
        print(table.round(2).to_string())
    frame.to_csv(tmp / "switches.csv", index=False)
    print(f"per position: {tmp / 'switches.csv'}")


if __name__ == "__main__":
    main()
