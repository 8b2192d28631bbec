"""Shared fixtures. Tests are offline and write their own small inputs."""

from __future__ import annotations

import pytest
import shapely

from sparsepilot.cities import BSSite, Place
from sparsepilot.config import Params, load_params
from sparsepilot.scene.build import Scene
from sparsepilot.scene.export import read_scene, write_scene
from sparsepilot.scene.footprints import clean_parts
from sparsepilot.scene.sites import resolve_bs_sites


@pytest.fixture(scope="session")
def params() -> Params:
    return load_params()


@pytest.fixture(scope="session")
def small(params):
    """A 1 km town of boxes, paper fidelity at 20k samples: fast maps."""
    p = params.replace("scene", region_half_size_m=500.0)
    p = p.replace("radio", samples_per_tx=20_000)
    return p


@pytest.fixture(scope="session")
def town(tmp_path_factory, small):
    boxes = [
        (-300, -200, -150, -80, 35.0),
        (50, 60, 200, 180, 60.0),
        (-100, 150, -20, 300, 20.0),
        (150, -300, 320, -150, 40.0),
        (-400, 250, -300, 400, 45.0),
    ]
    records = [
        {
            "building_key": k,
            "ref": f"box{k}",
            "is_part": False,
            "geometry": shapely.box(*b[:4]),
            "base_m": 0.0,
            "height_m": b[4],
            "height_source": "height",
            "source_material": "concrete",
        }
        for k, b in enumerate(boxes)
    ]
    footprints = clean_parts(records, small.scene)
    sites = (BSSite("bs1", -225.0, -140.0), BSSite("bs2", 250.0, 250.0))
    place = Place("town", "town", "test", (35.0, -80.0), 10.0, sites)
    stations = resolve_bs_sites(sites, footprints, small.scene)
    directory = tmp_path_factory.mktemp("artifacts") / "scenes" / "town"
    write_scene(Scene(place, small.scene, footprints, stations, {"kind": "test"}), directory, {})
    return read_scene(directory)


@pytest.fixture(scope="session")
def town_artifacts(town, small):
    """The artifacts root of the town: its scene and its paper-fidelity BS maps."""
    from sparsepilot.propagation.stage import build_bs_maps

    root = town.directory.parents[1]
    build_bs_maps(
        town.directory, root / "radiomaps" / "town", small.radio, small.coverage, ["paper"]
    )
    return root
