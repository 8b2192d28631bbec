"""The theory study's tables, from its rows (:mod:`sparsepilot.evaluation.theory`): Lemma 1's
errors against the radii, Lemma 2's regret against its rate (its constant fitted) and
UCB1's bound, Theorem 1's gaps against the belief's error. Every interval and its text is
:mod:`sparsepilot.evaluation.stats`'s."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..evaluation.stats import Interval, crossed_interval
from ..evaluation.theory import Constants, hoeffding_radius, interval_by, seed_episode_interval
from ..figures.theory import PROBING_ORDER
from .result import Table

__all__ = ["lemma1_tables", "lemma2_tables", "theorem1_tables", "READING_LABELS"]

#: The ideal-belief readings of Theorem 1, as its table names them.
READING_LABELS = {
    "ideal-probed": "B true at the probed cells (n_m >= 1)",
    "ideal-occupied": "B true at every occupied cell",
}
_ERRORS = {
    "err_q": "|q − μ(t)|",
    "err_q_probed": "|q − μ at its probes|",
    "err_outage": "|ô − o(t)|",
    "err_deficiency": "|d̂ − d(t)|",
}


def _text(interval: Interval) -> str:
    """An interval as the statistics module writes it; ``-`` where there is no mean."""
    return str(interval) if np.isfinite(interval.mean) else "-"


def _by_count(table: pd.DataFrame, n: int) -> str:
    """The t interval over episodes of :func:`interval_by` at ``n`` probes, as text."""
    if n not in table.index:
        return "-"
    row = table.loc[n]
    episodes = int(row["episodes"])
    return _text(Interval(row["mean"], row["low"], row["high"], episodes - 1, episodes, 1))


def _strategies(rows: pd.DataFrame) -> list[tuple[str, pd.DataFrame]]:
    """(label, rows) per probing strategy present, in the figures' order."""
    return [
        (label, rows[rows["probing"] == probing])
        for probing, (label, _) in PROBING_ORDER.items()
        if (rows["probing"] == probing).any()
    ]


def lemma1_tables(rows: pd.DataFrame, c: Constants) -> list[Table]:
    """Lemma 1's errors per probe count against its radii, and how often they exceed them.

    ``rows``: :func:`~sparsepilot.evaluation.theory.lemma1_rows` of the estimated runs."""
    counts = range(1, int(rows["n"].max()) + 1)
    heads = [f"n = {n}" for n in counts]
    radii = [
        [
            "",
            "Lemma 1's radius sqrt(log(2 N_g²/δ)/(2n))",
            *(f"{hoeffding_radius(n, c.delta, c.n_cells):.2f}" for n in counts),
        ],
        [
            "",
            "one cell's radius sqrt(log(2/δ)/(2n))",
            *(f"{hoeffding_radius(n, c.delta):.2f}" for n in counts),
        ],
    ]
    errors, over = [], []
    for label, part in _strategies(rows):
        for column, name in _ERRORS.items():
            table = interval_by(part, column).set_index("n")
            errors.append([label, name, *(_by_count(table, n) for n in counts)])
        exceeds = part["err_q"] > part["bound"]
        decisions = part.assign(over=exceeds).groupby(["train_seed", "seed", "t"])["over"].any()
        complete = part[part["complete"]]
        worst = (
            complete[["err_outage", "err_deficiency"]].max().max()
            if len(complete)
            else float("nan")
        )
        over.append(
            [
                label,
                len(part),
                int(exceeds.sum()),
                f"{int(decisions.sum())} / {len(decisions)}",
                f"{(part['err_q'] > part['bound_cell']).mean():.1%} / "
                f"{(part['err_q_probed'] > part['bound_cell']).mean():.1%}",
                f"{part[part['fresh']]['err_belief'].mean():.3f} / "
                f"{part[~part['fresh']]['err_belief'].mean():.3f}",
                f"{len(complete)}: {worst:.3f}",
            ]
        )
    return [
        (
            f"Lemma 1 (delta = {c.delta:g}, N_g = {c.grid_size}): mean error over the cells "
            f"with n_m >= 1 after each probe [95 % t interval over episodes], against the "
            f"cell's true values over all its users at that decision",
            pd.DataFrame(radii + errors, columns=["probing", "error", *heads]),
        ),
        (
            "Lemma 1: the cell-decisions whose error exceeds the radii",
            pd.DataFrame(
                over,
                columns=[
                    "probing",
                    "cell-decisions",
                    "cells > Lemma 1's radius (|q − μ(t)|)",
                    "decisions with any cell over it",
                    "cells > one cell's radius: vs μ(t) / vs μ at its probes",
                    "belief error (ô, d̂ mean), probed at t / stale",
                    "complete probes (every user reported): count, max belief error",
                ],
            ),
        ),
    ]


def _paired(frame: pd.DataFrame, column: str, a: str, b: str) -> Interval | None:
    """Probing ``a`` minus ``b`` in ``column``, paired by training seed and episode."""
    x = frame[frame["probing"] == a].pivot_table(index="train_seed", columns="seed", values=column)
    y = frame[frame["probing"] == b].pivot_table(index="train_seed", columns="seed", values=column)
    seeds, episodes = x.index.intersection(y.index), x.columns.intersection(y.columns)
    if len(seeds) == 0 or len(episodes) == 0:
        return None
    return crossed_interval((x.loc[seeds, episodes] - y.loc[seeds, episodes]).to_numpy())


