"""Physics at oblique incidence, against ITU-R P.2040's closed forms written out here.

Every expected value below is computed in this file from the formulas (or typed from
ITU-R P.2040 Table 3), never by the package's own helpers:

- the materials: ``eta = a f^b - j c f^d / (2 pi f eps_0)``, f in GHz for a..d (Table 3);
- an interface from vacuum (ITU-R P.2040 eqs. (31)-(37)): with ``s2 = sin^2(theta)`` and
  ``A = sqrt(eta - s2)``, ``R_TE = (cos - A) / (cos + A)``, ``R_TM = (eta cos - A) /
  (eta cos + A)``, ``T_TE = 2 cos / (cos + A)``, ``T_TM = 2 sqrt(eta) cos / (eta cos + A)``;
- a slab of thickness d (P.2040's single-layer slab, the formulas Sionna RT implements):
  the sum of the multiple reflections inside it with ``q = 2 pi d / lambda sqrt(eta - s2)``,
  written here as ``R = r12 + t12 t21 r21 e^{-2jq} / (1 - r21^2 e^{-2jq})`` and
  ``T = t12 t21 e^{-jq} / (1 - r21^2 e^{-2jq})`` with ``r21 = -r12``, and checked once
  more by an independent method, the layer's characteristic (transfer) matrix;
- the path gain of one specular reflection (image method): ``(lambda / 4 pi L)^2 |R|^2``
  with L the image-to-receiver distance.

The angles cover 0-89 degrees, where a wrong ``sqrt(eta + sin^2)`` moves TM reflection by
several dB (``test_the_checks_catch_a_wrong_sign_under_the_root``).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

from sparsepilot import itu
from sparsepilot.config import load_params
from sparsepilot.propagation import interaction
from sparsepilot.propagation import materials as materials_module
from sparsepilot.propagation.embree_engine import EmbreeSolver
from sparsepilot.propagation.geometry import SceneGeometry
from sparsepilot.propagation.grid import RadioGrid
from sparsepilot.propagation.materials import RadioMaterial, fresnel_coefficients, slab_coefficients
from sparsepilot.propagation.transmitter import Transmitter
from sparsepilot.scene.mesh import extrude_parts, ground_plane

F_HZ = 3.5e9  # the paper's carrier, Table I
C_M_S = 299_792_458.0
EPS_0 = 8.8541878128e-12  # [F/m], CODATA 2018
LAMBDA_M = C_M_S / F_HZ
ANGLES_DEG = np.array([0.0, 30.0, 60.0, 80.0, 89.0])

# ITU-R P.2040-3 Table 3: name -> (a, b, c, d, f_min [GHz], f_max [GHz]) of the band that
# holds 3.5 GHz; eta' = a f^b, sigma = c f^d [S/m], f in GHz.
TABLE3 = {
    "concrete": (5.24, 0.0, 0.0462, 0.7822, 1.0, 100.0),
    "brick": (3.91, 0.0, 0.0238, 0.16, 1.0, 40.0),
    "plasterboard": (2.73, 0.0, 0.0085, 0.9395, 1.0, 100.0),
    "wood": (1.99, 0.0, 0.0047, 1.0718, 0.001, 100.0),
    "glass": (6.31, 0.0, 0.0036, 1.3394, 0.1, 100.0),
    "plywood": (2.71, 0.0, 0.33, 0.0, 1.0, 40.0),
    "marble": (7.074, 0.0, 0.0055, 0.9262, 1.0, 60.0),
    "metal": (1.0, 0.0, 1e7, 0.0, 1.0, 100.0),
    "very_dry_ground": (3.0, 0.0, 0.00015, 2.52, 1.0, 10.0),
    "medium_dry_ground": (15.0, -0.1, 0.035, 1.63, 1.0, 10.0),
    "wet_ground": (30.0, -0.4, 0.15, 1.30, 1.0, 10.0),
}
DIELECTRICS = [m for m in TABLE3 if m != "metal"]


# --- the closed forms ---------------------------------------------------------------------


def eta_itu(material: str, f_hz: float = F_HZ) -> complex:
    a, b, c, d, _, _ = TABLE3[material]
    f_ghz = f_hz / 1e9
    return complex(a * f_ghz**b, -c * f_ghz**d / (2 * np.pi * f_hz * EPS_0))


def interface(theta: np.ndarray, eta: complex) -> tuple[np.ndarray, ...]:
    """``(R_TE, R_TM, T_TE, T_TM)`` of a vacuum/medium interface, from the angle."""
    cos, s2 = np.cos(theta), np.sin(theta) ** 2
    root = np.sqrt(eta - s2 + 0j)
    return (
        (cos - root) / (cos + root),
        (eta * cos - root) / (eta * cos + root),
        2 * cos / (cos + root),
        2 * np.sqrt(eta + 0j) * cos / (eta * cos + root),
    )


def interface_back(theta: np.ndarray, eta: complex) -> tuple[np.ndarray, np.ndarray]:
    """``(T_TE, T_TM)`` from the medium back into vacuum, for the wave that entered at
    ``theta`` (cos of the angle inside: ``sqrt(eta - s2) / sqrt(eta)``)."""
    cos, s2 = np.cos(theta), np.sin(theta) ** 2
    root, n = np.sqrt(eta - s2 + 0j), np.sqrt(eta + 0j)
    return 2 * root / (root + cos), 2 * n * root / (root + eta * cos)


def slab(theta: np.ndarray, eta: complex, d_m: float) -> tuple[np.ndarray, ...]:
    """``(R_TE, R_TM, T_TE, T_TM)`` of a slab in vacuum: the multiple reflections summed."""
    q = 2 * np.pi * d_m / LAMBDA_M * np.sqrt(eta - np.sin(theta) ** 2 + 0j)
    r_te, r_tm, t_te, t_tm = interface(theta, eta)
    b_te, b_tm = interface_back(theta, eta)
    out_r, out_t = [], []
    for r12, t12, t21 in ((r_te, t_te, b_te), (r_tm, t_tm, b_tm)):
        r21 = -r12
        loop = 1 - r21**2 * np.exp(-2j * q)
        out_r.append(r12 + t12 * t21 * r21 * np.exp(-2j * q) / loop)
        out_t.append(t12 * t21 * np.exp(-1j * q) / loop)
    return out_r[0], out_r[1], out_t[0], out_t[1]


def transfer_matrix(theta: np.ndarray, eta: complex, d_m: float) -> tuple[np.ndarray, ...]:
    """The same slab by its characteristic matrix (thin-film optics, tilted admittances
    ``cos`` / ``1 / cos`` in vacuum, ``A`` / ``eta / A`` inside): ``(R_TE, R_TM, T_TE,
    T_TM)``; R_TM in this convention is the negative of P.2040's."""
    cos, root = np.cos(theta), np.sqrt(eta - np.sin(theta) ** 2 + 0j)
    delta = 2 * np.pi * d_m / LAMBDA_M * root
    out = []
    for y0, y1 in ((cos, root), (1 / cos, eta / root)):
        b = np.cos(delta) + 1j * np.sin(delta) / y1 * y0
        c = 1j * y1 * np.sin(delta) + np.cos(delta) * y0
        out.append(((y0 * b - c) / (y0 * b + c), 2 * y0 / (y0 * b + c)))
    return out[0][0], out[1][0], out[0][1], out[1][1]


