"""Per-episode metrics (SPEC section 7) and their summaries: mean +- std, paired CIs."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

from ..env.network import state_from_serving
from .methods import METHODS
from .rollout import EpisodeRecord

__all__ = ["METRICS", "episode_metrics", "summary_table", "cross_city_table", "paired_table"]

#: metric column -> (label, unit, format)
METRICS = {
    "coverage": ("coverage", "%", "{:.2f}"),
    "coverage_gain": ("coverage gain", "pp", "{:.2f}"),
    "mean_rss_dbm": ("mean RSS", "dBm", "{:.2f}"),
    "p10_rss_dbm": ("10th-pct RSS", "dBm", "{:.2f}"),
    "reward": ("episode reward", "", "{:.2f}"),
    "fairness": ("Jain's fairness", "", "{:.3f}"),
    "load_variance": ("load variance", "", "{:.4f}"),
    "measurements": ("measurements", "", "{:.2f}"),
}


def episode_metrics(record: EpisodeRecord, threshold_dbm: float, percentile: float
                    ) -> dict[str, float]:
    """The metrics of one episode, all from its record (so a log can recompute them).

    Coverage and its gain are in percent and percentage points; RSS values are of the final
    step; fairness and load variance are over the transmitters that serve anyone at the end.
    """
    final = record.steps[-1]
    state = state_from_serving(final.best_rss_dbm, final.serving, record.n_transmitters,
                               threshold_dbm, percentile)
    n_users, steps = len(record.users), len(record.steps)
    measurements = METHODS[record.method].measurements(record.probing_measurements, n_users,
                                                       steps)
    return {"coverage": 100 * state.coverage,
            "coverage_gain": 100 * (state.coverage - record.initial_coverage),
            "initial_coverage": 100 * record.initial_coverage,
            "mean_rss_dbm": state.mean_rss_dbm, "p10_rss_dbm": state.percentile_dbm,
            "reward": float(sum(s.reward for s in record.steps)),
            "fairness": state.fairness, "load_variance": state.load_variance,
            "measurements": float(measurements),
            "measurement_share": measurements / (n_users * steps),
            "invalid": float(sum(s.invalid for s in record.steps))}


def _mean_std(frame: pd.DataFrame, keys: list[str], metrics) -> pd.DataFrame:
    grouped = frame.groupby(keys, sort=False)[list(metrics)]
    out = grouped.mean().add_suffix("_mean").join(grouped.std(ddof=1).add_suffix("_std"))
    out["episodes"] = grouped.size()
    return out.reset_index()


def summary_table(episodes: pd.DataFrame, keys=("city", "method")) -> pd.DataFrame:
    """Mean and std across episodes for every ``keys`` group."""
    return _mean_std(episodes, list(keys), METRICS)


def cross_city_table(episodes: pd.DataFrame, extra_keys=()) -> pd.DataFrame:
    """Per method: the mean over cities of the per-city means, and the std across those
    city means (how the probing table reports it)."""
    keys = list(extra_keys) + ["method"]
    per_city = episodes.groupby(keys + ["city"], sort=False)[list(METRICS)].mean()
    grouped = per_city.groupby(keys, sort=False)
    out = grouped.mean().add_suffix("_mean").join(grouped.std(ddof=1).add_suffix("_std"))
    out["cities"] = grouped.size()
    return out.reset_index()


def paired_table(episodes: pd.DataFrame, reference: str = "sparsepilot",
                 metrics=("coverage", "mean_rss_dbm"), confidence: float = 0.95,
                 keys=("city",)) -> pd.DataFrame:
    """Paired differences ``method - reference`` over episodes with the same seed, with a
    Student-t confidence interval, per ``keys`` group and over all cities together."""
    rows = []
    frames = [(dict(zip(keys, k if isinstance(k, tuple) else (k,))), g)
              for k, g in episodes.groupby(list(keys), sort=False)]
    frames.append(({k: "all" for k in keys}, episodes))
    for where, frame in frames:
        ref = frame[frame["method"] == reference].set_index(list(keys) + ["seed"])
        if ref.empty:
            continue
        for method, g in frame[frame["method"] != reference].groupby("method", sort=False):
            g = g.set_index(list(keys) + ["seed"])
            common = g.index.intersection(ref.index)
            for metric in metrics:
                d = (g.loc[common, metric] - ref.loc[common, metric]).to_numpy()
                n = len(d)
                half = (stats.t.ppf(0.5 + confidence / 2, n - 1) * d.std(ddof=1) / np.sqrt(n)
                        if n > 1 else np.nan)
                rows.append({**where, "method": method, "reference": reference,
                             "metric": metric, "pairs": n, "mean_diff": d.mean(),
                             "ci_low": d.mean() - half, "ci_high": d.mean() + half})
    return pd.DataFrame(rows)