def _rate_constant(part: pd.DataFrame) -> float:
    """The constant ``k`` of Lemma 2's rate that fits the regret: the least-squares
    ``R_t ≈ k Σ ln t/Δ_m`` over every step after the first (the rate is 0 at t = 1) of
    ``part``'s episodes. The lemma gives the rate up to an unstated constant, so the rate
    is a shape to fit, not a bound to exceed; NaN where the rate is 0 throughout."""
    later = part[part["t"] > 1]
    x, y = later["bound_log"].to_numpy(float), later["cumulative"].to_numpy(float)
    denominator = float(x @ x)
    return float(x @ y) / denominator if denominator > 0 else float("nan")


def lemma2_tables(rows: pd.DataFrame, c: Constants) -> list[Table]:
    """Lemma 2's cumulative regret against its bounds, and its paired differences between
    probing strategies. ``rows``: :func:`~sparsepilot.evaluation.theory.lemma2_rows`."""
    horizon = int(rows["t"].max())
    regret = []
    for label, part in _strategies(rows):
        final, first = part[part["t"] == horizon], part[part["t"] == 1]
        regret.append(
            [
                label,
                _text(seed_episode_interval(final, "cumulative")),
                _text(seed_episode_interval(final, "cumulative_fixed")),
                _text(seed_episode_interval(first, "regret")),
                _text(seed_episode_interval(final, "regret")),
                f"{part['overlap'].mean():.2f}",
                f"{final['oracle_cumulative'].mean():.2f}",
                f"{final['bound_log'].mean():.1f} [{final['bound_log'].min():.1f}]",
                f"{_rate_constant(part):.3f}",
                f"{final['bound_auer'].mean():.0f}",
            ]
        )
    final = rows[rows["t"] == horizon]
    paired = [
        [f"{PROBING_ORDER[a][0]} − {PROBING_ORDER[b][0]}", str(interval)]
        for a, b in (("ucb", "random"), ("ucb", "epsilon-greedy"))
        if (interval := _paired(final, "cumulative", a, b)) is not None
    ]
    return [
        (
            f"Lemma 2 (K_c = {c.cells_per_step}, T = {horizon}): cumulative regret R_T "
            f"[95 % interval, crossed over seeds x episodes]; the bound at the episode's "
            f"mean μ_m (Δ_m to the K_c-th largest)",
            pd.DataFrame(
                regret,
                columns=[
                    "probing",
                    "R_T, oracle per decision",
                    "R_T, lemma's fixed S*",
                    "regret at t = 1",
                    "regret at t = T",
                    "oracle cells hit per decision (of K_c)",
                    "oracle's Σ μ (ceiling of R_T)",
                    "the lemma's rate Σ ln T/Δ_m, mean [min]",
                    "rate's constant, fitted",
                    "UCB1 bound (Auer), mean",
                ],
            ),
        ),
        (
            "Lemma 2: paired difference of R_T (oracle per decision) between probing strategies",
            pd.DataFrame(paired, columns=["probing", "mean [95 % CI]"]),
        ),
    ]


def theorem1_tables(rows: pd.DataFrame, c: Constants) -> list[Table]:
    """Theorem 1's coverage and return gaps, ideal belief minus estimated, against the
    estimated belief's error. ``rows``: :func:`~sparsepilot.evaluation.theory.theorem1_rows`."""
    gaps = []
    for belief, label in READING_LABELS.items():
        part = rows[rows["belief"] == belief]
        if part.empty:
            continue
        cov = seed_episode_interval(part, "coverage_gap")
        ret = seed_episode_interval(part, "return_gap")
        term, distance = part["term"].mean(), part["distance"].mean()
        per_seed = " / ".join(
            f"{v:+.1f}" for v in part.groupby("train_seed")["coverage_gap"].mean()
        )
        gaps.append(
            [
                label,
                f"{part['coverage_estimated'].mean():.1f} → {part['coverage_ideal'].mean():.1f}",
                _text(cov),
                per_seed,
                f"{part['coverage_gap'].abs().mean():.1f}",
                _text(ret),
                f"{part['belief_error'].mean():.3f}",
                f"{term:.3f}",
                f"{abs(cov.mean) / term:.2f} [{part['lb_needed'].max():.1f}]",
                f"{abs(ret.mean) / term:.2f} [{part['lb_needed_return'].max():.1f}]",
                f"{distance:.3f}",
                f"{abs(cov.mean) / distance:.0f}",
            ]
        )
    return [
        (
            f"Theorem 1 (the SparsePilot model of each training seed, delta = {c.delta:g}): "
            f"ideal − estimated, paired by seed and episode [95 % interval, crossed]; "
            f"‖B − B̂‖₁,w and the term Σ w_m sqrt(log(2 N_g²/δ)/(2 n_m)) (w_m: users' share "
            f"of the probed cells) of the estimated run, mean over decisions",
            pd.DataFrame(
                gaps,
                columns=[
                    "ideal belief",
                    "coverage, estimated → ideal [%]",
                    "coverage gap [pp]",
                    "gap per training seed [pp]",
                    "mean |gap| per episode [pp]",
                    "return gap",
                    "‖B − B̂‖₁,w at the probed cells",
                    "the term",
                    "L_B the theorem needs (coverage in pp): |mean gap| / term [max over episodes]",
                    "same, return",
                    "distance of this B to B̂ (user-density w)",
                    "L_B Assumption 1 needs: |mean gap| / distance [pp]",
                ],
            ),
        )
    ]