def db(x: np.ndarray) -> np.ndarray:
    return 20 * np.log10(np.abs(x))


def friis(length_m: np.ndarray) -> np.ndarray:
    return (LAMBDA_M / (4 * np.pi * length_m)) ** 2


def _mutant_fresnel(cos_theta, eta):
    """The plausible bug: ``eta + (1 - cos^2)`` under the root instead of ``eta - ...``."""
    a = np.sqrt(eta + (1.0 - cos_theta**2) + 0j)
    return (cos_theta - a) / (cos_theta + a), (eta * cos_theta - a) / (eta * cos_theta + a)


# --- Table 3 and the permittivities -------------------------------------------------------


@pytest.mark.parametrize("material", sorted(TABLE3))
def test_table3_parameters_are_itu_p2040s(material):
    a, b, c, d, f_min, f_max = TABLE3[material]
    bands = itu.ITU_PARAMETERS[material]
    here = [(band, abcd) for band, abcd in bands.items() if band[0] <= 3.5 <= band[1]]
    assert len(here) == 1, f"{material}: one band must hold 3.5 GHz, got {bands}"
    (low, high), abcd = here[0]
    assert (low, high) == (f_min, f_max)
    assert abcd == (a, b, c, d)


def test_every_material_a_scene_can_use_is_checked():
    """Buildings, the ground and every OSM material tag the scene stage maps to an ITU
    material have their Table 3 literals here."""
    scene = load_params().scene
    used = set(itu.OSM_MATERIALS.values()) | {
        scene.building_material.removeprefix("itu_"),
        scene.ground_material.removeprefix("itu_"),
    }
    assert used <= set(TABLE3), sorted(used - set(TABLE3))


