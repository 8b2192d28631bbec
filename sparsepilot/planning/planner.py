"""The belief-guided planner: each step, the deployment within the movement limits that
maximises the expected final coverage under the posterior over where the users are.

At decision t (``r = T - t`` steps left) the planner

1. weighs the posterior (:class:`~.posterior.HotspotPosterior`) by the reports of every
   probe so far (:meth:`BeliefPlanner.observe`; the same reports SparsePilot's belief is
   built from, never the users' positions);
2. spreads each probing cell's expected user count over the city's outdoor support points
   in it, in proportion to the posterior's density there: ``w_j`` expected users at point
   j (:class:`~.city.CityMaps`);
3. assigns each UAV a candidate position it can reach in ``r`` steps
   (:func:`~sparsepilot.evaluation.oracle.reachable`) by greedy assignment for the
   weighted coverage ``sum_j w_j [j served]`` (a partition matroid: within 1/2 of the best
   assignment), improved by single swaps;
4. moves each UAV one step straight towards its position at up to the limits.

Re-planning every step lets later reports move the plan (receding horizon); any plan it
makes is reachable by T, so the UAVs end on the last plan's positions.

Its blind twin (``informed=False``) runs the same steps with the prior alone: the value of
the reports is the planner minus its blind twin, paired by episode.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config import Params
from ..env.view import NetworkView
from ..evaluation import oracle
from .city import CityMaps
from .posterior import HotspotPosterior, LayoutPrior

__all__ = ["BeliefPlanner"]


@dataclass
class BeliefPlanner:
    """The planner (module docstring) for one city.

    Attributes
    ----------
    name
        The method's key.
    city
        The city's candidates, support points and what covers them.
    params
        ``episode`` (the layout prior, T and the limits), ``probing.users_per_cell`` and
        ``planning.particles``.
    informed
        Whether it reads the reports (False: the prior alone, its blind twin).
    """

    name: str
    city: CityMaps
    params: Params
    informed: bool = True
    _posterior: HotspotPosterior | None = field(default=None, repr=False)
    _t: int = field(default=0, repr=False)
    _covers: np.ndarray | None = field(default=None, repr=False)  # [n_c, n_s] float32

    def __post_init__(self) -> None:
        self._covers = oracle.as_float_covers(self.city.covers)

    def reset(self, rng: np.random.Generator, view: NetworkView) -> None:
        prior = LayoutPrior.from_params(self.params.episode, view.half_m, self.city.outdoor)
        self._posterior = HotspotPosterior(
            prior, self.params.probing.users_per_cell, rng, self.params.planning.particles
        )
        self._t = 0

    def observe(self, info: dict[str, Any]) -> None:
        """Read a probe's reports (``probed_cells``, ``cell_reports`` of the step's
        ``info``); ignored by the blind twin."""
        if self._posterior is None:
            raise RuntimeError("the planner observes before its reset()")
        if self.informed:
            self._posterior.update(list(info["probed_cells"]), list(info["cell_reports"]))

    def support_weights(self) -> np.ndarray:  # [n_s] expected users per support point
        """Each support point's expected users under the posterior (step 2)."""
        if self._posterior is None:
            raise RuntimeError("the planner plans before its reset()")
        c = self.city
        counts = self._posterior.expected_counts()  # [N_g * N_g]
        density = self._posterior.density_at(c.support)
        per_cell = np.bincount(c.support_cells, weights=density, minlength=len(counts))
        return counts[c.support_cells] * density / np.maximum(per_cell[c.support_cells], 1e-300)

    def plan(self, view: NetworkView, steps_left: int) -> np.ndarray:  # [M] candidate indices
        """Each UAV's position (steps 3), reachable from ``view.uavs`` in ``steps_left``."""
        e, c = self.params.episode, self.city
        reach = oracle.reachable(
            c.candidates, view.uavs, steps_left, e.max_dxy_m, e.max_dz_m, e.uav_z_range_m
        )
        weights = self.support_weights()
        weights = weights / max(weights.sum(), 1e-300)
        covers = self._covers if self._covers is not None else c.covers
        indices, _ = oracle.greedy_assignment(covers, c.base, reach, weights)
        return oracle.improve_by_swaps(covers, c.base, indices, weights, allowed=reach)

    def act(self, observation: np.ndarray, view: NetworkView) -> np.ndarray:
        indices = self.plan(view, self.params.episode.horizon - self._t)
        self._t += 1
        targets = np.where(
            indices[:, None] >= 0, self.city.candidates[np.maximum(indices, 0)], view.uavs
        )
        step = np.clip((targets - view.uavs) / view.limits, -1.0, 1.0)
        return step.ravel().astype(np.float32)
