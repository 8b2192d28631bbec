"""Per-episode metrics (the paper's, its Sec. V-A) and their summaries over training seeds
and episodes: means with their intervals across seeds, the paper's across-episode std,
paired CIs."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..env.network import LOAD_USERS, state_from_serving
from ..methods import METHODS
from ..records import EpisodeRecord
from .stats import crossed_interval, t_interval

__all__ = [
    "METRICS",
    "NO_SEED",
    "episode_metrics",
    "summary_table",
    "city_average",
    "city_spread",
    "cross_city_table",
    "paired_differences",
    "paired_table",
    "REWARD_TERMS",
]

#: The reward's weighted terms (:func:`sparsepilot.env.reward.reward_terms`), each summed
#: over an episode as ``return_<term>``.
REWARD_TERMS = (
    "coverage_gain",
    "percentile_gain",
    "mean_gain",
    "coverage",
    "percentile",
    "load",
    "movement",
    "invalid",
)

#: metric column -> (label, unit, format)
METRICS = {
    "coverage": ("coverage", "%", "{:.2f}"),
    "coverage_gain": ("coverage gain", "pp", "{:.2f}"),
    "mean_rss_dbm": ("mean RSS", "dBm", "{:.2f}"),
    "p10_rss_dbm": ("10th-pct RSS", "dBm", "{:.2f}"),
    "reward": ("episode reward", "", "{:.2f}"),
    "fairness": ("Jain's fairness", "", "{:.3f}"),
    "load_variance": ("load variance", "users²", "{:.1f}"),
    "measurements": ("measurements", "", "{:.2f}"),
    "distinct_cells": ("distinct cells probed", "", "{:.2f}"),
}


def episode_metrics(
    record: EpisodeRecord,
    threshold_dbm: float,
    percentile: float,
    *,
    floor_dbm: float,
    load_users: str,
) -> dict[str, float]:
    """The metrics of one episode, all from its record (so a log can recompute them).

    Coverage and its gain are in percent and percentage points; RSS values are of the final
    step; fairness and load variance [users^2] are over the transmitters that serve anyone
    at the end, with loads counted as ``load_users`` says (``reward.load_users``), and
    under both definitions as ``fairness_<def>`` and ``load_variance_<def>``.
    ``distinct_cells``: probing cells probed at least once in the episode.
    ``return_<term>``: each weighted reward term summed over the steps
    (:data:`REWARD_TERMS`); ``final_z_m`` and ``final_radius_m``: the UAVs' mean altitude
    and mean horizontal distance from the region's centre at the end [m].
    """
    final = record.steps[-1]
    states = {
        users: state_from_serving(
            final.best_rss_dbm,
            final.serving,
            record.n_transmitters,
            threshold_dbm,
            percentile,
            floor_dbm=floor_dbm,
            load_users=users,
        )
        for users in LOAD_USERS
    }
    state = states[load_users]
    by_definition = {
        f"{name}_{users}": getattr(states[users], name)
        for users in LOAD_USERS
        for name in ("fairness", "load_variance")
    }
    n_users, steps = len(record.users), len(record.steps)
    measurements = METHODS[record.method].measurements(record.probing_measurements, n_users, steps)
    return {
        "coverage": 100 * state.coverage,
        "coverage_gain": 100 * (state.coverage - record.initial_coverage),
        "initial_coverage": 100 * record.initial_coverage,
        "mean_rss_dbm": state.mean_rss_dbm,
        "p10_rss_dbm": state.percentile_dbm,
        "reward": float(sum(s.reward for s in record.steps)),
        "fairness": state.fairness,
        "load_variance": state.load_variance,
        **by_definition,
        "measurements": float(measurements),
        "distinct_cells": float(record.steps[-1].distinct_cells),
        "measurement_share": measurements / (n_users * steps),
        "invalid": float(sum(s.invalid for s in record.steps)),
        # The return term by term (each weighted, summed over the steps), and where the UAVs
        # end: what a return is made of, and how high and how far out a policy flies.
        **{
            f"return_{term}": float(sum(s.reward_terms.get(term, 0.0) for s in record.steps))
            for term in REWARD_TERMS
        },
        "final_z_m": float(final.uavs[:, 2].mean()),
        "final_radius_m": float(np.linalg.norm(final.uavs[:, :2], axis=1).mean()),
    }


#: ``train_seed`` of a method that is not trained (a baseline).
NO_SEED = -1


def _seed_summary(
    per_seed: pd.DataFrame, keys: list[str], metrics, confidence: float
) -> pd.DataFrame:
    """Per ``keys``: the mean over seeds of ``per_seed``'s values and a t interval across
    seeds (NaN with one seed)."""
    rows = []
    for key, g in per_seed.groupby(keys, sort=False):
        row = dict(zip(keys, key if isinstance(key, tuple) else (key,)))
        for metric in metrics:
            interval = t_interval(g[metric].to_numpy(), confidence)
            row |= {
                f"{metric}_mean": interval.mean,
                f"{metric}_ci_low": interval.low,
                f"{metric}_ci_high": interval.high,
            }
        row["seeds"] = len(g)
        rows.append(row)
    return pd.DataFrame(rows)


def summary_table(
    episodes: pd.DataFrame, keys=("city", "method"), confidence: float = 0.95
) -> pd.DataFrame:
    """Per ``keys`` group: the mean over training seeds of each seed's mean over episodes
    (``_mean``), the 95 % interval of it across seeds (``_ci_low``, ``_ci_high``; NaN for a
    baseline or one seed) and the across-episode std, averaged over seeds (``_std``, the
    paper's)."""
    keys, metrics = list(keys), [m for m in METRICS if m in episodes]
    grouped = episodes.groupby(keys + ["train_seed"], sort=False)[metrics]
    out = _seed_summary(grouped.mean().reset_index(), keys, metrics, confidence)
    std = grouped.std(ddof=1).groupby(level=list(range(len(keys))), sort=False).mean()
    out = out.merge(std.add_suffix("_std").reset_index(), on=keys, how="left")
    out["episodes"] = (
        grouped.size().groupby(level=list(range(len(keys))), sort=False).mean().to_numpy()
    )
    return out


def city_average(episodes: pd.DataFrame, keys, metrics) -> pd.DataFrame:
    """The cross-city average: per ``keys`` and training seed, the mean over cities of the
    per-city means of ``metrics`` (one definition for the tables, figures and report).

    Returns
    -------
    pandas.DataFrame
        Columns ``keys``, ``train_seed`` and one per metric (in the metric's unit), in the
        order the groups first appear.
    """
    keys = list(keys)
    per_city = episodes.groupby(keys + ["train_seed", "city"], sort=False)[list(metrics)].mean()
    return per_city.groupby(level=list(range(len(keys) + 1)), sort=False).mean().reset_index()


def city_spread(episodes: pd.DataFrame, keys, metrics) -> pd.DataFrame:
    """How far the cities lie apart around :func:`city_average`: per ``keys``, the std
    (``ddof=1``; NaN for one city) across the per-city means of ``metrics`` (each over
    every training seed's episodes), as the paper's tables give it.

    Returns
    -------
    pandas.DataFrame
        Columns ``keys``, one per metric (the std, in the metric's unit) and ``cities``
        (how many city means), in the order the groups first appear.
    """
    keys = list(keys)
    per_city = episodes.groupby(keys + ["city"], sort=False)[list(metrics)].mean()
    by_key = per_city.groupby(level=list(range(len(keys))), sort=False)
    return by_key.std(ddof=1).assign(cities=by_key.size()).reset_index()


def cross_city_table(
    episodes: pd.DataFrame, extra_keys=(), confidence: float = 0.95
) -> pd.DataFrame:
    """Per method: the cross-city average (mean over seeds of each seed's mean over cities
    of the per-city means), its 95 % interval across seeds, and the std across the city
    means (how the paper's probing table reports it)."""
    keys = list(extra_keys) + ["method"]
    metrics = [m for m in METRICS if m in episodes]
    out = _seed_summary(city_average(episodes, keys, metrics), keys, metrics, confidence)
    spread = city_spread(episodes, keys, metrics)
    return out.merge(spread.rename(columns={m: f"{m}_std" for m in metrics}), on=keys, how="left")


def paired_differences(
    frame: pd.DataFrame, method: str, reference: str, metric: str, episode_keys
) -> pd.DataFrame:
    """``method - reference`` as a table ``[training seed, episode]``.

    Episodes pair on ``episode_keys`` (e.g. city and seed); two learned methods also pair
    on the training seed, and a baseline (no seed) pairs with every seed of the other.
    """
    episode_keys = list(episode_keys)
    columns = episode_keys + ["train_seed", metric]
    a = frame.loc[frame["method"] == method, columns]
    b = frame.loc[frame["method"] == reference, columns]
    both_learned = bool((a["train_seed"] != NO_SEED).any() and (b["train_seed"] != NO_SEED).any())
    merged = a.merge(
        b, on=episode_keys + (["train_seed"] if both_learned else []), suffixes=("", "@ref")
    )
    if not both_learned:  # the learned side's seed names the row (a baseline's is NO_SEED)
        merged["train_seed"] = np.maximum(merged["train_seed"], merged["train_seed@ref"])
    merged["d"] = merged[metric] - merged[metric + "@ref"]
    return merged.pivot_table(
        index="train_seed", columns=episode_keys, values="d", aggfunc="first"
    ).dropna(axis=1)


def paired_table(
    episodes: pd.DataFrame,
    reference: str = "sparsepilot",
    metrics=("coverage", "mean_rss_dbm"),
    confidence: float = 0.95,
    keys=("city",),
) -> pd.DataFrame:
    """Paired differences ``method - reference`` per ``keys`` group and over all cities
    together, with the 95 % interval of :func:`~.stats.crossed_interval` over training
    seeds and episodes (``pairs`` episodes x ``seeds``)."""
    keys = list(keys)
    rows = []
    frames = [
        (dict(zip(keys, k if isinstance(k, tuple) else (k,))), g, ["seed"])
        for k, g in episodes.groupby(keys, sort=False)
    ]
    others = [k for k in keys if k != "city"]
    for k, g in episodes.groupby(others, sort=False) if others else [((), episodes)]:
        where = dict(zip(others, k if isinstance(k, tuple) else (k,)))
        frames.append(
            (
                {**where, "city": "all"} if "city" in keys else where,
                g,
                ["city", "seed"] if "city" in keys else ["seed"],
            )
        )
    for where, frame, episode_keys in frames:
        if reference not in set(frame["method"]):
            continue
        for method in dict.fromkeys(frame["method"]):
            if method == reference:
                continue
            for metric in metrics:
                table = paired_differences(frame, method, reference, metric, episode_keys)
                if table.size == 0:
                    continue
                interval = crossed_interval(table.to_numpy(), confidence)
                rows.append(
                    {
                        **where,
                        "method": method,
                        "reference": reference,
                        "metric": metric,
                        "pairs": interval.episodes,
                        "seeds": interval.seeds,
                        "mean_diff": interval.mean,
                        "ci_low": interval.low,
                        "ci_high": interval.high,
                    }
                )
    return pd.DataFrame(rows)
