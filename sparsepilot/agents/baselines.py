"""The paper's baselines behind one interface.

A policy maps the observation, and for the methods allowed to see it the privileged
:class:`NetworkView` (every user's position and coverage, the UAVs' positions), to an
action in ``[-1, 1]^(3M)``. What each method may use is fixed here by construction:
Static and Random use nothing, Greedy and Closed-loop the full per-user feedback of the
current step, Open-loop only where users are at the start.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, TypeVar, runtime_checkable

import numpy as np

from ..env.view import NetworkView

__all__ = [
    "Policy",
    "ReportReader",
    "StaticPolicy",
    "RandomPolicy",
    "GreedyPolicy",
    "OpenLoopPolicy",
    "ClosedLoopPolicy",
    "kmeans",
    "BASELINES",
]


_T = TypeVar("_T")


class Policy(Protocol):
    name: str

    def reset(self, rng: np.random.Generator, view: NetworkView) -> None: ...

    def act(self, observation: np.ndarray, view: NetworkView) -> np.ndarray: ...


@runtime_checkable
class ReportReader(Protocol):
    """A policy that reads the probes' reports (the ``info`` of ``reset`` and ``step``:
    ``probed_cells``, ``cell_reports``, ``reported_rss_dbm``) before each decision."""

    def observe(self, info: dict[str, Any]) -> None: ...


def _after_reset(value: _T | None) -> _T:
    """``value``, which ``reset()`` sets; a RuntimeError where a policy acts before it."""
    if value is None:
        raise RuntimeError("the policy acts before its reset()")
    return value


def _towards(view: NetworkView, targets_xy: np.ndarray) -> np.ndarray:
    """The action that moves each UAV horizontally towards its target, altitude kept."""
    step = (targets_xy - view.uavs[:, :2]) / view.limits[:2]
    action = np.column_stack([np.clip(step, -1.0, 1.0), np.zeros(len(view.uavs))])
    return action.ravel().astype(np.float32)


def kmeans(
    points: np.ndarray,
    k: int,
    rng: np.random.Generator,
    iterations: int = 20,
    weights: np.ndarray | None = None,
    init: np.ndarray | None = None,
) -> np.ndarray:  # [k, 2]
    """Lloyd's k-means (weighted if ``weights`` [n] are given) from ``init`` centres or
    k-means++ seeding; fewer points than k: points repeated."""
    if len(points) == 0:
        return np.zeros((k, 2))
    if len(points) <= k:
        return points[np.arange(k) % len(points)]
    w = np.ones(len(points)) if weights is None else np.asarray(weights, float)
    if init is not None:
        centres = np.asarray(init, float).copy()
    else:
        seeds = [points[rng.integers(len(points))]]
        for _ in range(1, k):
            d2 = w * np.min([np.sum((points - c) ** 2, axis=1) for c in seeds], axis=0)
            seeds.append(points[rng.choice(len(points), p=d2 / d2.sum())])
        centres = np.array(seeds)
    for _ in range(iterations):
        label = np.argmin(((points[:, None] - centres[None]) ** 2).sum(-1), axis=1)
        centres = np.array(
            [
                np.average(points[label == j], axis=0, weights=w[label == j])
                if np.any(label == j)
                else centres[j]
                for j in range(k)
            ]
        )
    return centres


def _plan(view: NetworkView, rng: np.random.Generator) -> np.ndarray:  # [M, 2]
    """The open-loop placement: k-means of all users, each UAV to its nearest centre."""
    return _assign(view.uavs[:, :2], kmeans(view.users, len(view.uavs), rng))


def _assign(uavs_xy: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Targets reordered so that UAV i flies to its nearest unclaimed target (greedy)."""
    order, free = np.empty(len(uavs_xy), np.int64), list(range(len(targets)))
    cost = np.linalg.norm(uavs_xy[:, None] - targets[None], axis=2)
    for i in np.argsort(cost.min(axis=1)):
        j = min(free, key=lambda t: cost[i, t])
        order[i] = j
        free.remove(j)
    return targets[order]


@dataclass
class StaticPolicy:
    """UAVs stay where they start."""

    name: str = "static"

    def reset(self, rng: np.random.Generator, view: NetworkView) -> None:
        pass

    def act(self, observation: np.ndarray, view: NetworkView) -> np.ndarray:
        return np.zeros(3 * len(view.uavs), np.float32)


@dataclass
class RandomPolicy:
    """Uniformly random displacements within the limits."""

    name: str = "random"
    _rng: np.random.Generator | None = field(default=None, repr=False)

    def reset(self, rng: np.random.Generator, view: NetworkView) -> None:
        self._rng = rng

    def act(self, observation: np.ndarray, view: NetworkView) -> np.ndarray:
        rng = _after_reset(self._rng)
        return rng.uniform(-1.0, 1.0, 3 * len(view.uavs)).astype(np.float32)