@pytest.mark.parametrize("material", sorted(TABLE3))
def test_permittivity_at_the_paper_frequency(material):
    got = RadioMaterial(f"itu_{material}", 0.2).permittivity(F_HZ)
    expected = eta_itu(material)
    assert got.real == pytest.approx(expected.real, rel=1e-12)
    assert got.imag == pytest.approx(expected.imag, rel=1e-12)
    assert got.imag <= 0  # a lossy medium, exp(+j omega t): eta = eps' - j sigma / (omega eps0)


def test_permittivity_by_hand():
    """Worked by hand at 3.5 GHz: omega eps_0 = 2 pi 3.5e9 x 8.8542e-12 = 0.194717 S/m.
    Concrete: sigma = 0.0462 x 3.5^0.7822 = 0.12309 S/m, eta = 5.24 - 0.63214 j.
    Medium-dry ground: eta' = 15 x 3.5^-0.1 = 13.2338, sigma = 0.035 x 3.5^1.63 = 0.26971
    S/m, eta = 13.2338 - 1.38517 j. Metal: sigma = 1e7 S/m, eta'' = 5.1357e7."""
    concrete = RadioMaterial("itu_concrete", 0.2).permittivity(F_HZ)
    ground = RadioMaterial("itu_medium_dry_ground", 1.0).permittivity(F_HZ)
    metal = RadioMaterial("itu_metal", 0.2).permittivity(F_HZ)
    assert concrete == pytest.approx(5.24 - 0.63214j, rel=1e-5)
    assert ground == pytest.approx(13.2338 - 1.38517j, rel=1e-5)
    assert metal == pytest.approx(1.0 - 5.1357e7j, rel=1e-4)


# --- one interface ---------------------------------------------------------------------------


