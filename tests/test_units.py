"""Units: every dB / dBm / linear conversion of the package, pinned by hand.

Where the package converts (found by grepping for ``log10``, ``10 **``, ``dbm``, ``_db``):

- ``antenna.field_world``: element gain [dBi] -> field amplitude, ``|E|^2 = 10^(G/10)``;
- ``RadioMap.path_gain_db`` / ``rss_dbm`` / ``rss_at_cells`` / ``rss_at``: ``10 log10(g)``
  and ``P_tx [dBm] + G [dB]``, clipped to ``rss_clip_dbm``;
- ``EmbreeSolver.rss_at`` (converged): the same from the engine's linear gain;
- ``RadioMapCache``: a map is stored as path gain, so reading it for another transmit
  power shifts the RSS and nothing else;
- the environment: each user's RSS is the map's value at the user's 5 m cell, in dBm, the
  best over transmitters (``SparsePilotEnv._rss`` via ``rss_at_cells``);
- ``probing.report_cells``: the deficiency ``max(0, tau - r) / D_max`` is a dB difference;
- ``env.network.network_state`` and ``env.reward.reward_terms``: means, percentiles and
  reward terms of dBm values (the paper's r-bar, p^k and ``w_P (p^k - r_tar)``, Eq. (15));
- ``env.imperfections``: report noise is additive in dB.

The package computes no noise power or SNR (the paper reports RSS only and gives no
bandwidth or noise figure), so there is no kTB to pin.

Expected numbers are literals or textbook formulas, never read from the configuration.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from required import skip_or_fail

from sparsepilot.config import CoverageParams, RewardParams
from sparsepilot.env.imperfections import Imperfections
from sparsepilot.env.network import NetworkState, network_state
from sparsepilot.env.reward import reward_terms
from sparsepilot.propagation.antenna import field_world, rotation_matrix
from sparsepilot.propagation.cache import RadioMapCache
from sparsepilot.propagation.embree_engine import EmbreeSolver
from sparsepilot.propagation.geometry import SceneGeometry
from sparsepilot.propagation.grid import RadioGrid
from sparsepilot.propagation.materials import RadioMaterial
from sparsepilot.propagation.radiomap import RadioMap
from sparsepilot.propagation.transmitter import Transmitter
from sparsepilot.scene.mesh import GROUND, SceneMesh

CLIP = (-140.0, -20.0)  # Table I's RSS clipping range [dBm]


def _tiny_map(power_dbm: float) -> RadioMap:
    """A 4 x 4 grid of 5 m cells over [-10, 10]^2 m with hand-set path gains."""
    grid = RadioGrid(10.0, 5.0, 1.5)
    gain = np.full((4, 4), 1e-12)  # -120 dB
    gain[1, 2] = 1e-10  # -100 dB in cell (iy 1, ix 2): x in [0, 5), y in [-5, 0)
    gain[0, 0] = 1e-17  # -170 dB: below the lower clip at any power here
    gain[3, 3] = 0.0  # no ray: -inf dB
    gain[2, 1] = 1e-4  # -40 dB: above the upper clip at 30 dBm
    tx = Transmitter("tx", (0.0, 0.0, 30.0), "uav", power_dbm, pattern="iso")
    return RadioMap(grid, tx, gain, np.zeros((4, 4), bool), CLIP, {})


def test_path_gain_db_and_rss_dbm_by_hand():
    radio_map = _tiny_map(30.0)
    assert radio_map.path_gain_db[1, 2] == pytest.approx(-100.0)
    assert radio_map.path_gain_db[0, 1] == pytest.approx(-120.0)
    assert radio_map.path_gain_db[3, 3] == -np.inf
    # 30 dBm (1 W) through a -100 dB path: -70 dBm (100 pW).
    assert radio_map.rss_dbm[1, 2] == pytest.approx(-70.0)
    assert 10 ** (radio_map.rss_dbm[1, 2] / 10) == pytest.approx(1e-7)  # [mW]
    assert radio_map.rss_dbm[0, 1] == pytest.approx(-90.0)
    assert radio_map.rss_dbm[0, 0] == -140.0  # 30 - 170 = -140: the clip's floor
    assert radio_map.rss_dbm[3, 3] == -140.0  # nothing arrives: the floor
    assert radio_map.rss_dbm[2, 1] == -20.0  # 30 - 40 = -10 dBm, clipped to -20
    # The environment's per-user read, at flat cells iy * 4 + ix.
    cells = np.array([1 * 4 + 2, 0 * 4 + 1, 0, 15, 2 * 4 + 1])
    np.testing.assert_allclose(radio_map.rss_at_cells(cells), [-70.0, -90.0, -140.0, -140.0, -20.0])
    # Receivers read the cell they stand in; outside the region the floor.
    points = np.array([[1.0, -3.0], [4.99, -0.01], [-9.0, 9.0], [-9.0, -9.0], [20.0, 0.0]])
    np.testing.assert_allclose(radio_map.rss_at(points), [-70.0, -70.0, -90.0, -140.0, -140.0])
    # Coverage at tau = -90 dBm counts -90 itself: cells (1,2), (2,1) and the 12 at -90.
    assert radio_map.coverage_share(-90.0) == pytest.approx(14 / 16)
    assert radio_map.coverage_share(-89.0) == pytest.approx(2 / 16)


def test_the_transmit_power_shifts_rss_not_path_gain():
    """44 dBm (the paper's, Table I) through -100 dB is -56 dBm; 0 dBm = 1 mW through -100
    dB is -100 dBm; -30 dBW = 0 dBm."""
    assert _tiny_map(44.0).rss_dbm[1, 2] == pytest.approx(-56.0)
    assert _tiny_map(0.0).rss_dbm[1, 2] == pytest.approx(-100.0)
    assert _tiny_map(-30.0 + 30.0).rss_dbm[1, 2] == pytest.approx(-100.0)  # -30 dBW
    np.testing.assert_array_equal(_tiny_map(44.0).path_gain_db, _tiny_map(0.0).path_gain_db)


def test_antenna_gain_in_dbi_is_the_fields_power():
    """|E|^2 is the element's gain, linear: 0 dBi (isotropic) = 1; the TR 38.901 element's
    8 dBi at boresight = 10^0.8 = 6.30957; 3 dB down at half the 65 degree beamwidth."""
    down = np.array([[0.0, 0.0, -1.0]])
    uav = rotation_matrix(0.0, np.pi / 2, 0.0)  # boresight straight down
    iso = field_world(down, "iso", uav)
    assert np.sum(np.abs(iso) ** 2) == pytest.approx(1.0)
    boresight = field_world(down, "tr38901", uav)
    assert np.sum(np.abs(boresight) ** 2) == pytest.approx(6.30957, rel=1e-5)
    half_beam = np.radians(32.5)  # off boresight in the element's horizontal cut
    off = field_world(np.array([[np.cos(half_beam), np.sin(half_beam), 0.0]]), "tr38901", np.eye(3))
    assert np.sum(np.abs(off) ** 2) == pytest.approx(10**0.5, rel=1e-9)  # 5 dBi


def _empty_geometry() -> SceneGeometry:
    # Embree needs a triangle: a speck far outside any region.
    mesh = SceneMesh(
        np.array([[9e3, 9e3, 0], [9e3 + 1, 9e3, 0], [9e3, 9e3 + 1, 0]]),
        np.array([[0, 1, 2]]),
        np.array([GROUND], np.uint8),
    )
    return SceneGeometry.from_mesh(
        mesh,
        RadioMaterial("itu_medium_dry_ground", 1.0),
        RadioMaterial("itu_concrete", 0.2),
        "empty",
    )


def _free_space_loss_db(d_m: np.ndarray) -> np.ndarray:
    """ITU-R P.525: L = 32.4478 + 20 log10(f [MHz]) + 20 log10(d [km]) dB (32.4478 = 20
    log10(4 pi 1e9 / c)); at the paper's 3.5 GHz, 83.33 dB over 100 m."""
    return 32.4478 + 20 * np.log10(3500.0) + 20 * np.log10(d_m / 1000.0)


@pytest.fixture(scope="module")
def free_space_solver(params):
    radio = dataclasses.replace(
        params.radio,
        antenna_pattern="iso",
        specular_reflection=False,
        refraction=False,
        converged_subsamples=1,
    )
    return EmbreeSolver(radio, "converged")


def test_free_space_rss_is_44_dbm_less_the_textbook_loss(free_space_solver):
    assert _free_space_loss_db(np.array([100.0]))[0] == pytest.approx(83.33, abs=0.005)
    tx = Transmitter("tx", (0.0, 0.0, 41.5), "uav", 44.0, pattern="iso")
    points = np.array([[0.0, 0.0, 1.5], [30.0, 0.0, 1.5], [0.0, -300.0, 1.5]])
    d = np.array([40.0, 50.0, np.hypot(300.0, 40.0)])
    got = free_space_solver.rss_at(_empty_geometry(), tx, points, RadioGrid(400.0, 5.0, 1.5))
    np.testing.assert_allclose(got, 44.0 - _free_space_loss_db(d), atol=1e-3)
    # 50 m: 44 - 77.3 = -33.3 dBm.
    assert got[1] == pytest.approx(-33.31, abs=0.01)


def test_a_cached_map_read_at_another_power(free_space_solver, tmp_path):
    """The cache keeps path gain: the map computed for 44 dBm and read back for 30 dBm
    gives RSS 14 dB lower at every cell, 30 dBm less the free-space loss."""
    cache = RadioMapCache(tmp_path / "cache")
    geometry, grid = _empty_geometry(), RadioGrid(50.0, 5.0, 1.5)
    strong = Transmitter("tx", (2.5, 2.5, 41.5), "uav", 44.0, pattern="iso")
    weak = dataclasses.replace(strong, power_dbm=30.0)
    first = cache.get(free_space_solver, geometry, strong, grid)
    again = cache.get(free_space_solver, geometry, weak, grid)
    assert again.metadata.get("cached") is True
    np.testing.assert_allclose(first.rss_dbm - again.rss_dbm, 14.0, atol=1e-9)
    # The cell under the transmitter (centre (2.5, 2.5)): 40 m straight down.
    iy = ix = 10
    assert again.rss_dbm[iy, ix] == pytest.approx(30.0 - _free_space_loss_db(40.0), abs=1e-4)


# --- the environment's per-user RSS ------------------------------------------------------------


def test_env_reads_each_users_rss_from_its_cell(town, small):
    """Hand-built BS maps over the town (5 m cells over [-500, 500]^2 m): BS 1 has path
    gain 10^-0.5 (-5 dB) everywhere, BS 2 1 (0 dB) in the cells whose column ix is even and
    10^-1.5 (-15 dB) elsewhere. At -120 dBm a user's best RSS is then -120 dBm in an even
    column, -125 dBm in an odd one (the UAVs, at most about -60 dB, stay at the floor),
    and with tau = -122 dBm exactly the even-column users are covered."""
    from sparsepilot.env.sparsepilot_env import SparsePilotEnv
    from sparsepilot.propagation.factory import bs_transmitters, grid_for

    if len(town.base_stations) != 2:
        skip_or_fail(f"the test town must have 2 base stations, has {len(town.base_stations)}")
    p = small.replace("radio", tx_power_dbm=-120.0)
    p = p.replace("coverage", threshold_dbm=-122.0, target_rss_dbm=-80.0)
    grid = grid_for(town.half_size_m, p.radio)
    n = grid.n
    assert n == 200  # 1000 m / 5 m
    column = np.broadcast_to(np.arange(n)[None, :], (n, n))
    gains = (np.full((n, n), 10**-0.5), np.where(column % 2 == 0, 1.0, 10**-1.5))
    maps = [
        RadioMap(
            grid,
            tx,
            g,
            np.zeros((n, n), bool),
            p.radio.rss_clip_dbm,
            {"fidelity": p.radio.fidelity},
        )
        for tx, g in zip(bs_transmitters(town, p.radio), gains)
    ]
    env = SparsePilotEnv(town, p, bs_maps=maps)
    _, info = env.reset(seed=3)
    users = env.users
    ix = np.floor((users[:, 0] + 500.0) / 5.0).astype(int)  # the user's cell column
    even = ix % 2 == 0
    assert 0 < even.sum() < len(users)
    expected = np.where(even, -120.0, -125.0)
    state = env.hidden_state
    np.testing.assert_allclose(state.best_rss_dbm, expected, atol=1e-9)
    assert state.coverage == pytest.approx(even.mean())
    assert state.mean_rss_dbm == pytest.approx(np.mean(expected))
    # The served transmitter is BS 2 in even columns, BS 1 in odd ones (after the 5 UAVs).
    np.testing.assert_array_equal(state.serving, np.where(even, 6, 5))
    # What a probed user reports (no imperfections) is its RSS.
    probed = np.asarray(info["probed_users"], int)
    assert len(probed) > 0
    np.testing.assert_allclose(info["reported_rss_dbm"], expected[probed], atol=1e-9)


# --- what the probing and the reward make of dBm ----------------------------------------------


def test_probe_deficiency_is_a_db_shortfall_over_d_max():
    """tau = -90 dBm, D_max = 60 dB (Sec. V-A), alpha = 0.7: -120 dBm is 30 dB short, 0.5 of
    D_max; -160 dBm is 70 dB short, clipped to 1; -90 dBm is covered; -85 dBm has none."""
    from sparsepilot.probing import report_cells

    report = report_cells(
        np.array([4, 7, 9]),
        [np.array([-120.0, -85.0]), np.array([-160.0]), np.array([-90.0])],
        -90.0,
        60.0,
        0.7,
    )
    np.testing.assert_allclose(report.outage, [0.5, 1.0, 0.0])
    np.testing.assert_allclose(report.deficiency, [0.25, 1.0, 0.0])
    np.testing.assert_allclose(report.badness, [0.7 * 0.5 + 0.3 * 0.25, 1.0, 0.0])
    assert report.measurements == 4


def test_network_state_takes_the_best_rss_in_dbm():
    rss = np.array([[-70.0, -99.0, -100.0, -140.0, -140.0], [-75.0, -95.0, -130.0, -85.0, -140.0]])
    state = network_state(rss, -90.0, 10, floor_dbm=-140.0, load_users="all")
    np.testing.assert_allclose(state.best_rss_dbm, [-70.0, -95.0, -100.0, -85.0, -140.0])
    np.testing.assert_array_equal(state.serving[:4], [0, 1, 0, 1])
    assert state.coverage == pytest.approx(2 / 5)
    # r-bar is the mean of the dBm values (-98 dBm), not of the powers (-76.9 dBm).
    assert state.mean_rss_dbm == pytest.approx(-98.0)
    # p^10 of [-140, -100, -95, -85, -70], linear between ranks: -140 + 0.4 x 40 = -124.
    assert state.percentile_dbm == pytest.approx(-124.0)
    # Loads count every user heard above the floor (the fifth hears nobody).
    np.testing.assert_array_equal(state.loads, [2, 2])


def test_reward_terms_are_in_db():
    """Eq. (15) with the paper's weights (Sec. V-A), typed here: p^k from -90 to -85 dBm
    (+5 dB), r-bar from -100 to -98 dBm (+2 dB), r_tar = -80 dBm."""
    weights = RewardParams(
        percentile=10,
        w_coverage_gain=20.0,
        w_percentile_gain=0.20,
        w_mean_gain=0.05,
        w_coverage=2.0,
        w_percentile=0.03,
        w_load=0.02,
        w_movement=0.01,
        w_invalid=30.0,
        load_users="all",
        load_unit="users",
    )
    coverage = CoverageParams(threshold_dbm=-90.0, target_rss_dbm=-80.0)
    empty = np.zeros(0)
    before = NetworkState(empty, empty, 0.25, -90.0, -100.0, np.array([3, 1]))
    after = NetworkState(empty, empty, 0.40, -85.0, -98.0, np.array([2, 2]))
    terms = reward_terms(before, after, 0.5, 1, weights, coverage)
    assert terms["coverage_gain"] == pytest.approx(20.0 * 0.15)
    assert terms["percentile_gain"] == pytest.approx(0.20 * 5.0)
    assert terms["mean_gain"] == pytest.approx(0.05 * 2.0)
    assert terms["coverage"] == pytest.approx(2.0 * 0.40)
    assert terms["percentile"] == pytest.approx(0.03 * (-85.0 + 80.0))  # -0.15
    assert terms["load"] == pytest.approx(-0.02 * 0.0)  # loads 2, 2: no variance
    assert terms["movement"] == pytest.approx(-0.01 * 0.5)
    assert terms["invalid"] == pytest.approx(-30.0)
    assert terms["total"] == pytest.approx(3.0 + 1.0 + 0.1 + 0.8 - 0.15 - 0.005 - 30.0)


def test_report_noise_is_additive_in_db():
    """An RSS noise of 2 dB (Sec. V-D) spreads reports by 2 dB whatever their level (noise
    added to the power in mW would not)."""
    noise = Imperfections(rss_noise_db=2.0)
    rng = np.random.default_rng(0)
    for level in (-60.0, -120.0):
        reported = noise.noisy(np.full(20_000, level), rng)
        assert np.std(reported - level) == pytest.approx(2.0, rel=0.03)
        assert abs(np.mean(reported - level)) < 0.05
    clean = np.array([-97.5, -60.0])
    np.testing.assert_array_equal(Imperfections().noisy(clean, rng), clean)
