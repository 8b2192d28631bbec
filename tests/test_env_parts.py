"""Episode sampling, network state and reward, term by term."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from sparsepilot.env.episode import Obstacles, initial_deployment, invalid_placements, sample_users
from sparsepilot.env.network import jain_index, network_state
from sparsepilot.env.reward import movement_cost, reward_terms

OBSTACLES = Obstacles(
    np.array([shapely.box(-100, -100, 100, 100), shapely.box(300, 300, 400, 400)], dtype=object),
    np.array([30.0, 80.0]),
)


def test_users_are_outdoor_in_region_and_seeded(params):
    users = sample_users(np.random.default_rng(5), OBSTACLES, 1000.0, params.episode)
    assert users.shape == (150, 2)
    assert np.all(np.abs(users) <= 1000.0) and not OBSTACLES.indoor(users).any()
    again = sample_users(np.random.default_rng(5), OBSTACLES, 1000.0, params.episode)
    np.testing.assert_array_equal(users, again)
    other = sample_users(np.random.default_rng(6), OBSTACLES, 1000.0, params.episode)
    assert not np.array_equal(users, other)


def test_initial_deployment_is_a_low_cluster(params):
    start = initial_deployment(np.random.default_rng(1), 1000.0, params.episode)
    assert start.shape == (5, 3)
    z0, z1 = params.episode.initial_z_m
    assert np.all((start[:, 2] >= z0) & (start[:, 2] <= z1))
    spread = np.linalg.norm(start[:, :2] - start[:, :2].mean(axis=0), axis=1)
    assert spread.max() <= 2 * params.episode.initial_spread_m


def test_invalid_placement_is_inside_and_below_roof_plus_margin(params):
    positions = np.array(
        [[0.0, 0.0, 30.5], [0.0, 0.0, 31.0], [350.0, 350.0, 60.0], [200.0, 0.0, 50.0]]
    )
    # 30.5 < 30 + 1: invalid; 31.0 is not below the margin; 60 < 80 + 1; outside.
    assert invalid_placements(positions, OBSTACLES, params.episode).tolist() == [
        True,
        False,
        True,
        False,
    ]


def test_network_state_by_hand():
    rss = np.array(
        [
            [-80.0, -95.0, -100.0, -60.0, -140.0],
            [-85.0, -91.0, -70.0, -140.0, -140.0],
            [-140.0, -93.0, -140.0, -140.0, -140.0],
        ]
    )
    state = network_state(rss, -90.0, 10, floor_dbm=-140.0, load_users="covered")
    assert state.best_rss_dbm.tolist() == [-80.0, -91.0, -70.0, -60.0, -140.0]
    assert state.serving.tolist() == [0, 1, 1, 0, 0]
    assert state.coverage == 0.6
    assert state.mean_rss_dbm == pytest.approx(-88.2)
    assert state.percentile_dbm == pytest.approx(np.percentile([-80, -91, -70, -60, -140], 10))
    # Loads are numbers of users. Covered only: users 0 and 3 on tx 0, user 2 on tx 1.
    assert state.loads.tolist() == [2, 1, 0]
    assert state.load_variance == pytest.approx(np.var([2, 1]))  # 0.25
    assert state.fairness == pytest.approx(3**2 / (2 * (4 + 1)))
    # All: user 1 (uncovered, -91 dBm) joins tx 1; user 4 hears nobody (all at the floor,
    # where argmax would otherwise hand it to tx 0).
    every = network_state(rss, -90.0, 10, floor_dbm=-140.0, load_users="all")
    assert every.loads.tolist() == [2, 2, 0]
    assert every.load_variance == 0.0 and every.fairness == pytest.approx(1.0)
    with pytest.raises(ValueError, match="load_users"):
        network_state(rss, -90.0, 10, floor_dbm=-140.0, load_users="served")


def test_jain_index_bounds():
    assert jain_index(np.array([5, 5, 5])) == pytest.approx(1.0)
    assert jain_index(np.array([9, 0, 0])) == pytest.approx(1.0)  # one serving transmitter
    assert jain_index(np.array([3, 1])) == pytest.approx(16 / 20)
    assert jain_index(np.zeros(3)) == 0.0


def test_reward_terms_by_hand(params):
    kw = {"floor_dbm": -140.0, "load_users": "all"}
    # After: 3 users, tx 0 serves two and tx 1 one: loads [2, 1], L = var = 0.25 users^2.
    after = network_state(
        np.array([[-85.0, -95.0, -60.0], [-120.0, -70.0, -130.0]]), -90.0, 10, **kw
    )
    before = network_state(
        np.array([[-100.0, -95.0, -60.0], [-120.0, -80.0, -130.0]]), -90.0, 10, **kw
    )
    terms = reward_terms(
        before, after, movement=0.5, invalid=1, weights=params.reward, coverage=params.coverage
    )
    # Worked by hand with the paper's weights (w_c 20, w_p 0.2, w_mu 0.05, w_C 2, w_P 0.03,
    # w_L 0.02, w_M 0.01, w_I 30; tau -90 dBm, r_tar -80 dBm, k = 10). Best RSS per user:
    # before [-100, -80, -60], after [-85, -70, -60] dBm. The 10th percentile (linear
    # interpolation over 3 users, at rank 0.2): before -96, after -82 dBm.
    assert after.loads.tolist() == [2, 1]
    assert terms["coverage_gain"] == pytest.approx(20.0 * (1.0 - 2 / 3))  # 6.667
    assert terms["percentile_gain"] == pytest.approx(0.2 * (-82.0 - -96.0))  # 2.8
    assert terms["mean_gain"] == pytest.approx(0.05 * (-215 / 3 - -80.0))  # 0.4167
    assert terms["coverage"] == pytest.approx(2.0)
    assert terms["percentile"] == pytest.approx(0.03 * (-82.0 - -80.0))  # -0.06
    assert terms["load"] == pytest.approx(-0.02 * 0.25)  # loads [2, 1]: variance 0.25
    assert terms["movement"] == pytest.approx(-0.01 * 0.5)
    assert terms["invalid"] == pytest.approx(-30.0)
    assert terms["total"] == pytest.approx(-18.186667, abs=1e-6)
    # Loads as shares of the 3 users: [2/3, 1/3], variance 0.25 / 9.
    shares = reward_terms(
        before,
        after,
        movement=0.5,
        invalid=1,
        weights=params.replace("reward", load_unit="share").reward,
        coverage=params.coverage,
    )
    assert shares["load"] == pytest.approx(-0.02 * 0.25 / 9)
    assert shares["total"] == pytest.approx(terms["total"] - terms["load"] + shares["load"])


def test_movement_cost_is_normalised(params):
    limits = np.array([[250.0, 250.0, 40.0]] * 5)
    assert movement_cost(limits, params.episode) == pytest.approx(1.0)
    assert movement_cost(np.zeros((5, 3)), params.episode) == 0.0
    assert movement_cost(np.array([[250.0, 0, 0]] * 5), params.episode) == pytest.approx(
        1 / np.sqrt(3)
    )
