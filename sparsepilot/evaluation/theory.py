"""The paper's theory (Section "Theoretical Analysis") measured on recorded rollouts.

Three results are checked against the hidden state of the episodes they are about:

- **Lemma 1**: with probability at least ``1 - delta`` every probed cell satisfies
  ``|q_m(t) - mu_m| <= sqrt(log(2 N_g^2 / delta) / (2 n_m(t)))``. We measure, for every cell
  with ``n_m(t) >= 1`` at every decision t, the error of its running score ``q_m`` and of its
  belief channels ``o^_m``, ``d^_m`` against the cell's true values over **all** its users at
  that decision (``mu_m(t) = alpha o_m(t) + (1 - alpha) d_m(t)``, the expectation of the
  badness of a uniform sample of its users), and against the mean of ``mu_m`` over the
  decisions at which the cell was probed (what Hoeffding's inequality, as a martingale
  bound, actually controls when the UAVs move between probes).
- **Lemma 2**: the local measurement-allocation regret of the selected cells S_t against the
  oracle top-K_c occupied cells by true ``mu_m(t)``, per decision and cumulated, beside the
  lemma's ``O(sum_{m not in S*} log T / Delta_m)`` read with constant 1 and with the explicit
  UCB1 constants of Auer et al. (2002).
- **Theorem 1**: the gap in coverage and return between the same policy run with the ideal
  belief B and with the estimated one, beside ``L_B sum_m w_m sqrt(log(2 N_g^2/delta)/(2 n_m))``.

Everything below the recorder (:func:`record_episode`, the one function that touches an
environment) is pure: it takes :class:`TheoryEpisode` values and returns numbers or frames.
The paper leaves delta unspecified; :data:`DELTA` = 0.05 matches the 95 % intervals.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np
import pandas as pd

from ..env.network import NetworkState
from ..env.view import NetworkView
from .stats import Interval, crossed_interval, t_interval

__all__ = [
    "DELTA",
    "BELIEFS",
    "Constants",
    "ProbeStep",
    "TheoryEpisode",
    "CellTruth",
    "cell_truth",
    "hoeffding_radius",
    "ideal_belief",
    "substitute_belief",
    "record_episode",
    "lemma1_rows",
    "lemma2_rows",
    "lemma2_bound",
    "theorem1_rows",
    "episodes_frame",
    "seed_episode_interval",
    "interval_by",
]

#: The confidence parameter of Lemma 1 and Theorem 1 (the paper names none).
DELTA = 0.05
#: What the policy is shown: the env's estimated belief, or an ideal one (see
#: :func:`ideal_belief`).
BELIEFS = ("estimated", "ideal-probed", "ideal-occupied")


@dataclass(frozen=True)
class Constants:
    """The parameters the theory reads (``probing`` and ``coverage`` sections) and delta."""

    grid_size: int  # N_g
    cells_per_step: int  # K_c
    users_per_cell: int  # K_u
    threshold_dbm: float  # tau
    deficiency_max_db: float  # D_max
    alpha: float
    delta: float = DELTA

    @classmethod
    def from_params(cls, params, delta: float = DELTA) -> Constants:
        p = params.probing
        return cls(
            p.grid_size,
            p.cells_per_step,
            p.users_per_cell,
            params.coverage.threshold_dbm,
            p.deficiency_max_db,
            p.alpha,
            delta,
        )

    @property
    def n_cells(self) -> int:
        return self.grid_size * self.grid_size


@dataclass(frozen=True)
class ProbeStep:
    """Decision ``t`` (0..T-1) of Algorithm 1: the probe of the deployment it found (and the
    hidden state it probed), the statistics after that probe, and what the action led to.

    ``q``, ``n``, ``outage``, ``deficiency`` are the environment's own (the estimated belief)
    whatever the policy was shown; ``seen_outage``, ``seen_deficiency`` are what it was shown.
    """

    t: int
    rss_dbm: np.ndarray  # [N_u] every user's true best RSS at the probe [dBm]
    selected: tuple[int, ...]  # S_t, the probed cells
    probed_users: tuple[int, ...]  # users that reported in this probe
    q: np.ndarray  # [N_g^2] running badness after the probe
    n: np.ndarray  # [N_g^2] probe counts after the probe
    outage: np.ndarray  # [N_g^2] belief o^ after the probe
    deficiency: np.ndarray  # [N_g^2] belief d^ after the probe
    seen_outage: np.ndarray  # [N_g^2] the outage channel the policy saw
    seen_deficiency: np.ndarray  # [N_g^2]
    coverage: float  # C after the action (share of users)
    reward: float


@dataclass(frozen=True)
class TheoryEpisode:
    """One recorded episode: which model and probing, which belief the policy saw."""

    method: str
    probing: str
    belief: str  # one of BELIEFS
    train_seed: int
    seed: int
    user_cells: np.ndarray  # [N_u] the probing cell each user is located in
    initial_coverage: float
    steps: tuple[ProbeStep, ...]

    @property
    def final_coverage(self) -> float:
        return self.steps[-1].coverage

    @property
    def episode_return(self) -> float:
        return float(sum(s.reward for s in self.steps))


@dataclass(frozen=True)
class CellTruth:
    """A cell's true values over all its users; NaN where a cell holds no user."""

    outage: np.ndarray  # [N_g^2] o_m: share of its users below tau
    deficiency: np.ndarray  # [N_g^2] d_m: mean clip(max(0, tau - r) / D_max, 0, 1)
    mu: np.ndarray  # [N_g^2] alpha o_m + (1 - alpha) d_m
    users: np.ndarray  # [N_g^2] int


