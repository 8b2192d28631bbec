"""Perfect-information and blind placements: what a belief can be worth.

Coverage in the twin is the share of users whose best RSS over the UAVs and the BSs is at
least the threshold tau. For fixed users and BSs it is a monotone submodular function of
the set of UAV positions (a weighted set cover), so the greedy choice (add, M times, the
candidate that covers the most users still uncovered) reaches at least ``1 - 1/e`` of the
best M-subset (Nemhauser, Wolsey and Fisher, 1978). This module holds the pure functions
(numpy only; every input passed as a value) that

- choose M positions greedily for one episode with the true users and the hidden maps
  (:func:`greedy_placement`: the per-episode oracle);
- do the same when each UAV may only take the candidates it can reach from its start in T
  steps (:func:`reachable`, :func:`greedy_assignment`; a partition-matroid constraint, for
  which greedy guarantees 1/2 of the best);
- choose one fixed set of M positions, the same in every episode, for the best MEAN
  coverage over a set of training episodes (:func:`fixed_placement`: the best blind
  deployment), optionally among the candidates reachable from every start
  (:func:`reachable_from_all`).

Ties are broken deterministically: among equal gains the lowest candidate index wins (and
for an assignment, then the lowest UAV index), so the same inputs give the same answer.

Shapes: ``n_c`` candidates, ``N_u`` users, ``n_bs`` BSs, ``M`` UAVs, ``E`` episodes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Placement",
    "coverage_matrix",
    "base_coverage",
    "coverage_of",
    "as_float_covers",
    "greedy_cover",
    "greedy_placement",
    "reachable",
    "reachable_from_all",
    "greedy_assignment",
    "reachable_placement",
    "fixed_placement",
    "mean_coverage_of",
    "sequential_gains",
    "improve_by_swaps",
    "exact_cover",
    "exact_assignment",
]

#: Gains within this of the best count as tied (the weights of a mean are floats).
_TIE = 1e-12


@dataclass(frozen=True)
class Placement:
    """A chosen set of candidate positions.

    Attributes
    ----------
    indices
        ``[M]`` candidate indices, in the order greedy chose them (for an assignment, entry
        i is UAV i's candidate; -1 where UAV i can reach none).
    coverage
        The share of users covered by the BSs and the chosen UAVs (for a fixed placement,
        the mean over the episodes it was chosen on).
    gains
        ``[M]`` what each choice added to ``coverage``, in the order of choice.
    """

    indices: np.ndarray
    coverage: float
    gains: np.ndarray


def coverage_matrix(uav_rss_dbm: np.ndarray, threshold_dbm: float) -> np.ndarray:
    """Which user each candidate covers on its own.

    Parameters
    ----------
    uav_rss_dbm
        ``[n_c, N_u]`` RSS of a UAV at each candidate position at each user [dBm].
    threshold_dbm
        The coverage threshold tau [dBm] (covered: RSS >= tau).

    Returns
    -------
    ``[n_c, N_u]`` bool.
    """
    return np.asarray(uav_rss_dbm, float) >= threshold_dbm


def base_coverage(bs_rss_dbm: np.ndarray | None, n_users: int, threshold_dbm: float) -> np.ndarray:
    """The users the BSs alone cover.

    Parameters
    ----------
    bs_rss_dbm
        ``[n_bs, N_u]`` RSS of each BS at each user [dBm]; ``n_bs`` may be 0 (or None).
    n_users
        N_u.
    threshold_dbm
        tau [dBm].

    Returns
    -------
    ``[N_u]`` bool.
    """
    if bs_rss_dbm is None:
        return np.zeros(n_users, bool)
    bs = np.asarray(bs_rss_dbm, float).reshape(-1, n_users)
    return np.any(bs >= threshold_dbm, axis=0)


def coverage_of(indices: Sequence[int] | np.ndarray, covers: np.ndarray, base: np.ndarray) -> float:
    """The share of users covered by the BSs (``base``) and the candidates ``indices``.

    Parameters
    ----------
    indices
        Candidate indices; negative entries (a UAV without a position) are ignored.
    covers
        ``[n_c, N_u]`` bool, :func:`coverage_matrix`.
    base
        ``[N_u]`` bool, :func:`base_coverage`.
    """
    chosen = [int(i) for i in indices if int(i) >= 0]
    covered = np.asarray(base, bool).copy()
    if chosen:
        covered |= np.any(np.asarray(covers, bool)[chosen], axis=0)
    return float(covered.mean()) if len(covered) else 0.0


def _first_best(gains: np.ndarray) -> int:
    """The lowest index whose gain is within ``_TIE`` of the largest."""
    return int(np.flatnonzero(gains >= gains.max() - _TIE)[0])


def _gains(
    covers: np.ndarray, uncovered: np.ndarray, weights: np.ndarray | None, rows: int = 2048
) -> np.ndarray:
    """``[n_c]`` weighted count of the uncovered items each candidate covers, by blocks of
    rows (a large stacked matrix is never copied whole). Unit weights count exactly (an
    integer, then divided by N), so ties between equal counts are exact. ``covers`` as a
    0/1 float matrix (:func:`as_float_covers`) takes one matrix-vector product instead."""
    n_c, n = covers.shape
    if covers.dtype.kind == "f":
        w_all = np.full(n, 1.0 / max(n, 1)) if weights is None else np.asarray(weights, float)
        return np.asarray(covers @ np.where(uncovered, w_all, 0.0).astype(covers.dtype), float)
    out = np.empty(n_c)
    w = None if weights is None else np.asarray(weights, float)[uncovered]
    for lo in range(0, n_c, rows):
        block = covers[lo : lo + rows][:, uncovered]
        out[lo : lo + rows] = (
            np.count_nonzero(block, axis=1) / max(n, 1)
            if w is None
            else block.astype(np.float64) @ w
        )
    return out


def as_float_covers(covers: np.ndarray) -> np.ndarray:
    """``covers`` as a 0/1 float32 matrix: the weighted gains of :func:`greedy_assignment`
    and :func:`improve_by_swaps` then take one product per round (4 bytes an entry)."""
    return np.asarray(covers, bool).astype(np.float32)


def greedy_cover(
    covers: np.ndarray,
    base: np.ndarray,
    m: int,
    weights: np.ndarray | None = None,
    allowed: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Greedy maximum weighted coverage: ``m`` distinct candidates, each the best next one.

    Parameters
    ----------
    covers
        ``[n_c, N]`` bool: which of N items (users; for a fixed placement, the users of all
        episodes side by side) each candidate covers.
    base
        ``[N]`` bool: items covered whatever is chosen (the BSs).
    m
        How many candidates to choose (at most the allowed ones).
    weights
        ``[N]`` item weights (default 1 / N each: the covered share).
    allowed
        ``[n_c]`` bool: the candidates that may be chosen (default all).

    Returns
    -------
    indices, gains
        ``[m]`` chosen candidates in the order of choice, and ``[m]`` the weighted coverage
        each added. Once nothing uncovered is left, zero-gain choices follow (lowest
        allowed index first).
    """
    covers = np.asarray(covers, bool)
    n_c, n = covers.shape
    open_ = np.ones(n_c, bool) if allowed is None else np.asarray(allowed, bool).copy()
    covered = np.asarray(base, bool).copy()
    indices, gains = [], []
    for _ in range(min(m, int(open_.sum()))):
        gain = _gains(covers, ~covered, weights)
        gain[~open_] = -np.inf
        best = _first_best(gain)
        indices.append(best)
        gains.append(float(gain[best]))
        open_[best] = False
        covered |= covers[best]
    return np.array(indices, np.int64), np.array(gains)


def greedy_placement(
    uav_rss_dbm: np.ndarray, bs_rss_dbm: np.ndarray | None, threshold_dbm: float, m: int = 5
) -> Placement:
    """The per-episode oracle: ``m`` positions chosen greedily with the true users and maps.

    Parameters
    ----------
    uav_rss_dbm
        ``[n_c, N_u]`` RSS of a UAV at each candidate at each user [dBm].
    bs_rss_dbm
        ``[n_bs, N_u]`` RSS of the BSs at the users [dBm] (``n_bs`` may be 0).
    threshold_dbm
        tau [dBm].
    m
        Number of UAVs M.

    Returns
    -------
    :class:`Placement`, within ``1 - 1/e`` of the best M-subset's coverage gain over the
    BSs (and exact whenever greedy happens to be optimal).
    """
    covers = coverage_matrix(uav_rss_dbm, threshold_dbm)
    base = base_coverage(bs_rss_dbm, covers.shape[1], threshold_dbm)
    indices, gains = greedy_cover(covers, base, m)
    return Placement(indices, coverage_of(indices, covers, base), gains)


def reachable(
    candidates_m: np.ndarray,
    starts_m: np.ndarray,
    horizon: int,
    max_dxy_m: float,
    max_dz_m: float,
    z_range_m: tuple[float, float],
    slack_m: tuple[float, float] = (0.0, 0.0),
) -> np.ndarray:
    """Which candidates each start can reach in ``horizon`` steps.

    The environment moves a UAV by at most ``max_dxy_m`` per horizontal axis and
    ``max_dz_m`` vertically per step, then clips it into the region and the altitude range;
    the set it can reach in T steps is therefore the box ``|x - x0|, |y - y0| <= T dxy``,
    ``|z - z0| <= T dz`` (clipping into a convex region never cuts a path to a point inside
    it). A candidate outside ``z_range_m`` is never reachable.

    Parameters
    ----------
    candidates_m
        ``[n_c, 3]`` candidate positions (local ENU) [m].
    starts_m
        ``[k, 3]`` (or ``[3]``) start positions [m].
    horizon
        T [steps].
    max_dxy_m, max_dz_m
        Per-step limits [m].
    z_range_m
        ``(low, high)`` allowed altitudes [m].
    slack_m
        ``(horizontal, vertical)`` [m] taken off the reach: a candidate must be reachable
        from every point within this per-axis distance of the start (e.g. the depot's
        spread, when ``starts_m`` are depot centres).

    Returns
    -------
    ``[k, n_c]`` bool (``[n_c]`` for a single start of shape ``[3]``).
    """
    c = np.asarray(candidates_m, float).reshape(-1, 3)
    s = np.asarray(starts_m, float)
    single = s.ndim == 1
    s = s.reshape(-1, 3)
    reach_xy = horizon * max_dxy_m - slack_m[0]
    reach_z = horizon * max_dz_m - slack_m[1]
    d = np.abs(c[None, :, :] - s[:, None, :])  # [k, n_c, 3]
    ok = (d[..., 0] <= reach_xy) & (d[..., 1] <= reach_xy) & (d[..., 2] <= reach_z)
    ok &= ((c[:, 2] >= z_range_m[0]) & (c[:, 2] <= z_range_m[1]))[None, :]
    return ok[0] if single else ok


def reachable_from_all(
    candidates_m: np.ndarray,
    starts_m: np.ndarray,
    horizon: int,
    max_dxy_m: float,
    max_dz_m: float,
    z_range_m: tuple[float, float],
    slack_m: tuple[float, float] = (0.0, 0.0),
) -> np.ndarray:
    """The candidates reachable from every one of ``starts_m`` (``[k, 3]``) [m]: those a
    fixed deployment may use whatever the start. See :func:`reachable`. Returns ``[n_c]``
    bool."""
    return np.all(
        reachable(
            candidates_m,
            np.asarray(starts_m, float).reshape(-1, 3),
            horizon,
            max_dxy_m,
            max_dz_m,
            z_range_m,
            slack_m,
        ),
        axis=0,
    )


def greedy_assignment(
    covers: np.ndarray, base: np.ndarray, reach: np.ndarray, weights: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Greedy positions for UAVs that each have their own reachable candidates.

    At every round, among the UAVs without a position and the candidates each can reach
    (not yet taken), the (UAV, candidate) pair that covers the most uncovered users is
    assigned; ties go to the lowest candidate index, then the lowest UAV index. Coverage
    under one-position-per-UAV is a partition matroid: greedy reaches at least 1/2 of the
    best assignment (Fisher, Nemhauser and Wolsey, 1978), and when every UAV reaches the
    same candidates it is :func:`greedy_cover`.

    Parameters
    ----------
    covers
        ``[n_c, N_u]`` bool, :func:`coverage_matrix`.
    base
        ``[N_u]`` bool, :func:`base_coverage`.
    reach
        ``[M, n_c]`` bool: the candidates UAV i can reach (:func:`reachable`).
    weights
        ``[N_u]`` each item's weight (e.g. expected users at a point); default: each user
        counts ``1 / N_u``.

    Returns
    -------
    indices, gains
        ``[M]`` UAV i's candidate (-1 where it reaches none), and ``[M]`` the covered
        (weighted) share each assignment added, in the order of assignment.
    """
    covers = covers if covers.dtype.kind == "f" else np.asarray(covers, bool)
    reach = np.asarray(reach, bool).copy()
    m = reach.shape[0]
    covered = np.asarray(base, bool).copy()
    indices = np.full(m, -1, np.int64)
    gains = []
    for _ in range(m):
        free = indices < 0
        usable = reach & free[:, None]
        if not usable.any():
            break
        gain = _gains(covers, ~covered, weights)  # [n_c]
        # The best candidate some free UAV can reach; then the lowest such UAV.
        gain[~usable.any(axis=0)] = -np.inf
        best = _first_best(gain)
        uav = int(np.flatnonzero(usable[:, best])[0])
        indices[uav] = best
        gains.append(float(gain[best]))
        reach[:, best] = False
        covered |= covers[best] > 0
    return indices, np.array(gains)


def reachable_placement(
    uav_rss_dbm: np.ndarray, bs_rss_dbm: np.ndarray | None, threshold_dbm: float, reach: np.ndarray
) -> Placement:
    """The per-episode oracle held to the movement limits: :func:`greedy_assignment` on
    the hidden RSS (``uav_rss_dbm`` ``[n_c, N_u]``, ``bs_rss_dbm`` ``[n_bs, N_u]`` [dBm])
    with ``reach`` ``[M, n_c]`` bool from each UAV's start."""
    covers = coverage_matrix(uav_rss_dbm, threshold_dbm)
    base = base_coverage(bs_rss_dbm, covers.shape[1], threshold_dbm)
    indices, gains = greedy_assignment(covers, base, reach)
    return Placement(indices, coverage_of(indices, covers, base), gains)


def _stack(
    covers_per_episode: Sequence[np.ndarray], base_per_episode: Sequence[np.ndarray]
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Episodes side by side: ``[n_c, sum N_u]``, ``[sum N_u]``, and weights that make a
    weighted count the mean of the episodes' covered shares (None when every episode has
    as many users: the plain share is then that mean)."""
    covers = np.concatenate([np.asarray(c, bool) for c in covers_per_episode], axis=1)
    base = np.concatenate([np.asarray(b, bool) for b in base_per_episode])
    sizes = [len(b) for b in base_per_episode]
    if len(set(sizes)) == 1:  # equal episodes: the mean share is the stacked share
        return covers, base, None
    weights = np.concatenate([np.full(k, 1.0 / (len(sizes) * k)) for k in sizes])
    return covers, base, weights


def mean_coverage_of(
    indices: Sequence[int] | np.ndarray,
    covers_per_episode: Sequence[np.ndarray],
    base_per_episode: Sequence[np.ndarray],
) -> float:
    """Mean over episodes of :func:`coverage_of` for one fixed set of candidates."""
    return float(
        np.mean([coverage_of(indices, c, b) for c, b in zip(covers_per_episode, base_per_episode)])
    )


def fixed_placement(
    covers_per_episode: Sequence[np.ndarray],
    base_per_episode: Sequence[np.ndarray],
    m: int = 5,
    allowed: np.ndarray | None = None,
    swaps: bool = False,
) -> Placement:
    """The best blind deployment: one set of ``m`` candidates for every episode, chosen
    greedily for the MEAN coverage over the given (training) episodes.

    The mean of monotone submodular functions is monotone submodular, so greedy is within
    ``1 - 1/e`` of the best fixed set on these episodes.

    Parameters
    ----------
    covers_per_episode
        E arrays ``[n_c, N_u,e]`` bool (:func:`coverage_matrix` of each episode's users;
        the same candidates, in the same order, in every one).
    base_per_episode
        E arrays ``[N_u,e]`` bool: each episode's users the BSs cover.
    m
        Number of UAVs M.
    allowed
        ``[n_c]`` bool: the candidates a fixed deployment may use (e.g.
        :func:`reachable_from_all`); default all.
    swaps
        Improve the greedy set by single swaps (:func:`improve_by_swaps`) until none
        raises the mean coverage.

    Returns
    -------
    :class:`Placement` whose ``coverage`` is the mean over the training episodes (after
    swaps, ``gains`` are :func:`sequential_gains` of the final set).
    """
    covers, base, weights = _stack(covers_per_episode, base_per_episode)
    indices, gains = greedy_cover(covers, base, m, weights, allowed)
    if swaps:
        indices = improve_by_swaps(covers, base, indices, weights, allowed)
        gains = sequential_gains(covers, base, indices, weights)
    return Placement(
        indices, mean_coverage_of(indices, covers_per_episode, base_per_episode), gains
    )


def _weighted(covered: np.ndarray, weights: np.ndarray | None) -> float:
    return float(covered.mean() if weights is None else np.asarray(weights)[covered].sum())


def sequential_gains(
    covers: np.ndarray,
    base: np.ndarray,
    indices: Sequence[int] | np.ndarray,
    weights: np.ndarray | None = None,
) -> np.ndarray:
    """``[len(indices)]`` what each of ``indices`` adds to the weighted coverage, added in
    that order (as :func:`greedy_cover` reports its own choice)."""
    covers = np.asarray(covers, bool)
    covered = np.asarray(base, bool).copy()
    gains = []
    for i in indices:
        before = _weighted(covered, weights)
        covered |= covers[int(i)]
        gains.append(_weighted(covered, weights) - before)
    return np.array(gains)


def improve_by_swaps(
    covers: np.ndarray,
    base: np.ndarray,
    indices: Sequence[int] | np.ndarray,
    weights: np.ndarray | None = None,
    allowed: np.ndarray | None = None,
    max_rounds: int = 100,
) -> np.ndarray:
    """1-swap local search: each chosen candidate in turn is replaced by the best other one
    (lowest index among ties) whenever that raises the weighted coverage by more than a
    rounding error; rounds repeat until none does (or ``max_rounds``).

    Parameters
    ----------
    covers, weights
        As for :func:`greedy_cover`.
    base
        ``[N]`` bool, as for :func:`greedy_cover`.
    indices
        ``[m]`` the starting set (e.g. greedy's); -1 entries (a UAV without a position)
        stay as they are.
    allowed
        ``[n_c]`` bool: the candidates any slot may take; or ``[m, n_c]``: those slot k may
        take (an assignment's reach, :func:`reachable`); default all.

    Returns
    -------
    ``[m]`` the improved set, never worse than ``indices``, slot by slot in its order.
    """
    covers = covers if covers.dtype.kind == "f" else np.asarray(covers, bool)
    chosen = [int(i) for i in indices]
    open_ = (
        np.ones((len(chosen), len(covers)), bool)
        if allowed is None
        else np.broadcast_to(np.asarray(allowed, bool), (len(chosen), len(covers)))
    )
    base = np.asarray(base, bool)

    def value(subset):
        subset = [i for i in subset if i >= 0]
        covered = base | (np.any(covers[subset] > 0, axis=0) if subset else False)
        return covered, _weighted(covered, weights)

    current = value(chosen)[1]
    for _ in range(max_rounds):
        improved = False
        for k in range(len(chosen)):
            if chosen[k] < 0:
                continue
            rest = chosen[:k] + chosen[k + 1 :]
            covered, kept = value(rest)
            gain = _gains(covers, ~covered, weights)
            gain[~open_[k]] = -np.inf
            gain[[i for i in rest if i >= 0]] = -np.inf
            best = _first_best(gain)
            if kept + gain[best] > current + 1e-9:
                chosen[k], current, improved = best, kept + gain[best], True
        if not improved:
            break
    return np.array(chosen, np.int64)


def _undominated(sub: np.ndarray, rows: int = 1024) -> np.ndarray:
    """``[k]`` bool: the distinct covers ``sub`` ``[k, u]`` that no other one contains
    strictly. Replacing a dominated candidate by its dominator never lowers coverage, so
    the optimum over the rest is the optimum (and a group needing more than the rest
    takes them all: the others would add nothing)."""
    f = sub.astype(np.float32)  # exact for counts below 2**24
    size = f.sum(axis=1)
    keep = np.ones(len(sub), bool)
    for lo in range(0, len(sub), rows):
        inter = f[lo : lo + rows] @ f.T  # [b, k] shared users
        mine = size[lo : lo + rows, None]
        keep[lo : lo + rows] = ~np.any((inter >= mine - 0.5) & (size[None, :] > mine), axis=1)
    return keep


def _milp_cover(
    covers: np.ndarray,
    base: np.ndarray,
    groups: list[tuple[np.ndarray, int]],
    weights: np.ndarray | None,
    time_limit_s: float | None,
) -> tuple[np.ndarray, np.ndarray, bool, float]:
    """Maximum weighted coverage with one cardinality per group of candidates, exactly.

    ``groups``: list of (candidate indices, how many of them to take). Variables: x_j
    binary per (group, candidate) and y_u in [0, 1] per user not covered by ``base`` that
    some candidate covers; maximise sum w_u y_u subject to y_u <= sum_j covers_ju x_j and
    sum_{j in g} x_j = k_g. Within a group, candidates with the same cover of those users
    are merged first (the lowest index kept) and those whose cover another's strictly
    contains are dropped (:func:`_undominated`): neither changes the optimum.
    """
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import csr_matrix, hstack, identity, vstack

    covers = np.asarray(covers, bool)
    n = covers.shape[1]
    w_all = np.full(n, 1.0 / max(n, 1)) if weights is None else np.asarray(weights, float)
    users = ~np.asarray(base, bool) & covers.any(axis=0)
    w = w_all[users]
    floor = _weighted(np.asarray(base, bool), weights)
    if not users.any():  # nothing left to cover: any choice is optimal
        picks = [np.asarray(c, np.int64)[:cap] for c, cap in groups]
        return (
            np.concatenate(picks),
            np.concatenate([np.full(len(c), g) for g, c in enumerate(picks)]),
            True,
            floor,
        )
    columns: list[np.ndarray] = []
    owners: list[np.ndarray] = []
    counts: list[int] = []
    for g, (candidates, cap) in enumerate(groups):
        candidates = np.asarray(candidates, np.int64)
        keep = candidates
        if len(candidates):
            sub = covers[candidates][:, users]
            _, first = np.unique(np.packbits(sub, axis=1), axis=0, return_index=True)
            first = np.sort(first)
            keep = candidates[first[_undominated(sub[first])]]
        columns.append(keep)
        owners.append(np.full(len(keep), g))
        counts.append(min(cap, len(keep)))
    cand, owner = np.concatenate(columns), np.concatenate(owners)
    k, u = len(cand), int(users.sum())
    a = csr_matrix(covers[cand][:, users].T.astype(float))  # [u, k]
    link = hstack([-a, identity(u, format="csr")])  # y_u - sum_j a_uj x_j <= 0
    member = csr_matrix((np.ones(k), (owner, np.arange(k))), shape=(len(groups), k))
    caps = np.array(counts, float)
    pick = hstack([member, csr_matrix((len(groups), u))])
    constraints = [
        LinearConstraint(
            vstack([link, pick]).tocsr(),
            np.concatenate([np.full(u, -np.inf), caps]),
            np.concatenate([np.zeros(u), caps]),
        )
    ]
    objective = np.concatenate([np.zeros(k), -w])
    integrality = np.concatenate([np.ones(k), np.zeros(u)])
    options = {} if time_limit_s is None else {"time_limit": time_limit_s}
    res = milp(
        objective,
        constraints=constraints,
        integrality=integrality,
        bounds=Bounds(0.0, 1.0),
        options=options,
    )
    if res.x is None:
        raise RuntimeError(f"the coverage MILP found no solution: {res.message}")
    chosen = np.round(res.x[:k]) > 0.5
    bound = getattr(res, "mip_dual_bound", None)
    upper = floor - bound if bound is not None and np.isfinite(bound) else floor - res.fun
    return cand[chosen], owner[chosen], bool(res.status == 0), float(min(upper, 1.0))


def exact_cover(
    covers: np.ndarray,
    base: np.ndarray,
    m: int,
    weights: np.ndarray | None = None,
    allowed: np.ndarray | None = None,
    time_limit_s: float | None = None,
) -> tuple[np.ndarray, float, bool]:
    """The best ``m`` candidates for (weighted) coverage, by integer programming (HiGHS).

    Parameters
    ----------
    covers, base, weights, allowed
        As for :func:`greedy_cover`.
    m
        How many candidates.
    time_limit_s
        Solver time limit [s]; None: solve to optimality.

    Returns
    -------
    indices, upper, optimal
        ``[<= m]`` the best set found (fewer only when fewer distinct covers exist), an
        upper bound on the optimum (equal to the set's coverage when ``optimal``), and
        whether the solver proved optimality.
    """
    n_c = len(covers)
    open_ = np.ones(n_c, bool) if allowed is None else np.asarray(allowed, bool)
    indices, _, optimal, upper = _milp_cover(
        covers, base, [(np.flatnonzero(open_), m)], weights, time_limit_s
    )
    return np.sort(indices), upper, optimal


def exact_assignment(
    covers: np.ndarray, base: np.ndarray, reach: np.ndarray, time_limit_s: float | None = None
) -> tuple[np.ndarray, float, bool]:
    """The best assignment of one reachable candidate per UAV, by integer programming.

    Parameters
    ----------
    covers, base
        As for :func:`greedy_assignment`.
    reach
        ``[M, n_c]`` bool.
    time_limit_s
        Solver time limit [s]; None: solve to optimality.

    Returns
    -------
    indices, upper, optimal
        ``[M]`` UAV i's candidate (-1 where it reaches none), an upper bound on the best
        coverage, and whether optimality was proved.
    """
    reach = np.asarray(reach, bool)
    indices = np.full(len(reach), -1, np.int64)
    # The best m-subset of the union bounds every assignment; when the UAVs can be
    # matched to it one to one, it is the best assignment (found without the MILP's
    # symmetry between UAVs that reach nearly the same candidates).
    union, upper, optimal = exact_cover(
        covers,
        base,
        int(reach.any(axis=1).sum()),
        allowed=np.any(reach, axis=0),
        time_limit_s=time_limit_s,
    )
    matched = _match(reach[:, union])
    if optimal and (matched >= 0).sum() == len(union):
        indices[matched >= 0] = union[matched[matched >= 0]]
        for i in np.flatnonzero((indices < 0) & reach.any(axis=1)):
            indices[i] = np.flatnonzero(reach[i])[0]  # adds nothing, but a position
        return indices, upper, True
    chosen, owner, optimal, upper = _milp_cover(
        covers, base, [(np.flatnonzero(r), 1) for r in reach], None, time_limit_s
    )
    indices[owner] = chosen
    return indices, upper, optimal


def _match(reach: np.ndarray) -> np.ndarray:
    """``[M]`` a maximum matching of UAVs to the columns of ``reach`` ``[M, k]`` bool:
    the column UAV i takes, -1 for none."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import maximum_bipartite_matching

    if reach.size == 0:
        return np.full(len(reach), -1, np.int64)
    return np.asarray(
        maximum_bipartite_matching(csr_matrix(reach.astype(np.int8)), perm_type="column"), np.int64
    )
