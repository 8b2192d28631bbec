"""Network state from the hidden RSS: coverage, percentiles, loads, fairness."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "LOAD_USERS",
    "state_from_serving",
    "NetworkState",
    "network_state",
    "jain_index",
    "load_variance",
    "user_loads",
]

#: Which users a transmitter's load l_j counts (``reward.load_users``): ``all`` every user
#: that hears any transmitter, associated with its strongest (max-RSS association, covered
#: or not); ``covered`` only the users it covers.
LOAD_USERS = ("all", "covered")


def load_variance(loads: np.ndarray) -> float:
    """L_t [users^2]: variance of the loads over the transmitters that serve anyone."""
    loads = np.asarray(loads, float)
    serving = loads[loads > 0]
    return float(np.var(serving)) if len(serving) else 0.0


def jain_index(loads: np.ndarray) -> float:
    """Jain's fairness ``(sum l)^2 / (M_s sum l^2)`` over serving transmitters (l > 0)."""
    loads = np.asarray(loads, float)
    serving = loads[loads > 0]
    if len(serving) == 0:
        return 0.0
    return float(serving.sum() ** 2 / (len(serving) * np.sum(serving**2)))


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
        ``[n_tx]`` l_j, the number of users associated with each transmitter (the paper's
        fairness section), counted as :func:`user_loads` says.
    """

    best_rss_dbm: np.ndarray
    serving: np.ndarray
    coverage: float
    percentile_dbm: float
    mean_rss_dbm: float
    loads: np.ndarray

    @property
    def load_variance(self) -> float:
        return load_variance(self.loads)

    @property
    def fairness(self) -> float:
        return jain_index(self.loads)


def user_loads(
    best_rss_dbm: np.ndarray,
    serving: np.ndarray,
    n_tx: int,
    threshold_dbm: float,
    floor_dbm: float,
    load_users: str,
) -> np.ndarray:  # [n_tx] int
    """l_j: how many users each transmitter serves.

    ``load_users="all"``: every user associated with its max-RSS transmitter, except a user
    at the RSS floor ``floor_dbm`` (the clip's lower end: no ray of any transmitter reached
    it), who hears nobody; ``"covered"``: only users at or above ``threshold_dbm`` [dBm].
    """
    if load_users not in LOAD_USERS:
        raise ValueError(f"load_users {load_users!r} is not one of {', '.join(LOAD_USERS)}")
    best = np.asarray(best_rss_dbm, float)
    counted = best >= threshold_dbm if load_users == "covered" else best > floor_dbm
    return np.bincount(np.asarray(serving, np.int64)[counted], minlength=n_tx)


def network_state(
    rss_dbm: np.ndarray,
    threshold_dbm: float,
    percentile: float,
    *,
    floor_dbm: float,
    load_users: str,
) -> NetworkState:
    """The state from RSS ``[n_tx, N_u]`` [dBm] of every transmitter at every user."""
    rss_dbm = np.asarray(rss_dbm, float)
    serving = np.argmax(rss_dbm, axis=0)
    best = rss_dbm[serving, np.arange(rss_dbm.shape[1])]
    return state_from_serving(
        best,
        serving,
        rss_dbm.shape[0],
        threshold_dbm,
        percentile,
        floor_dbm=floor_dbm,
        load_users=load_users,
    )


def state_from_serving(
    best_rss_dbm: np.ndarray,
    serving: np.ndarray,
    n_tx: int,
    threshold_dbm: float,
    percentile: float,
    *,
    floor_dbm: float,
    load_users: str,
) -> NetworkState:
    """The state from each user's best RSS [dBm] and serving transmitter (``[N_u]`` each),
    e.g. as an episode log records them."""
    best = np.asarray(best_rss_dbm, float)
    serving = np.asarray(serving, np.int64)
    loads = user_loads(best, serving, n_tx, threshold_dbm, floor_dbm, load_users)
    return NetworkState(
        best,
        serving,
        float((best >= threshold_dbm).mean()),
        float(np.percentile(best, percentile)),
        float(best.mean()),
        loads,
    )
