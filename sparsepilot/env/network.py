"""Network state from the hidden RSS: coverage, percentiles, loads, fairness (SPEC 2, 5, 7)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["state_from_serving", "NetworkState", "network_state", "jain_index"]


def jain_index(loads: np.ndarray) -> float:
    """Jain's fairness ``(sum l)^2 / (M_s sum l^2)`` over serving transmitters (l > 0)."""
    loads = np.asarray(loads, float)
    serving = loads[loads > 0]
    if len(serving) == 0:
        return 0.0
    return float(serving.sum() ** 2 / (len(serving) * np.sum(serving ** 2)))


@dataclass(frozen=True)
class NetworkState:
    """What the hidden full state says about the users at one step.

    Attributes
    ----------
    best_rss_dbm
        ``[N_u]`` best RSS over all transmitters, r_i [dBm].
    serving
        ``[N_u]`` index of the transmitter giving it.
    coverage
        C_t: share of users with ``r_i >= tau``.
    percentile_dbm
        p_t: the k-th percentile of r [dBm].
    mean_rss_dbm
        r-bar [dBm].
    loads
        ``[n_tx]`` share of users each transmitter serves (covered users only: an
        uncovered user is served by nobody).
    """

    best_rss_dbm: np.ndarray
    serving: np.ndarray
    coverage: float
    percentile_dbm: float
    mean_rss_dbm: float
    loads: np.ndarray

    @property
    def load_variance(self) -> float:
        """L_t: variance of the loads over the transmitters that serve anyone."""
        serving = self.loads[self.loads > 0]
        return float(np.var(serving)) if len(serving) else 0.0

    @property
    def fairness(self) -> float:
        return jain_index(self.loads)


def network_state(rss_dbm: np.ndarray, threshold_dbm: float, percentile: float
                  ) -> NetworkState:
    """The state from RSS ``[n_tx, N_u]`` [dBm] of every transmitter at every user."""
    rss_dbm = np.asarray(rss_dbm, float)
    serving = np.argmax(rss_dbm, axis=0)
    best = rss_dbm[serving, np.arange(rss_dbm.shape[1])]
    return state_from_serving(best, serving, rss_dbm.shape[0], threshold_dbm, percentile)


def state_from_serving(best_rss_dbm: np.ndarray, serving: np.ndarray, n_tx: int,
                       threshold_dbm: float, percentile: float) -> NetworkState:
    """The state from each user's best RSS [dBm] and serving transmitter (``[N_u]`` each),
    e.g. as an episode log records them."""
    best = np.asarray(best_rss_dbm, float)
    serving = np.asarray(serving, np.int64)
    covered = best >= threshold_dbm
    loads = np.bincount(serving[covered], minlength=n_tx) / len(best)
    return NetworkState(best, serving, float(covered.mean()),
                        float(np.percentile(best, percentile)), float(best.mean()), loads)
