"""The baselines' rules on hand-made views."""

from __future__ import annotations

import numpy as np
import pytest

from sparsepilot.agents.baselines import (
    ClosedLoopPolicy,
    GreedyPolicy,
    NetworkView,
    OpenLoopPolicy,
    kmeans,
)

LIMITS = np.array([250.0, 250.0, 40.0])


def _view(uavs, users, covered):
    return NetworkView(
        np.asarray(uavs, float),
        np.asarray(users, float),
        np.asarray(covered, bool),
        LIMITS,
        1250.0,
        (50.0, 220.0),
    )


def test_greedy_heads_for_the_uncovered_centroid_within_limits():
    view = _view(
        [[0, 0, 100], [900, 0, 100]], [[100, 0], [300, 0], [-500, 0]], [False, False, True]
    )
    action = GreedyPolicy().act(np.zeros(1), view).reshape(-1, 3)
    # Centroid of the uncovered users: (200, 0). UAV 0 moves 200 m (0.8), UAV 1 the limit
    # (it ends 450 m from UAV 0, beyond the separation).
    np.testing.assert_allclose(action, [[0.8, 0, 0], [-1.0, 0, 0]])
    done = _view([[0, 0, 100]], [[1, 1]], [True])
    assert not GreedyPolicy().act(np.zeros(1), done).any()


def test_greedy_stops_short_of_the_uav_ahead():
    # Centroid (200, 0): UAV 0, nearest, flies onto it; UAV 1 would end 50 m from it and
    # stops 250 m short instead, at x = -50.
    view = _view([[100, 0, 60], [-100, 0, 80]], [[150, 0], [250, 0]], [False, False])
    action = GreedyPolicy().act(np.zeros(1), view).reshape(-1, 3)
    assert action[0] == pytest.approx([0.4, 0, 0])
    assert action[1, 0] == pytest.approx(0.2, abs=0.011)
    assert action[1, 1:].tolist() == [0, 0]
    # Without a separation it is the literal reading: both onto the centroid.
    literal = GreedyPolicy(separation_m=0.0).act(np.zeros(1), view).reshape(-1, 3)
    np.testing.assert_allclose(literal, [[0.4, 0, 0], [1.0, 0, 0]])


def test_greedy_flies_a_clustered_start_towards_the_centroid_without_stacking():
    uavs = np.array(
        [[-800, 0, 60], [-780, 30, 55], [-820, -20, 65], [-790, -40, 50], [-810, 40, 70]], float
    )
    users = [[-50, 0], [50, 0], [0, 50], [0, -50]]  # uncovered throughout, centroid (0, 0)
    start_gap = np.min(
        np.linalg.norm(uavs[:, None, :2] - uavs[None, :, :2], axis=2) + 1e9 * np.eye(5)
    )
    policy = GreedyPolicy()
    for _ in range(6):
        action = policy.act(np.zeros(1), _view(uavs, users, [False] * 4)).reshape(-1, 3)
        assert np.all(np.abs(action) <= 1.0) and not action[:, 2].any()  # altitudes kept
        moved = uavs + action * LIMITS
        # Every UAV towards the centroid (or holding), never away from it.
        assert np.all(
            np.linalg.norm(moved[:, :2], axis=1) <= np.linalg.norm(uavs[:, :2], axis=1) + 1e-9
        )
        uavs = moved
    distance = np.sort(np.linalg.norm(uavs[:, :2], axis=1))
    assert distance[0] == pytest.approx(0.0, abs=1e-6)  # the leader is on the centroid
    assert np.all(np.diff(distance[:4]) >= 247.5)  # a chain 250 m apart behind it
    gaps = np.linalg.norm(uavs[:, None, :2] - uavs[None, :, :2], axis=2) + 1e9 * np.eye(5)
    assert gaps.min() >= start_gap  # no two UAVs closer than at the start


def test_kmeans_finds_separated_clusters():
    rng = np.random.default_rng(0)
    points = np.concatenate([rng.normal([-500, 0], 10, (50, 2)), rng.normal([500, 0], 10, (50, 2))])
    centres = kmeans(points, 2, np.random.default_rng(1))
    assert sorted(np.round(centres[:, 0], -1)) == [-500.0, 500.0]
    assert kmeans(points[:1], 3, rng).shape == (3, 2)


def test_open_loop_plans_once_closed_loop_follows_feedback():
    users = [[-400, 0], [-410, 5], [400, 0], [405, 5]]
    view = _view([[-50, 0, 80], [50, 0, 80]], users, [False] * 4)
    open_loop = OpenLoopPolicy()
    open_loop.reset(np.random.default_rng(0), view)
    first = open_loop.act(np.zeros(1), view)
    # Coverage changes, the plan does not.
    later = _view(view.uavs, users, [True, True, False, False])
    np.testing.assert_array_equal(open_loop.act(np.zeros(1), later), first)
    # One UAV: the uncovered (east) users weigh three times as much as the covered ones.
    single = _view([[0, 0, 80]], users, [True, True, False, False])
    closed = ClosedLoopPolicy()
    closed.reset(np.random.default_rng(0), single)
    target_x = 250.0 * closed.act(np.zeros(1), single)[0]
    east = (-400 - 410 + 3 * (400 + 405)) / 8
    assert target_x == pytest.approx(east, abs=1e-3)
    everyone = _view([[0, 0, 80]], users, [True] * 4)
    assert 250.0 * closed.act(np.zeros(1), everyone)[0] == pytest.approx(-1.25, abs=1e-3)
