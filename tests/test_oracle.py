"""The perfect-information and blind placements (sparsepilot.evaluation.oracle)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from sparsepilot.evaluation import oracle

THR = -90.0


def _rss(covers: np.ndarray) -> np.ndarray:
    """RSS [dBm] that covers exactly where ``covers`` is True."""
    return np.where(covers, -80.0, -100.0)


def _best_subset(covers: np.ndarray, base: np.ndarray, m: int) -> float:
    return max(
        oracle.coverage_of(s, covers, base) for s in itertools.combinations(range(len(covers)), m)
    )


def _best_assignment(covers: np.ndarray, base: np.ndarray, reach: np.ndarray) -> float:
    options = [np.flatnonzero(r) for r in reach]
    return max(oracle.coverage_of(pick, covers, base) for pick in itertools.product(*options))


def test_coverage_matrix_and_base_use_the_threshold_inclusively():
    rss = np.array([[-90.0, -90.1, -50.0]])
    assert oracle.coverage_matrix(rss, THR).tolist() == [[True, False, True]]
    bs = np.array([[-95.0, -89.0, -140.0], [-90.0, -140.0, -140.0]])
    assert oracle.base_coverage(bs, 3, THR).tolist() == [True, True, False]
    assert oracle.base_coverage(np.zeros((0, 3)), 3, THR).tolist() == [False] * 3
    assert oracle.base_coverage(None, 2, THR).tolist() == [False, False]


def test_greedy_is_exact_on_a_hand_instance():
    # 6 users; the BSs cover user 5. Candidate 0 covers {0,1,2}, 1 {2,3}, 2 {3,4}, 3 {0}.
    covers = np.zeros((4, 6), bool)
    for c, users in enumerate([(0, 1, 2), (2, 3), (3, 4), (0,)]):
        covers[c, list(users)] = True
    bs = _rss(np.array([[False] * 5 + [True]]))
    placement = oracle.greedy_placement(_rss(covers), bs, THR, m=2)
    assert placement.indices.tolist() == [0, 2]
    assert placement.coverage == 1.0 == _best_subset(covers, np.eye(6, dtype=bool)[5], 2)
    assert np.allclose(placement.gains, [3 / 6, 2 / 6])


def test_greedy_breaks_ties_by_the_lowest_index():
    covers = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0, 0]], bool)
    indices, gains = oracle.greedy_cover(covers, np.zeros(3, bool), 3)
    assert indices.tolist() == [0, 1, 2]
    # A full cover leaves zero-gain choices, still distinct and lowest first.
    indices, gains = oracle.greedy_cover(covers, np.ones(3, bool), 2)
    assert indices.tolist() == [0, 1] and gains.tolist() == [0.0, 0.0]


@pytest.mark.parametrize("seed", range(40))
def test_greedy_against_brute_force(seed):
    rng = np.random.default_rng(seed)
    n_c, n_u, m = rng.integers(4, 9), rng.integers(5, 20), rng.integers(1, 4)
    covers = rng.random((n_c, n_u)) < rng.uniform(0.1, 0.5)
    base = rng.random(n_u) < 0.2
    indices, _ = oracle.greedy_cover(covers, base, m)
    assert len(set(indices.tolist())) == m
    got, best, floor = (
        oracle.coverage_of(indices, covers, base),
        _best_subset(covers, base, m),
        base.mean(),
    )
    assert got <= best + 1e-12
    assert got - floor >= (1 - 1 / np.e) * (best - floor) - 1e-12


def test_weighted_cover_equals_the_mean_of_episodes():
    rng = np.random.default_rng(3)
    covers = [rng.random((6, k)) < 0.3 for k in (4, 7, 9)]  # unequal episodes
    bases = [rng.random(k) < 0.2 for k in (4, 7, 9)]
    placement = oracle.fixed_placement(covers, bases, m=2)
    assert placement.coverage == pytest.approx(
        oracle.mean_coverage_of(placement.indices, covers, bases)
    )
    assert placement.gains.sum() == pytest.approx(
        placement.coverage - np.mean([b.mean() for b in bases])
    )


def test_fixed_placement_maximises_mean_coverage_on_a_toy_set():
    # Two episodes of 4 users. Candidate 0 is best in episode A only, 1 in B only;
    # candidate 2 is good in both and is the best single fixed position.
    a = np.array([[1, 1, 1, 0], [0, 0, 0, 0], [1, 1, 0, 0], [0, 0, 0, 1]], bool)
    b = np.array([[0, 0, 0, 0], [1, 1, 1, 0], [1, 1, 0, 0], [0, 0, 0, 1]], bool)
    bases = [np.zeros(4, bool)] * 2
    one = oracle.fixed_placement([a, b], bases, m=1)
    assert one.indices.tolist() == [2] and one.coverage == pytest.approx(0.5)
    for m in (1, 2, 3):
        placement = oracle.fixed_placement([a, b], bases, m)
        best = max(
            oracle.mean_coverage_of(s, [a, b], bases) for s in itertools.combinations(range(4), m)
        )
        if m < 3:  # greedy is optimal here
            assert placement.coverage == pytest.approx(best)
        else:  # {2, 3, 0} = 7/8 against {0, 1, 3} = 1: greedy, within its guarantee
            assert placement.indices.tolist() == [2, 3, 0]
            assert best == 1.0 and placement.coverage == pytest.approx(7 / 8)
            assert placement.coverage >= (1 - 1 / np.e) * best
    # Only the allowed candidates are used.
    allowed = np.array([True, True, False, False])
    assert oracle.fixed_placement([a, b], bases, 1, allowed).indices.tolist() == [0]


@pytest.mark.parametrize("seed", range(20))
def test_fixed_placement_is_within_the_greedy_bound_of_brute_force(seed):
    rng = np.random.default_rng(100 + seed)
    covers = [rng.random((7, 10)) < 0.3 for _ in range(3)]
    bases = [rng.random(10) < 0.2 for _ in range(3)]
    placement = oracle.fixed_placement(covers, bases, 3)
    floor = np.mean([b.mean() for b in bases])
    best = max(
        oracle.mean_coverage_of(s, covers, bases) for s in itertools.combinations(range(7), 3)
    )
    assert placement.coverage <= best + 1e-12
    assert placement.coverage - floor >= (1 - 1 / np.e) * (best - floor) - 1e-12


def test_reachability_by_hand():
    # T = 2 steps of 100 m (per axis) and 10 m vertically: a box of 200 m x 200 m x 20 m.
    candidates = np.array(
        [
            [200.0, 200.0, 60.0],  # corner of the box: reachable (per-axis limits)
            [200.1, 0.0, 60.0],  # just beyond in x
            [0.0, -200.0, 80.0],  # 20 m up: reachable
            [0.0, 0.0, 81.0],  # 21 m up: not
            [0.0, 0.0, 45.0],  # within 20 m but below the altitude range
            [-100.0, 100.0, 50.0],  # reachable, on the range's lower end
        ]
    )
    start = np.array([0.0, 0.0, 60.0])
    got = oracle.reachable(candidates, start, 2, 100.0, 10.0, (50.0, 220.0))
    assert got.tolist() == [True, False, True, False, False, True]
    two = oracle.reachable(
        candidates, np.array([start, [300.0, 0.0, 60.0]]), 2, 100.0, 10.0, (50.0, 220.0)
    )
    assert two.shape == (2, 6) and two[1].tolist() == [True, True, False, False, False, False]
    # Slack shrinks the box; reachable from all = reachable from each.
    slack = oracle.reachable(candidates, start, 2, 100.0, 10.0, (50.0, 220.0), (60.0, 0.0))
    assert slack.tolist() == [False, False, False, False, False, True]
    both = oracle.reachable_from_all(
        candidates, np.array([start, [300.0, 0.0, 60.0]]), 2, 100.0, 10.0, (50.0, 220.0)
    )
    assert both.tolist() == [True, False, False, False, False, False]


def test_greedy_assignment_respects_each_uavs_reach():
    covers = np.array([[1, 1, 1, 0, 0], [0, 0, 0, 1, 1], [1, 1, 0, 0, 0], [0, 0, 1, 1, 0]], bool)
    base = np.zeros(5, bool)
    # UAV 0 reaches only candidate 1 or 3; UAV 1 reaches 0, 2.
    reach = np.array([[False, True, False, True], [True, False, True, False]])
    indices, gains = oracle.greedy_assignment(covers, base, reach)
    assert indices.tolist() == [1, 0]  # candidate 0 first (to UAV 1), then 1 to UAV 0
    assert oracle.coverage_of(indices, covers, base) == 1.0
    # One reach for all: the same as the plain greedy.
    same = np.ones((2, 4), bool)
    assert sorted(oracle.greedy_assignment(covers, base, same)[0].tolist()) == sorted(
        oracle.greedy_cover(covers, base, 2)[0].tolist()
    )
    # A UAV that reaches nothing gets -1 and adds nothing.
    none = np.array([[True, False, False, False], [False] * 4])
    indices, _ = oracle.greedy_assignment(covers, base, none)
    assert indices.tolist() == [0, -1]
    placement = oracle.reachable_placement(_rss(covers), None, THR, none)
    assert placement.coverage == pytest.approx(3 / 5)


@pytest.mark.parametrize("seed", range(20))
def test_greedy_assignment_against_brute_force(seed):
    rng = np.random.default_rng(200 + seed)
    covers = rng.random((7, 12)) < 0.3
    base = rng.random(12) < 0.2
    reach = rng.random((3, 7)) < 0.6
    reach[np.arange(3), rng.integers(0, 7, 3)] = True  # each reaches something
    indices, _ = oracle.greedy_assignment(covers, base, reach)
    # Each UAV holds a candidate it reaches, all distinct; -1 only when what it reaches
    # was taken by others.
    for i, c in enumerate(indices):
        assert reach[i, c] if c >= 0 else set(np.flatnonzero(reach[i])) <= set(indices)
    picked = indices[indices >= 0]
    assert len(set(picked.tolist())) == len(picked)
    swapped = oracle.improve_by_swaps(covers, base, indices, allowed=reach)
    for i, c in enumerate(swapped):
        assert (c == indices[i] == -1) or reach[i, c]
    assert (
        oracle.coverage_of(indices, covers, base) - 1e-12
        <= oracle.coverage_of(swapped, covers, base)
        <= _best_assignment(covers, base, reach) + 1e-12
    )
    got, best, floor = (
        oracle.coverage_of(indices, covers, base),
        _best_assignment(covers, base, reach),
        base.mean(),
    )
    assert got <= best + 1e-12
    assert got - floor >= 0.5 * (best - floor) - 1e-12  # partition matroid: 1/2


def test_determinism():
    rng = np.random.default_rng(7)
    rss = rng.normal(-90, 8, size=(30, 50))
    bs = rng.normal(-100, 8, size=(2, 50))
    first = oracle.greedy_placement(rss, bs, THR, 5)
    again = oracle.greedy_placement(rss.copy(), bs.copy(), THR, 5)
    assert first.indices.tolist() == again.indices.tolist()
    assert first.coverage == again.coverage
    covers = [oracle.coverage_matrix(rng.normal(-90, 8, size=(30, 40)), THR) for _ in range(4)]
    bases = [np.zeros(40, bool)] * 4
    assert (
        oracle.fixed_placement(covers, bases, 5).indices.tolist()
        == oracle.fixed_placement([c.copy() for c in covers], bases, 5).indices.tolist()
    )


@pytest.mark.parametrize("seed", range(20))
def test_exact_cover_and_swaps_against_brute_force(seed):
    rng = np.random.default_rng(300 + seed)
    n_c, n_u, m = rng.integers(4, 10), rng.integers(5, 25), rng.integers(1, 4)
    covers = rng.random((n_c, n_u)) < rng.uniform(0.1, 0.5)
    base = rng.random(n_u) < 0.2
    best = _best_subset(covers, base, m)
    indices, upper, optimal = oracle.exact_cover(covers, base, m)
    assert optimal and len(indices) <= m
    assert oracle.coverage_of(indices, covers, base) == pytest.approx(best)
    assert upper == pytest.approx(best)
    greedy = oracle.greedy_cover(covers, base, m)[0]
    swapped = oracle.improve_by_swaps(covers, base, greedy)
    assert (
        oracle.coverage_of(greedy, covers, base) - 1e-12
        <= oracle.coverage_of(swapped, covers, base)
        <= best + 1e-12
    )
    assert len(set(swapped.tolist())) == len(swapped) == m


@pytest.mark.parametrize("seed", range(15))
def test_exact_assignment_against_brute_force(seed):
    rng = np.random.default_rng(400 + seed)
    covers = rng.random((7, 12)) < 0.3
    base = rng.random(12) < 0.2
    reach = rng.random((3, 7)) < 0.5
    reach[np.arange(3), rng.integers(0, 7, 3)] = True
    indices, upper, optimal = oracle.exact_assignment(covers, base, reach)
    assert optimal and all(reach[i, c] for i, c in enumerate(indices))
    best = _best_assignment(covers, base, reach)
    assert oracle.coverage_of(indices, covers, base) == pytest.approx(best)
    assert upper == pytest.approx(best)


def test_exact_assignment_leaves_a_uav_without_reach_out():
    covers = np.array([[1, 1, 0], [0, 1, 1]], bool)
    reach = np.array([[False, True], [False, False]])
    indices, upper, optimal = oracle.exact_assignment(covers, np.zeros(3, bool), reach)
    assert indices.tolist() == [1, -1] and optimal and upper == pytest.approx(2 / 3)
    # Nothing left to cover: any choice, at the BSs' coverage.
    indices, upper, _ = oracle.exact_cover(covers, np.ones(3, bool), 1)
    assert len(indices) == 1 and upper == 1.0


def test_swaps_reach_the_toy_optimum_greedy_misses():
    a = np.array([[1, 1, 1, 0], [0, 0, 0, 0], [1, 1, 0, 0], [0, 0, 0, 1]], bool)
    b = np.array([[0, 0, 0, 0], [1, 1, 1, 0], [1, 1, 0, 0], [0, 0, 0, 1]], bool)
    bases = [np.zeros(4, bool)] * 2
    placement = oracle.fixed_placement([a, b], bases, 3, swaps=True)
    assert sorted(placement.indices.tolist()) == [0, 1, 3]
    assert placement.coverage == pytest.approx(1.0)
    assert placement.gains.sum() == pytest.approx(1.0)