def cell_truth(rss_dbm: np.ndarray, user_cells: np.ndarray, c: Constants) -> CellTruth:
    """The paper's ``o_m`` and ``d_m`` (Sec. UCB-guided probing) over **every** user of each
    cell, from their true best RSS: the values a probe of all of them would report."""
    rss = np.asarray(rss_dbm, float)
    cells = np.asarray(user_cells, np.int64)
    users = np.bincount(cells, minlength=c.n_cells)
    short = np.clip(np.maximum(0.0, c.threshold_dbm - rss) / c.deficiency_max_db, 0.0, 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        outage = (
            np.bincount(cells, (rss < c.threshold_dbm).astype(float), minlength=c.n_cells) / users
        )
        deficiency = np.bincount(cells, short, minlength=c.n_cells) / users
    outage[users == 0] = np.nan
    deficiency[users == 0] = np.nan
    return CellTruth(outage, deficiency, c.alpha * outage + (1 - c.alpha) * deficiency, users)


def hoeffding_radius(n, delta: float = DELTA, arms: int = 1) -> np.ndarray:
    """``sqrt(log(2 arms / delta) / (2 n))``: Hoeffding's two-sided radius for the mean of n
    observations in [0, 1]; ``arms = N_g^2`` is Lemma 1's union bound over the cells. NaN
    where ``n < 1``."""
    n = np.asarray(n, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.sqrt(np.log(2 * arms / delta) / (2 * n))
    return np.where(n >= 1, r, np.nan)


def ideal_belief(
    outage: np.ndarray, deficiency: np.ndarray, n: np.ndarray, truth: CellTruth, mode: str
) -> tuple[np.ndarray, np.ndarray]:
    """The ideal belief B's outage and deficiency channels.

    ``ideal-probed`` (the reading of Theorem 1): every cell probed at least once
    (``n_m >= 1``) holds its true values over all its users at this decision, the others
    keep what the estimated belief holds (the prior), so B and B^ differ only where the
    theorem's sum runs (``n_m >= 1``), at the probed cells' resolution. ``ideal-occupied``:
    every occupied cell holds its true values (probed or not); empty cells keep the prior.
    ``estimated``: the belief as given.
    """
    o, d = np.asarray(outage, float).copy(), np.asarray(deficiency, float).copy()
    if mode == "estimated":
        return o, d
    if mode == "ideal-probed":
        cells = np.asarray(n) >= 1
    elif mode == "ideal-occupied":
        cells = truth.users > 0
    else:
        raise ValueError(f"unknown belief {mode!r}; known: {', '.join(BELIEFS)}")
    o[cells], d[cells] = truth.outage[cells], truth.deficiency[cells]
    return o, d


def substitute_belief(
    observation: np.ndarray, outage: np.ndarray, deficiency: np.ndarray, grid_size: int
) -> np.ndarray:
    """``observation`` with its belief slot's outage and deficiency channels replaced.

    The belief is the observation's last ``3 N_g^2`` entries, ``B.as_array().ravel()``: per
    cell (row-major ``iy N_g + ix``) outage, deficiency, uncertainty. The uncertainty
    channel is left as it is.
    """
    obs = np.array(observation, np.float32, copy=True)
    m = grid_size * grid_size
    belief = obs[-3 * m :].reshape(m, 3)
    belief[:, 0], belief[:, 1] = outage, deficiency
    obs[-3 * m :] = belief.ravel()
    return obs


# --- the recorder: the one function that touches an environment ------------------------


class _Belief(Protocol):
    @property
    def outage(self) -> np.ndarray: ...  # [N_g^2] o^

    @property
    def deficiency(self) -> np.ndarray: ...  # [N_g^2] d^


class _Statistics(Protocol):
    @property
    def q(self) -> np.ndarray: ...  # [N_g^2] running badness

    @property
    def n(self) -> np.ndarray: ...  # [N_g^2] probe counts


class _Strategy(Protocol):
    @property
    def name(self) -> str: ...


# Typed by its shape, not imported: the figures read this module's pure functions, and the
# environment's module would bring the whole loop into their code.
@runtime_checkable
class _Recorded(Protocol):
    """What the recorder reads of ``env.unwrapped`` once it is reset: a
    :class:`~sparsepilot.env.sparsepilot_env.SparsePilotEnv`'s hidden state, probing
    statistics, belief and located users."""

    @property
    def _user_cells(self) -> np.ndarray: ...  # [N_u] each user's located probing cell

    @property
    def _belief(self) -> _Belief: ...

    @property
    def _probing(self) -> _Statistics: ...

    @property
    def strategy(self) -> _Strategy: ...

    @property
    def hidden_state(self) -> NetworkState: ...

    @property
    def belief_map(self) -> np.ndarray: ...  # [N_g, N_g, 3]

    def network_view(self) -> NetworkView: ...


def _probe_step(
    core: _Recorded, t: int, info: dict[str, Any], seen: tuple[np.ndarray, np.ndarray]
) -> dict[str, Any]:
    belief = core._belief
    return {
        "t": t,
        "rss_dbm": core.hidden_state.best_rss_dbm.copy(),
        "selected": tuple(int(c) for c in info["probed_cells"]),
        "probed_users": tuple(int(u) for u in info["probed_users"]),
        "q": core._probing.q.copy(),
        "n": core._probing.n.copy(),
        "outage": belief.outage.copy(),
        "deficiency": belief.deficiency.copy(),
        "seen_outage": np.asarray(seen[0], float),
        "seen_deficiency": np.asarray(seen[1], float),
    }


def record_episode(
    env: gym.Env,
    policy,
    seed: int,
    c: Constants,
    belief: str = "estimated",
    *,
    method: str = "",
    train_seed: int = -1,
) -> TheoryEpisode:
    """Run ``policy`` (``reset(rng, view)``, ``act(observation, view)``) for one episode of a
    belief-observation ``SparsePilot-v0`` from ``reset(seed=seed)``, showing it the
    ``belief`` of :func:`ideal_belief`.

    ``env`` is the environment as :func:`gymnasium.make` gives it (or the raw
    :class:`~sparsepilot.env.sparsepilot_env.SparsePilotEnv`), under wrappers that leave its
    observations in place. It is not changed: it probes, updates q, n and its belief as
    always; only the observation handed to the policy is rewritten
    (:func:`substitute_belief`). Read from ``env.unwrapped``: the hidden state (the truth the
    probe saw: reports are not delayed here), the probing statistics, the belief and where
    the users are located.
    """
    if belief not in BELIEFS:
        raise ValueError(f"unknown belief {belief!r}; known: {', '.join(BELIEFS)}")
    m = c.n_cells
    observation, info = env.reset(seed=seed)
    core = env.unwrapped
    if not isinstance(core, _Recorded):
        raise TypeError(f"{type(core).__name__} is not a SparsePilotEnv")
    user_cells = np.asarray(core._user_cells, np.int64).copy()
    initial = float(core.hidden_state.coverage)
    policy.reset(np.random.default_rng([seed, 1]), core.network_view())
    steps, done, t = [], False, 0
    while not done:
        if not np.allclose(observation[-3 * m :], core.belief_map.ravel()):
            raise RuntimeError("the observation's last 3 N_g^2 entries are not the belief map")
        truth = cell_truth(core.hidden_state.best_rss_dbm, user_cells, c)
        b = core._belief
        seen = ideal_belief(b.outage, b.deficiency, core._probing.n, truth, belief)
        probe = _probe_step(core, t, info, seen)
        shown = (
            observation
            if belief == "estimated"
            else substitute_belief(observation, *seen, c.grid_size)
        )
        action = np.asarray(policy.act(shown, core.network_view()), np.float32)
        observation, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        steps.append(ProbeStep(**probe, coverage=float(info["coverage"]), reward=float(reward)))
        t += 1
    return TheoryEpisode(
        method, core.strategy.name, belief, train_seed, seed, user_cells, initial, tuple(steps)
    )


# --- Lemma 1 ----------------------------------------------------------------------------


def _keys(e: TheoryEpisode) -> dict:
    return {
        "method": e.method,
        "probing": e.probing,
        "belief": e.belief,
        "train_seed": e.train_seed,
        "seed": e.seed,
    }


def lemma1_rows(episode: TheoryEpisode, c: Constants) -> pd.DataFrame:
    """One row per (decision t, cell with ``n_m(t) >= 1``) after the probe of t.

    Columns: ``t``, ``cell``, ``n``, ``users`` (in the cell), ``fresh`` (probed at t),
    ``complete`` (probed at t and every one of its users reported), ``err_q`` =
    ``|q_m(t) - mu_m(t)|``, ``err_q_probed`` = ``|q_m(t) - mean of mu_m over the decisions
    it was probed|``, ``err_outage`` = ``|o^_m - o_m(t)|``, ``err_deficiency`` =
    ``|d^_m - d_m(t)|``, ``err_belief`` (their mean), ``bound`` (Lemma 1's radius, union
    over N_g^2 cells), ``bound_cell`` (one cell's Hoeffding radius).
    """
    rows: list[dict[str, Any]] = []
    mus: list[np.ndarray] = []  # mu_m(t) [N_g^2] per decision
    probed_at: dict[int, list[int]] = {}  # cell -> the decisions that probed it
    for step in episode.steps:
        truth = cell_truth(step.rss_dbm, episode.user_cells, c)
        mus.append(truth.mu)
        for cell in step.selected:
            probed_at.setdefault(cell, []).append(len(mus) - 1)
        reporters = (
            np.bincount(episode.user_cells[list(step.probed_users)], minlength=c.n_cells)
            if step.probed_users
            else np.zeros(c.n_cells, np.int64)
        )
        selected = set(step.selected)
        for flat in np.flatnonzero(np.asarray(step.n) >= 1):
            cell = int(flat)
            n = int(step.n[cell])
            mu_probed = (
                float(np.mean([mus[k][cell] for k in probed_at.get(cell, [])]))
                if cell in probed_at
                else np.nan
            )
            e_o = abs(step.outage[cell] - truth.outage[cell])
            e_d = abs(step.deficiency[cell] - truth.deficiency[cell])
            fresh = cell in selected
            rows.append(
                {
                    **_keys(episode),
                    "t": step.t,
                    "cell": cell,
                    "n": n,
                    "users": int(truth.users[cell]),
                    "fresh": fresh,
                    "complete": bool(fresh and reporters[cell] == truth.users[cell]),
                    "err_q": abs(step.q[cell] - truth.mu[cell]),
                    "err_q_probed": abs(step.q[cell] - mu_probed),
                    "err_outage": e_o,
                    "err_deficiency": e_d,
                    "err_belief": (e_o + e_d) / 2,
                    "bound": float(hoeffding_radius(n, c.delta, c.n_cells)),
                    "bound_cell": float(hoeffding_radius(n, c.delta)),
                }
            )
    return pd.DataFrame(rows)


# --- Lemma 2 ----------------------------------------------------------------------------


def _top_sum(values: np.ndarray, candidates: np.ndarray, k: int) -> tuple[float, np.ndarray]:
    idx = np.flatnonzero(candidates)
    top = idx[np.argsort(-values[idx], kind="stable")[:k]]
    return float(values[top].sum()), top


def lemma2_bound(mu: np.ndarray, occupied: np.ndarray, k: int, horizon: int) -> tuple[float, float]:
    """Lemma 2's bound for arm means ``mu`` over the ``occupied`` cells, after ``horizon``
    decisions: ``(sum ln T / Delta_m, sum (8 ln T / Delta_m + (1 + pi^2/3) Delta_m))``
    over the cells outside the top k with ``Delta_m = mu_(k) - mu_m > 0``: the O-term read
    with constant 1, and Auer et al.'s (2002, Thm. 1) explicit UCB1 bound. Zero where
    fewer than k + 1 cells are occupied."""
    values = np.asarray(mu, float)[np.asarray(occupied, bool)]
    if len(values) <= k:
        return 0.0, 0.0
    ordered = np.sort(values)[::-1]
    gaps = ordered[k - 1] - ordered[k:]
    gaps = gaps[gaps > 0]
    log_t = math.log(horizon) if horizon > 0 else 0.0
    return (
        float(np.sum(log_t / gaps)),
        float(np.sum(8 * log_t / gaps + (1 + math.pi**2 / 3) * gaps)),
    )


def lemma2_rows(episode: TheoryEpisode, c: Constants) -> pd.DataFrame:
    """One row per decision t = 1..T: the regret of S_t against the oracle top-K_c
    occupied cells.

    Columns: ``t`` (1-based, as the lemma's sum), ``regret`` (per-step oracle: the top K_c
    by ``mu_m(t)`` of the hidden state at that decision, against S_t's ``mu_m(t)``),
    ``cumulative``; ``regret_fixed``/``cumulative_fixed``: the lemma's own definition, one
    S* for the episode by the mean ``mu_m`` over its decisions (the local-stationarity
    view); ``oracle_cumulative``: the oracle's own sum of ``mu`` so far (the regret of
    cells with no deficiency at all, the most any choice can lose); ``overlap`` (cells of
    S_t in the per-step oracle's set); ``bound_log``, ``bound_auer`` (:func:`lemma2_bound`
    at t with the episode's mean ``mu_m``); and ``occupied``, the arms.
    """
    occupied = np.bincount(episode.user_cells, minlength=c.n_cells) > 0
    mus = np.array([cell_truth(s.rss_dbm, episode.user_cells, c).mu for s in episode.steps])
    mu_bar = mus.mean(axis=0)  # NaN exactly at the empty cells, which are no arms
    k = min(c.cells_per_step, int(occupied.sum()))
    best_fixed, _ = _top_sum(np.nan_to_num(mu_bar, nan=-np.inf), occupied, k)
    rows, total, total_fixed, ceiling = [], 0.0, 0.0, 0.0
    for step, mu in zip(episode.steps, mus):
        best, oracle = _top_sum(np.nan_to_num(mu, nan=-np.inf), occupied, k)
        chosen = list(step.selected)
        regret = best - float(np.sum(mu[chosen]))
        fixed = best_fixed - float(np.sum(mu_bar[chosen]))
        total, total_fixed, ceiling = total + regret, total_fixed + fixed, ceiling + best
        bound_log, bound_auer = lemma2_bound(mu_bar, occupied, c.cells_per_step, step.t + 1)
        rows.append(
            {
                **_keys(episode),
                "t": step.t + 1,
                "regret": regret,
                "cumulative": total,
                "regret_fixed": fixed,
                "cumulative_fixed": total_fixed,
                "oracle_cumulative": ceiling,
                "overlap": len(set(chosen) & {int(x) for x in oracle}),
                "bound_log": bound_log,
                "bound_auer": bound_auer,
                "occupied": int(occupied.sum()),
            }
        )
    return pd.DataFrame(rows)


# --- Theorem 1 --------------------------------------------------------------------------


def _belief_terms(episode: TheoryEpisode, c: Constants, reading: str) -> tuple[float, float, float]:
    """Means over the decisions of ``episode`` (the estimated-belief run) of:

    - ``||B - B^||_{1,w}`` with B :func:`ideal_belief` ``ideal-probed`` at that decision's
      hidden state and ``w_m`` the users' share of the cells probed so far (``n_m >= 1``,
      zero elsewhere: the theorem needs ``n_m >= 1`` wherever ``w_m > 0``); per cell the
      mean of the outage and deficiency errors;
    - ``sum_m w_m hoeffding_radius(n_m)`` with the same ``w_m`` (the theorem's right-hand
      side without ``L_B``);
    - the distance between the belief of ``reading`` and B^, with ``w_m`` the users' share
      of all occupied cells (what Assumption 1's ``L_B`` multiplies for that reading).
    """
    errors, terms, distances = [], [], []
    for step in episode.steps:
        truth = cell_truth(step.rss_dbm, episode.user_cells, c)
        probed = np.asarray(step.n) >= 1
        w = np.where(probed, truth.users, 0).astype(float)
        w /= w.sum()
        e = (np.abs(step.outage - truth.outage) + np.abs(step.deficiency - truth.deficiency)) / 2
        errors.append(float(np.sum(w[probed] * e[probed])))
        terms.append(
            float(np.sum(w[probed] * hoeffding_radius(step.n[probed], c.delta, c.n_cells)))
        )
        o, d = ideal_belief(step.outage, step.deficiency, step.n, truth, reading)
        density = truth.users / truth.users.sum()
        distances.append(
            float(np.sum(density * (np.abs(o - step.outage) + np.abs(d - step.deficiency)) / 2))
        )
    return float(np.mean(errors)), float(np.mean(terms)), float(np.mean(distances))


def theorem1_rows(episodes: Iterable[TheoryEpisode], c: Constants) -> pd.DataFrame:
    """One row per ideal-belief episode, paired with the estimated-belief episode of the same
    method, training seed and seed.

    Columns: ``belief`` (the ideal reading), ``coverage_gap`` [pp] and ``return_gap``
    (ideal minus estimated), ``coverage_ideal``, ``coverage_estimated`` [%],
    ``belief_error`` (``||B - B^||_{1,w}`` in the estimated run, mean over decisions),
    ``term`` (``sum w_m sqrt(log(2 N_g^2 / delta) / (2 n_m))``, same run), ``distance``
    (between this reading's B and B^, user-density weights: :func:`_belief_terms`), and
    ``lb_needed`` = ``|coverage gap| / term`` [pp], the smallest L_B for which the
    theorem's inequality holds in that episode for V = coverage [pp] (``lb_needed_return``
    likewise for the return).
    """
    episodes = list(episodes)
    estimated = {(e.method, e.train_seed, e.seed): e for e in episodes if e.belief == "estimated"}
    rows = []
    for e in episodes:
        base = estimated.get((e.method, e.train_seed, e.seed))
        if e.belief == "estimated" or base is None:
            continue
        error, term, distance = _belief_terms(base, c, e.belief)
        gap = 100 * (e.final_coverage - base.final_coverage)
        ret = e.episode_return - base.episode_return
        rows.append(
            {
                **_keys(e),
                "coverage_gap": gap,
                "return_gap": ret,
                "coverage_ideal": 100 * e.final_coverage,
                "coverage_estimated": 100 * base.final_coverage,
                "return_ideal": e.episode_return,
                "return_estimated": base.episode_return,
                "belief_error": error,
                "term": term,
                "distance": distance,
                "lb_needed": abs(gap) / term if term > 0 else np.nan,
                "lb_needed_return": abs(ret) / term if term > 0 else np.nan,
            }
        )
    return pd.DataFrame(rows)


def episodes_frame(episodes: Sequence[TheoryEpisode]) -> pd.DataFrame:
    """One row per episode: coverage [%] (initial, final), return, reports, distinct cells."""
    return pd.DataFrame(
        [
            {
                **_keys(e),
                "initial_coverage": 100 * e.initial_coverage,
                "coverage": 100 * e.final_coverage,
                "return": e.episode_return,
                "reports": sum(len(s.probed_users) for s in e.steps),
                "distinct_cells": int(np.count_nonzero(e.steps[-1].n)),
            }
            for e in episodes
        ]
    )


# --- intervals ----------------------------------------------------------------------------


def seed_episode_interval(frame: pd.DataFrame, column: str, confidence: float = 0.95) -> Interval:
    """The 95 % interval of the mean of a per-episode ``column`` over the crossed table
    [training seeds, episodes] (:func:`~sparsepilot.evaluation.stats.crossed_interval`),
    on the episodes every seed ran; rows of one episode are averaged first."""
    table = frame.pivot_table(
        index="train_seed", columns="seed", values=column, aggfunc="mean"
    ).dropna(axis=1)
    if table.size == 0:
        return Interval(np.nan, np.nan, np.nan, 0, 0, 0)
    return crossed_interval(table.to_numpy(), confidence)


def interval_by(
    rows: pd.DataFrame, column: str, by: str = "n", confidence: float = 0.95
) -> pd.DataFrame:
    """Per value of ``by``: the mean of ``column`` within each episode (training seed x
    seed), then the mean over those episodes with its t interval (episodes that hold no row
    of that value drop out). Columns ``by``, ``mean``, ``low``, ``high``, ``episodes``,
    ``rows``."""
    out = []
    for value, group in rows.groupby(by):
        per_episode = group.groupby(["train_seed", "seed"])[column].mean()
        interval = t_interval(per_episode.to_numpy(), confidence)
        out.append(
            {
                by: value,
                "mean": interval.mean,
                "low": interval.low,
                "high": interval.high,
                "episodes": len(per_episode),
                "rows": len(group),
            }
        )
    return pd.DataFrame(out, columns=[by, "mean", "low", "high", "episodes", "rows"])
