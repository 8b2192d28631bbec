"""Our Embree engine against Sionna RT itself (skipped where Sionna cannot run).

Paper fidelity must be statistically the same estimator as Sionna's; converged fidelity
must sit close to a many-seed Sionna reference. The thresholds are loose enough for
sampling noise and tight enough to catch a wrong weight, lattice, pattern or material.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest
from required import skip_or_fail

from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.cities import load_registry
from sparsepilot.errors import RadioMapError
from sparsepilot.propagation.embree_engine import EmbreeSolver
from sparsepilot.propagation.factory import grid_for, uav_transmitter
from sparsepilot.propagation.geometry import geometry_from_scene
from sparsepilot.propagation.sionna_engine import SionnaSolver, check_sionna
from sparsepilot.scene.export import read_scene
from sparsepilot.scene.stage import import_scene


@pytest.fixture(scope="module")
def sionna_ready():
    try:
        check_sionna()
    except RadioMapError as exc:
        skip_or_fail(str(exc))


@pytest.fixture(scope="module")
def box_scene(town, sionna_ready):
    """The synthetic town of boxes (tests/conftest.py), written as a scene artifact."""
    return town


def _stats(gain, threshold=-90.0, power=44.0):
    rss = power + 10 * np.log10(np.maximum(gain, 1e-300))
    return float((gain > 0).mean()), float((rss >= threshold).mean())


def test_llvm_version_is_read_from_the_process_maps(sionna_ready):
    from sparsepilot.propagation import sionna_engine

    # Sionna runs, so Dr.Jit has loaded an LLVM it accepts (>= 16) into this process.
    assert sionna_engine._loaded_llvm_major() >= 16
    lines = (
        "7f00 r-xp 00000000 08:01 1 /usr/lib/x86_64-linux-gnu/libLLVM-15.so.1\n"
        "7f01 r-xp 00000000 08:01 2 /usr/lib/x86_64-linux-gnu/libLLVM.so.19.1\n"
    )
    import re

    assert max(int(v) for v in re.findall(sionna_engine._LLVM_PATTERN, lines)) == 19


def test_sionna_engine_sets_the_antenna_on_every_call(box_scene, params):
    geometry = geometry_from_scene(box_scene)
    grid = grid_for(box_scene.half_size_m, params.radio)
    sionna = SionnaSolver(params.radio, "paper")
    tr38901 = uav_transmitter((20.0, -30.0, 120.0), params.radio)
    iso = dataclasses.replace(tr38901, pattern="iso")
    first = sionna(geometry, tr38901, grid).path_gain
    sionna(geometry, iso, grid)
    # Dr.Jit's parallel atomic adds sum in varying order: equal to float precision.
    np.testing.assert_allclose(
        sionna(geometry, tr38901, grid).path_gain, first, rtol=1e-4, atol=1e-30
    )


def test_line_of_sight_is_the_same_ray_for_ray(box_scene, params):
    radio = dataclasses.replace(params.radio, specular_reflection=False, refraction=False)
    geometry = geometry_from_scene(box_scene)
    grid = grid_for(box_scene.half_size_m, radio)
    tx = uav_transmitter((20.0, -30.0, 120.0), radio)  # TR 38.901, boresight down
    ours = EmbreeSolver(radio, "paper")(geometry, tx, grid).path_gain
    theirs = SionnaSolver(radio, "paper")(geometry, tx, grid).path_gain
    # Same lattice, same weights: only rays grazing a cell edge may land next door
    # (float32 in Sionna, float64 here).
    assert np.mean((ours > 0) != (theirs > 0)) < 1e-3
    both = (ours > 0) & (theirs > 0)
    d = np.abs(10 * np.log10(ours[both] / theirs[both]))
    assert np.median(d) < 0.01 and np.percentile(d, 99) < 0.5


@pytest.mark.parametrize(
    "height, samples", [(60.0, 100_000), (120.0, 100_000), (200.0, 100_000), (120.0, 1_000_000)]
)
def test_paper_fidelity_is_sionnas_estimator(box_scene, params, height, samples):
    radio = dataclasses.replace(params.radio, samples_per_tx=samples)
    geometry = geometry_from_scene(box_scene)
    grid = grid_for(box_scene.half_size_m, radio)
    tx = uav_transmitter((-10.0, 40.0, height), radio)
    ours = [EmbreeSolver(radio, "paper")(geometry, tx, grid, seed=s).path_gain for s in range(3)]
    sionna = SionnaSolver(radio, "paper")
    theirs = [sionna(geometry, tx, grid, seed=s).path_gain for s in range(3)]
    (reach_a, cov_a), (reach_b, cov_b) = (
        np.mean([_stats(g) for g in maps], axis=0) for maps in (ours, theirs)
    )
    assert reach_a == pytest.approx(reach_b, rel=0.03)
    assert cov_a == pytest.approx(cov_b, rel=0.03)

    def spread(a, b):
        both = (a > 0) & (b > 0)
        return np.median(np.abs(10 * np.log10(a[both] / b[both])))

    # Ours against Sionna differs no more than Sionna against itself at another seed.
    assert spread(ours[0], theirs[0]) <= 1.5 * spread(theirs[1], theirs[2]) + 0.1


def test_converged_is_close_to_the_many_seed_reference(box_scene, params):
    geometry = geometry_from_scene(box_scene)
    grid = grid_for(box_scene.half_size_m, params.radio)
    tx = uav_transmitter((30.0, 10.0, 100.0), params.radio)
    ours = EmbreeSolver(params.radio, "converged")(geometry, tx, grid)
    reference = SionnaSolver(
        params.radio, "converged", reference_samples=4_000_000, reference_seeds=3
    )(geometry, tx, grid)
    both = ours.reached & reference.reached
    d = np.abs(ours.path_gain_db[both] - reference.path_gain_db[both])
    assert np.median(d) < 1.0
    outdoor = ~ours.indoor
    agree = (ours.rss_dbm >= -90) == (reference.rss_dbm >= -90)
    assert agree[outdoor].mean() > 0.9


SHARED = Path(os.environ.get("SPARSEPILOT_SHARED", Path(__file__).resolve().parents[2] / "shared"))


@pytest.fixture(scope="module", params=["raleigh", "boston"])
def shared_scene(request, tmp_path_factory, params, sionna_ready):
    place = load_registry()[request.param]
    xml = SHARED / "scenes" / place.scene.folder / place.scene.xml
    if not xml.is_file():
        skip_or_fail(f"shared scene not present: {xml}")
    layout = ArtifactLayout(tmp_path_factory.mktemp(request.param))
    import_scene(place, params.scene, layout, xml)
    return read_scene(layout.scene(request.param))


@pytest.mark.parametrize("height", [60.0, 200.0])
def test_paper_fidelity_on_the_shared_scenes(shared_scene, params, height):
    geometry = geometry_from_scene(shared_scene)
    grid = grid_for(shared_scene.half_size_m, params.radio)
    tx = uav_transmitter((37.0, -52.0, height), params.radio)
    sionna = SionnaSolver(params.radio, "paper")
    ours = [
        EmbreeSolver(params.radio, "paper")(geometry, tx, grid, seed=s).path_gain for s in range(2)
    ]
    theirs = [sionna(geometry, tx, grid, seed=s).path_gain for s in range(2)]
    (reach_a, cov_a), (reach_b, cov_b) = (
        np.mean([_stats(g) for g in maps], axis=0) for maps in (ours, theirs)
    )
    assert reach_a == pytest.approx(reach_b, rel=0.03)
    assert cov_a == pytest.approx(cov_b, rel=0.03)
