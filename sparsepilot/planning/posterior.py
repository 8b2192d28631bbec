"""A posterior over where the users are, from the probed cells' report counts.

The prior is the layout family the episodes are drawn from (``episode`` parameters,
:func:`sparsepilot.env.episode.sample_users`): ``n_hotspots`` Gaussian hotspots of standard
deviation ``hotspot_std_m``, centres uniform in ``|x|, |y| <= hotspot_extent_m``, holding a
``hotspot_share`` of the ``n_users`` users, the rest uniform, every user outdoors. The
unknowns are the hotspot centres; the posterior over them is a set of particles drawn from
the prior, weighted by the likelihood of what the reports say.

What a probe says (:meth:`HotspotPosterior.update`): in each probed cell, ``k`` users
reported out of the at most ``users_per_cell`` that are asked. The cell's user count is
Poisson with the particle's expected count ``Lambda_c`` (the Poisson limit of the
multinomial layout), so ``k < K_u`` says the cell holds exactly ``k`` users and ``k = K_u``
at least ``K_u``. A cell probed again adds nothing (users do not move in an episode). The
probing rule's choice of cells is treated as uninformative; it picks among occupied cells
(a cell the bandit probes holds a user), which the count ``k >= 1`` already says.

Cells are the probing grid's (``N_g x N_g``, :mod:`sparsepilot.probing.cells`); expected
counts are per cell, and the density within a cell follows the posterior's mixture.
This is the user-side half of a Bayesian radio-map planner in the sense of Romero et al.
(radio maps known, here the twin's; the unknown is where the demand is).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import gammaln, ndtr

from ..config import EpisodeParams

__all__ = ["LayoutPrior", "HotspotPosterior"]


@dataclass(frozen=True)
class LayoutPrior:
    """The layout family (module docstring): its parameters, and the region's outdoor share
    per probing cell.

    Attributes
    ----------
    n_users, n_hotspots, hotspot_share, hotspot_std_m, hotspot_extent_m
        As ``episode`` sets them.
    half_m
        The region is ``[-half_m, half_m]^2`` [m].
    outdoor
        ``[N_g * N_g]`` each probing cell's outdoor share of its area, in ``[0, 1]``.
    """

    n_users: int
    n_hotspots: int
    hotspot_share: float
    hotspot_std_m: float
    hotspot_extent_m: float
    half_m: float
    outdoor: np.ndarray  # [N_g * N_g]

    @classmethod
    def from_params(cls, e: EpisodeParams, half_m: float, outdoor: np.ndarray) -> LayoutPrior:
        return cls(
            e.n_users,
            e.n_hotspots,
            e.hotspot_share,
            e.hotspot_std_m,
            e.hotspot_extent_m,
            float(half_m),
            np.asarray(outdoor, float),
        )

    @property
    def grid_size(self) -> int:
        return int(round(np.sqrt(len(self.outdoor))))

    def cell_edges(self) -> np.ndarray:  # [N_g + 1] [m]
        return np.linspace(-self.half_m, self.half_m, self.grid_size + 1)


def _log_pmf(k: int, lam: np.ndarray) -> np.ndarray:
    return k * np.log(lam) - lam - gammaln(k + 1)


class HotspotPosterior:
    """Particles over the hotspot centres (module docstring).

    Parameters
    ----------
    prior
        The layout family.
    users_per_cell
        ``K_u``: the most users a probed cell reports.
    rng
        Draws the particles.
    particles
        How many.
    """

    def __init__(
        self, prior: LayoutPrior, users_per_cell: int, rng: np.random.Generator, particles: int
    ) -> None:
        self.prior, self.k_u = prior, int(users_per_cell)
        a = prior.hotspot_extent_m
        self.centres = rng.uniform(-a, a, size=(particles, prior.n_hotspots, 2))  # [P, H, 2]
        edges = prior.cell_edges()
        z = (edges[None, None, :, None] - self.centres[:, :, None, :]) / prior.hotspot_std_m
        mass_1d = np.diff(ndtr(z), axis=2)  # [P, H, N_g, 2]: per column (x) and row (y)
        # [P, H, N_g * N_g], cell iy * N_g + ix, outdoors only, renormalised: a hotspot user
        # falling indoors or outside the region is drawn again.
        mass = (mass_1d[:, :, :, None, 1] * mass_1d[:, :, None, :, 0]).reshape(
            particles, prior.n_hotspots, -1
        ) * prior.outdoor
        mass /= np.maximum(mass.sum(axis=2, keepdims=True), 1e-300)
        uniform = prior.outdoor / prior.outdoor.sum()
        s = prior.hotspot_share
        self.expected = prior.n_users * (
            s * mass.mean(axis=1) + (1 - s) * uniform
        )  # [P, N_g * N_g] Lambda_c
        self.log_w = np.zeros(particles)
        self.seen: dict[int, int] = {}  # cell -> users that reported in it

    @property
    def weights(self) -> np.ndarray:  # [P], summing to 1
        w = np.exp(self.log_w - self.log_w.max())
        return w / w.sum()

    @property
    def effective_particles(self) -> float:
        w = self.weights
        return float(1.0 / np.sum(w**2))

    def update(self, cells: list[int], reports: list[int]) -> None:
        """Weigh the particles by what a probe said: ``reports[i]`` users reported in
        ``cells[i]``. A cell already seen is skipped."""
        for cell, k in zip(cells, reports):
            cell, k = int(cell), int(k)
            if cell in self.seen:
                continue
            self.seen[cell] = k
            lam = np.maximum(self.expected[:, cell], 1e-12)
            if k < self.k_u:
                self.log_w += _log_pmf(k, lam)
            else:  # at least K_u users
                below = sum(np.exp(_log_pmf(j, lam)) for j in range(self.k_u))
                self.log_w += np.log(np.maximum(1.0 - below, 1e-300))

    def expected_counts(self) -> np.ndarray:  # [N_g * N_g]
        """``E[n_c | reports]``: each cell's expected user count under the posterior; a
        cell seen with ``k < K_u`` reports holds exactly ``k``, one seen with ``K_u`` the
        expectation of a Poisson count given that it is at least ``K_u``."""
        w = self.weights
        counts = w @ self.expected
        for cell, k in self.seen.items():
            if k < self.k_u:
                counts[cell] = k
                continue
            lam = np.maximum(self.expected[:, cell], 1e-12)
            p = np.array([np.exp(_log_pmf(j, lam)) for j in range(self.k_u)])  # [K_u, P]
            tail = np.maximum(1.0 - p.sum(axis=0), 1e-300)
            given = (lam - (np.arange(self.k_u)[:, None] * p).sum(axis=0)) / tail
            # the posterior of the particles already holds this cell's likelihood
            counts[cell] = float(w @ np.maximum(given, self.k_u))
        return counts

    def density_at(self, points: np.ndarray, particles: int = 256) -> np.ndarray:  # [n]
        """The posterior mixture's density at ``points`` ``[n, 2]`` [m] (up to a constant;
        for the shape within a cell), from the ``particles`` heaviest particles."""
        w = self.weights
        top = np.argsort(w)[::-1][:particles]
        wt = w[top] / w[top].sum()
        s, sd = self.prior.hotspot_share, self.prior.hotspot_std_m
        d2 = ((points[None, None, :, :] - self.centres[top][:, :, None, :]) ** 2).sum(-1)
        hot = np.exp(-0.5 * d2 / sd**2).mean(axis=1) / (2 * np.pi * sd**2)  # [p, n]
        area = (2 * self.prior.half_m) ** 2 * self.prior.outdoor.mean()
        return wt @ (s * hot + (1 - s) / area)