@pytest.mark.parametrize("material", sorted(TABLE3))
def test_interface_reflection_at_oblique_incidence(material):
    eta = eta_itu(material)
    theta = np.radians(ANGLES_DEG)
    r_te, r_tm = fresnel_coefficients(np.cos(theta), eta)
    want_te, want_tm, _, _ = interface(theta, eta)
    np.testing.assert_allclose(r_te, want_te, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(r_tm, want_tm, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(db(r_tm), db(want_tm), atol=1e-6)


def test_interface_limits():
    """A lossless dielectric (eta = 4): TM vanishes at Brewster's angle atan(2), TE does
    not; at grazing incidence both are -1; at normal incidence R_TE = -R_TM = (1 - 2) /
    (1 + 2); and Stokes: 1 + R_TE = T_TE (the tangential E field is continuous)."""
    brewster = np.arctan(2.0)
    r_te, r_tm = fresnel_coefficients(np.array([np.cos(brewster), 0.0, 1.0]), 4.0 + 0j)
    assert abs(r_tm[0]) < 1e-12 and abs(r_te[0]) == pytest.approx(0.6)
    assert r_te[1] == pytest.approx(-1.0) and r_tm[1] == pytest.approx(-1.0)
    assert r_te[2] == pytest.approx(-1 / 3) and r_tm[2] == pytest.approx(1 / 3)
    theta = np.radians(ANGLES_DEG)
    r, _, t, _ = interface(theta, eta_itu("concrete"))
    np.testing.assert_allclose(1 + r, t, rtol=1e-12)


# --- slabs -------------------------------------------------------------------------------------

# Walls and roofs are 0.2 m slabs, the ground a 1 m one (params.yaml, ours); thinner ones
# make the echo from the far face count.
SLABS = [(m, 0.2) for m in sorted(TABLE3)] + [
    ("medium_dry_ground", 1.0),
    ("concrete", 0.05),
    ("glass", 0.01),
    ("wood", 0.03),
]


@pytest.mark.parametrize("material, thickness_m", SLABS)
def test_slab_coefficients_at_oblique_incidence(material, thickness_m):
    eta = eta_itu(material)
    theta = np.radians(ANGLES_DEG)
    got = slab_coefficients(np.cos(theta), eta, thickness_m, LAMBDA_M)
    want = slab(theta, eta, thickness_m)
    for name, g, w in zip(("R_TE", "R_TM", "T_TE", "T_TM"), got, want):
        np.testing.assert_allclose(g, w, rtol=1e-8, atol=1e-12, err_msg=name)
    if material == "metal":  # a perfect mirror: |R| = 1, nothing through
        # (TM dips at grazing incidence on a finite conductivity: 0.989 at 89 degrees)
        assert np.all(np.abs(got[:2]) > 0.98)
        assert np.max(np.abs(got[2:])) < 1e-12
        return
    # The characteristic matrix, another method altogether, agrees.
    tm = transfer_matrix(theta, eta, thickness_m)
    np.testing.assert_allclose(got[0], tm[0], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(got[1], -tm[1], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(got[2], tm[2], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(got[3], tm[3], rtol=1e-8, atol=1e-12)


def test_lossless_slabs_conserve_energy_and_a_half_wave_slab_is_transparent():
    eta = 4.0 + 0j
    theta = np.radians(ANGLES_DEG)
    r_te, r_tm, t_te, t_tm = slab_coefficients(np.cos(theta), eta, 0.013, LAMBDA_M)
    np.testing.assert_allclose(np.abs(r_te) ** 2 + np.abs(t_te) ** 2, 1.0, atol=1e-12)
    np.testing.assert_allclose(np.abs(r_tm) ** 2 + np.abs(t_tm) ** 2, 1.0, atol=1e-12)
    # q = pi at normal incidence: d = lambda / (2 sqrt(eta)) reflects nothing.
    half_wave = LAMBDA_M / (2 * 2.0)
    r_te, r_tm, t_te, _ = slab_coefficients(np.array([1.0]), eta, half_wave, LAMBDA_M)
    assert abs(r_te[0]) < 1e-12 and abs(r_tm[0]) < 1e-12 and abs(t_te[0]) == pytest.approx(1.0)


def test_the_checks_catch_a_wrong_sign_under_the_root(monkeypatch):
    """With ``eta + (1 - cos^2)`` in ``fresnel_coefficients`` (which the slab formula
    uses), the interface and slab comparisons above miss by several dB at 60 degrees,
    where they allow 1e-9."""
    theta = np.radians(ANGLES_DEG)
    eta = eta_itu("concrete")
    monkeypatch.setattr(materials_module, "fresnel_coefficients", _mutant_fresnel)
    _, r_tm = materials_module.fresnel_coefficients(np.cos(theta), eta)
    mutant_slab = materials_module.slab_coefficients(np.cos(theta), eta, 0.2, LAMBDA_M)
    assert np.max(np.abs(db(r_tm) - db(interface(theta, eta)[1]))) > 5.0
    assert np.max(np.abs(db(mutant_slab[1]) - db(slab(theta, eta, 0.2)[1]))) > 5.0
    with pytest.raises(AssertionError):
        np.testing.assert_allclose(r_tm, interface(theta, eta)[1], rtol=1e-9, atol=1e-12)


# --- one reflection in the engine ---------------------------------------------------------------

GROUND = RadioMaterial("itu_medium_dry_ground", 1.0)
HALF_M = 400.0


@pytest.fixture(scope="module")
def reflections_only():
    """The converged engine with nothing but specular reflection: no line of sight, no
    refraction, an isotropic element, receivers as points."""
    radio = dataclasses.replace(
        load_params().radio,
        antenna_pattern="iso",
        los=False,
        refraction=False,
        converged_subsamples=1,
    )
    return EmbreeSolver(radio, "converged")


def _engine_gain_db(solver, geometry, tx_position, polarization, points):
    tx = Transmitter("tx", tx_position, "uav", 0.0, pattern="iso", polarization=polarization)
    # At 0 dBm the RSS [dBm] is the path gain [dB] (none here reaches the clip).
    return solver.rss_at(geometry, tx, points, RadioGrid(HALF_M, 5.0, 1.5))


def _ground_case(angles_deg):
    """A transmitter 30 m above an (effectively infinite) ground plane and receivers at
    1.5 m where the ground reflection arrives at ``angles_deg`` from the normal."""
    theta = np.radians(angles_deg)
    x = (30.0 + 1.5) * np.tan(theta)
    points = np.column_stack([x, np.zeros_like(x), np.full_like(x, 1.5)])
    return theta, points, (30.0 + 1.5) / np.cos(theta)


GROUND_ANGLES = np.array([30.0, 60.0, 70.0, 75.0, 85.0])


@pytest.mark.parametrize("polarization, coefficient", [("V", 1), ("H", 0)])
def test_ground_reflection_path_gain_at_oblique_incidence(
    reflections_only, polarization, coefficient
):
    """Image method over the ground, in the vertical plane y = 0: there V (theta_hat) is
    TM, H (phi_hat = y) is TE; gain = (lambda / 4 pi L)^2 |R_slab(theta)|^2."""
    geometry = SceneGeometry.from_mesh(
        ground_plane((-HALF_M, -HALF_M, HALF_M, HALF_M)),
        GROUND,
        RadioMaterial("itu_concrete", 0.2),
        "ground",
    )
    theta, points, length = _ground_case(GROUND_ANGLES)
    got = _engine_gain_db(reflections_only, geometry, (0.0, 0.0, 30.0), polarization, points)
    r = slab(theta, eta_itu("medium_dry_ground"), 1.0)[coefficient]
    expected = 10 * np.log10(friis(length) * np.abs(r) ** 2)
    np.testing.assert_allclose(got, expected, atol=0.05)


def _wall_geometry(material: str) -> SceneGeometry:
    """One tall 0.2 m-slab box whose face x = 20 m faces the transmitter; no ground."""
    box = np.array([shapely.box(20.0, -60.0, 40.0, 60.0)], dtype=object)
    mesh = extrude_parts(box, np.zeros(1), np.array([200.0]))
    return SceneGeometry.from_mesh(mesh, GROUND, RadioMaterial(f"itu_{material}", 0.2), "wall")


WALL_ANGLES = np.array([45.0, 60.0, 70.0, 80.0])


@pytest.mark.parametrize("material", ["concrete", "brick", "glass", "wood", "metal"])
@pytest.mark.parametrize("polarization, coefficient", [("V", 1), ("H", 0)])
def test_wall_reflection_path_gain_at_oblique_incidence(
    reflections_only, material, polarization, coefficient
):
    """A transmitter at (0, 0, 150) m, the wall's image at (40, 0, 150) m, receivers at
    1.5 m in the plane y = 0 (V is TM, H is TE at the wall) where the reflection meets the
    wall at ``WALL_ANGLES`` from its normal (-x)."""
    theta = np.radians(WALL_ANGLES)
    dx = (150.0 - 1.5) / np.tan(theta)  # horizontal distance from the image
    points = np.column_stack([40.0 - dx, np.zeros_like(dx), np.full_like(dx, 1.5)])
    got = _engine_gain_db(
        reflections_only, _wall_geometry(material), (0.0, 0.0, 150.0), polarization, points
    )
    length = np.hypot(dx, 150.0 - 1.5)
    r = slab(theta, eta_itu(material), 0.2)[coefficient]
    expected = 10 * np.log10(friis(length) * np.abs(r) ** 2)
    np.testing.assert_allclose(got, expected, atol=0.05)


def test_the_engine_check_catches_a_wrong_sign_under_the_root(reflections_only, monkeypatch):
    """The engine's ground reflection with the mutated Fresnel formula misses the closed
    form by more than 1 dB (the check above allows 0.05 dB). The tabulated coefficients
    are cached: they are dropped before and after, so no other test sees the mutant's."""
    geometry = SceneGeometry.from_mesh(
        ground_plane((-HALF_M, -HALF_M, HALF_M, HALF_M)),
        GROUND,
        RadioMaterial("itu_concrete", 0.2),
        "ground",
    )
    theta, points, length = _ground_case(GROUND_ANGLES)
    expected = 10 * np.log10(
        friis(length) * np.abs(slab(theta, eta_itu("medium_dry_ground"), 1.0)[1]) ** 2
    )
    monkeypatch.setattr(materials_module, "fresnel_coefficients", _mutant_fresnel)
    interaction._slab_table.cache_clear()
    interaction.slab_tables.cache_clear()
    try:
        got = _engine_gain_db(reflections_only, geometry, (0.0, 0.0, 30.0), "V", points)
    finally:
        monkeypatch.undo()
        interaction._slab_table.cache_clear()
        interaction.slab_tables.cache_clear()
    assert np.max(np.abs(got - expected)) > 1.0
