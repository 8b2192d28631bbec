"""UCB probing, the other strategies and the belief map, against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sparsepilot.probing import (
    BeliefMap,
    EpsilonGreedyProbing,
    ProbingState,
    RandomProbing,
    UCBProbing,
    cell_of,
    occupied_cells,
    probe_users,
    report_cells,
    strategy_for,
    ucb_scores,
)


def test_cells_cover_the_closed_region():
    xy = np.array(
        [[-1000.0, -1000.0], [999.9, -1000.0], [1000.0, 1000.0], [0.0, 0.0], [-0.01, 199.0]]
    )
    # 200 m cells: (0,0), (9,0), (9,9) for the closed corner, (5,5), (4,5).
    assert cell_of(xy, 1000.0, 10).tolist() == [0, 9, 99, 55, 54]
    occupied = occupied_cells(np.array([3, 3, 7]), 10)
    assert occupied.sum() == 2 and occupied[3] and occupied[7]


def test_ucb_score_by_hand():
    state = ProbingState(np.array([0.0, 0.5, 0.2, 0.9]), np.array([0, 3, 1, 8]))
    # t = 0: log(2); n + 1 in the denominator.
    expected = [
        0.0 + math.sqrt(math.log(2) / 1),
        0.5 + math.sqrt(math.log(2) / 4),
        0.2 + math.sqrt(math.log(2) / 2),
        0.9 + math.sqrt(math.log(2) / 9),
    ]
    assert ucb_scores(state, 0, 1.0) == pytest.approx(expected)
    assert ucb_scores(state, 3, 2.0)[1] == pytest.approx(0.5 + 2 * math.sqrt(math.log(5) / 4))


def test_ucb_never_picks_empty_cells_and_breaks_ties_at_random():
    state = ProbingState.initial(6)  # all scores equal at the start
    occupied = np.array([False, True, False, True, True, True])
    draws = [
        UCBProbing(1.0).select(state, 0, occupied, 3, np.random.default_rng(s)).tolist()
        for s in range(400)
    ]
    assert all(len(set(d)) == 3 and set(d) <= {1, 3, 4, 5} for d in draws)
    # Uniform ties: each of the 4 occupied cells is in 3 of 4 draws; the old index rule
    # would never pick cell 5 and always pick cell 1.
    counts = np.bincount(np.concatenate(draws), minlength=6) / len(draws)
    assert counts[[0, 2]].tolist() == [0.0, 0.0]
    assert counts[[1, 3, 4, 5]] == pytest.approx(0.75, abs=0.07)
    # The same generator state, the same choice.
    assert (
        draws[7] == UCBProbing(1.0).select(state, 0, occupied, 3, np.random.default_rng(7)).tolist()
    )
    # Fewer occupied cells than K_c: all of them.
    few = np.array([False, False, True, False, False, False])
    assert UCBProbing().select(state, 0, few, 3, np.random.default_rng(0)).tolist() == [2]


def test_ucb_ties_only_among_equal_scores():
    # Cells 0 and 2 tie above cells 1 and 3 (which tie too): the top 2 are always {0, 2}
    # and the third pick is either of the lower pair.
    state = ProbingState(np.array([0.6, 0.2, 0.6, 0.2]), np.array([1, 1, 1, 1]))
    picks = [
        UCBProbing(1.0).select(state, 2, np.ones(4, bool), 3, np.random.default_rng(s)).tolist()
        for s in range(50)
    ]
    assert all(set(p[:2]) == {0, 2} for p in picks)
    assert {p[2] for p in picks} == {1, 3}


def test_ucb_prefers_bad_or_unexplored_cells():
    state = ProbingState(np.array([0.1, 0.8, 0.1, 0.1]), np.array([5, 5, 5, 0]))
    chosen = UCBProbing(1.0).select(state, 4, np.ones(4, bool), 2, np.random.default_rng(0))
    # Cell 3 (never probed) has 0.1 + sqrt(log 6) = 1.44; cell 1: 0.8 + sqrt(log 6 / 6).
    assert chosen.tolist() == [3, 1]


def test_state_update_is_the_running_mean():
    state = ProbingState(np.array([0.0, 0.6]), np.array([0, 2]))
    updated = state.update(np.array([0, 1]), np.array([0.3, 0.9]))
    assert updated.q.tolist() == pytest.approx([0.3, (2 * 0.6 + 0.9) / 3])
    assert updated.n.tolist() == [1, 3]
    assert state.n.tolist() == [0, 2]  # the old state is unchanged


def test_probe_users_draws_without_replacement_and_takes_all_of_small_cells():
    user_cells = np.array([4, 4, 4, 4, 7, 9, 9])
    rng = np.random.default_rng(3)
    chosen = probe_users(user_cells, np.array([4, 7, 9]), 2, rng)
    assert len(chosen[0]) == 2 and set(chosen[0]) <= {0, 1, 2, 3}
    assert len(set(chosen[0])) == 2
    assert chosen[1].tolist() == [4]  # one user: fewer than K_u
    assert chosen[2].tolist() == [5, 6]
    # Same seed, same draw.
    again = probe_users(user_cells, np.array([4, 7, 9]), 2, np.random.default_rng(3))
    assert [c.tolist() for c in again] == [c.tolist() for c in chosen]


def test_cell_report_by_hand():
    # tau = -90, D_max = 60, alpha = 0.7.
    report = report_cells(
        np.array([2, 5]), [np.array([-100.0, -80.0]), np.array([-170.0])], -90.0, 60.0, 0.7
    )
    assert report.outage.tolist() == [0.5, 1.0]
    # (10 / 60 + 0) / 2 and clip(80 / 60) = 1.
    assert report.deficiency.tolist() == pytest.approx([10 / 120, 1.0])
    assert report.badness.tolist() == pytest.approx([0.7 * 0.5 + 0.3 * 10 / 120, 1.0])
    assert report.measurements == 3
    # Exactly at the threshold counts as covered.
    at = report_cells(np.array([0]), [np.array([-90.0])], -90.0, 60.0, 0.7)
    assert at.outage[0] == 0.0 and at.deficiency[0] == 0.0


def test_belief_map_initial_and_update():
    belief = BeliefMap.initial(10, (0.5, 0.0, 1.0))
    array = belief.as_array()
    assert array.shape == (10, 10, 3)
    assert np.all(array[..., 0] == 0.5) and np.all(array[..., 1] == 0.0)
    assert np.all(array[..., 2] == 1.0)
    counts = np.zeros(100, np.int64)
    counts[[12, 45]] = [1, 3]
    updated = belief.update(
        np.array([12, 45]), np.array([1.0, 0.25]), np.array([0.4, 0.1]), counts, eta=1.0
    )
    grid = updated.as_array()
    assert grid[1, 2].tolist() == pytest.approx([1.0, 0.4, 1 / math.sqrt(2)])
    assert grid[4, 5].tolist() == pytest.approx([0.25, 0.1, 0.5])
    assert grid[0, 0].tolist() == pytest.approx([0.5, 0.0, 1.0])  # unprobed: unchanged
    half = belief.update(np.array([12]), np.array([1.0]), np.array([0.4]), counts, eta=0.5)
    assert half.outage[12] == pytest.approx(0.75) and half.deficiency[12] == pytest.approx(0.2)


def test_random_and_epsilon_greedy_probing():
    state = ProbingState(np.array([0.0, 0.9, 0.0, 0.5, 0.0]), np.zeros(5, np.int64))
    occupied = np.array([True, True, False, True, True])
    rng = np.random.default_rng(0)
    for _ in range(20):
        chosen = RandomProbing().select(state, 0, occupied, 3, rng)
        assert len(set(chosen.tolist())) == 3 and bool(occupied[chosen].all())
        assert 2 not in chosen
    greedy = EpsilonGreedyProbing(0.0).select(state, 0, occupied, 2, rng)
    assert greedy.tolist() == [1, 3]  # by estimated badness
    # Its ties (three cells at q = 0 for the third pick) are random too.
    thirds = {
        int(EpsilonGreedyProbing(0.0).select(state, 0, occupied, 3, np.random.default_rng(s))[2])
        for s in range(40)
    }
    assert thirds == {0, 4}
    explore = [
        EpsilonGreedyProbing(1.0).select(state, 0, occupied, 2, np.random.default_rng(s))
        for s in range(30)
    ]
    assert all(2 not in c for c in explore) and len({tuple(c) for c in explore}) > 3
    assert strategy_for("ucb", 1.0, 0.1).name == "ucb"
    with pytest.raises(ValueError, match="unknown probing strategy"):
        strategy_for("oracle", 1.0, 0.1)


def test_measurement_budget_of_an_episode():
    """K_c = 3 cells, K_u = 2 users, T = 5 steps: at most 30 reports."""
    rng = np.random.default_rng(1)
    user_cells = rng.integers(0, 100, size=150)
    occupied = occupied_cells(user_cells, 10)
    state, total = ProbingState.initial(100), 0
    for t in range(5):
        cells = UCBProbing().select(state, t, occupied, 3, rng)
        users = probe_users(user_cells, cells, 2, rng)
        report = report_cells(
            cells, [rng.normal(-90, 10, size=len(u)) for u in users], -90.0, 60.0, 0.7
        )
        state = state.update(cells, report.badness)
        total += report.measurements
    assert total <= 30 and state.n.sum() == 15