def _separated_targets(
    uavs_xy: np.ndarray,
    centroid: np.ndarray,
    limits_xy: np.ndarray,
    separation_m: float,
    fractions: int = 101,
) -> np.ndarray:  # [M, 2]
    """Each UAV's step straight towards ``centroid`` within the limits, the UAVs nearest to
    it first, each stopping (on a path of ``fractions`` points) before it would come within
    ``separation_m`` of a UAV placed before it, or closer to one than it already is."""
    full = uavs_xy + np.clip(centroid - uavs_xy, -limits_xy, limits_xy)
    share = np.linspace(0.0, 1.0, fractions)
    targets = uavs_xy.astype(float).copy()
    placed: list[np.ndarray] = []
    for i in np.argsort(np.linalg.norm(uavs_xy - centroid, axis=1), kind="stable"):
        path = uavs_xy[i] + share[:, None] * (full[i] - uavs_xy[i])
        if placed:
            gap = np.linalg.norm(path[:, None] - np.array(placed)[None], axis=2).min(axis=1)
            free = np.cumprod(gap >= min(separation_m, gap[0]))  # gap[0]: where it is now
            targets[i] = path[int(free.sum()) - 1]
        else:
            targets[i] = path[-1]
        placed.append(targets[i])
    return targets


@dataclass
class GreedyPolicy:
    """Every UAV towards the horizontal centroid of the currently uncovered users, each
    stopping short of the UAVs ahead of it; altitudes unchanged.

    The paper: "identifies currently uncovered GUs at each step and moves all UAVs toward
    their horizontal centroid under the same movement constraints, with altitudes
    unchanged". Ours reads "toward" as "in the direction of", not "onto": each step every
    UAV moves straight towards the one centroid within the limits, the UAV nearest to it
    first, and a UAV stops where it would come within ``separation_m`` of a UAV already
    moved (or closer to one than it already is), so the UAVs end in a chain towards the
    centroid rather than stacked on one point, where they would cover what one UAV does.

    Attributes
    ----------
    separation_m
        The distance a UAV keeps to the UAVs ahead of it [m] (ours): about the radius a
        UAV at the start altitude covers in the paper-fidelity maps, chosen on seeds
        outside the evaluation's.
    """

    name: str = "greedy"
    separation_m: float = 250.0

    def reset(self, rng: np.random.Generator, view: NetworkView) -> None:
        pass

    def act(self, observation: np.ndarray, view: NetworkView) -> np.ndarray:
        uncovered = view.users[~view.covered]
        if len(uncovered) == 0:
            return np.zeros(3 * len(view.uavs), np.float32)
        targets = _separated_targets(
            view.uavs[:, :2], uncovered.mean(axis=0), view.limits[:2], self.separation_m
        )
        return _towards(view, targets)


@dataclass
class OpenLoopPolicy:
    """One placement decided at the start from where users are (k-means), then flown to
    without any feedback."""

    name: str = "open-loop"
    _targets: np.ndarray | None = field(default=None, repr=False)

    def reset(self, rng: np.random.Generator, view: NetworkView) -> None:
        self._targets = _plan(view, rng)

    def act(self, observation: np.ndarray, view: NetworkView) -> np.ndarray:
        return _towards(view, _after_reset(self._targets))


@dataclass
class ClosedLoopPolicy:
    """Full per-user feedback every step: the open-loop placement, corrected by it.

    It starts from the open-loop plan (k-means of all users); each step the plan is
    refined by k-means iterations, from the current plan, in which every user still
    uncovered weighs ``1 + uncovered_weight``: covered clusters keep a UAV and the UAVs
    shift towards where the feedback says coverage is missing (ours; chasing only the
    uncovered users, or re-planning from scratch, leaves served users behind).
    """

    name: str = "closed-loop"
    uncovered_weight: float = 2.0
    _targets: np.ndarray | None = field(default=None, repr=False)
    _rng: np.random.Generator | None = field(default=None, repr=False)

    def reset(self, rng: np.random.Generator, view: NetworkView) -> None:
        self._rng = rng
        self._targets = _plan(view, rng)

    def act(self, observation: np.ndarray, view: NetworkView) -> np.ndarray:
        weights = 1.0 + self.uncovered_weight * (~view.covered)
        self._targets = kmeans(
            view.users, len(view.uavs), _after_reset(self._rng), weights=weights, init=self._targets
        )
        return _towards(view, self._targets)


#: The baselines by name; each call makes a fresh policy.
BASELINES = {
    "static": StaticPolicy,
    "random": RandomPolicy,
    "greedy": GreedyPolicy,
    "open-loop": OpenLoopPolicy,
    "closed-loop": ClosedLoopPolicy,
}
