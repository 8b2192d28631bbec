"""Recompute an episode log's metrics from its records alone and check them against the
eval table (``sparsepilot logs replay``)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import ArtifactError
from ..logs.reader import EpisodeLog
from .metrics import METRICS, episode_metrics

__all__ = ["replay_metrics", "check_replay", "KEYS"]

#: Columns that identify an episode in the eval table.
KEYS = ["city", "method", "variant", "train_seed", "seed"]


def replay_metrics(log: EpisodeLog) -> pd.DataFrame:
    """One row per episode (city, method, variant, seed, every metric), recomputed with
    :func:`~sparsepilot.evaluation.metrics.episode_metrics` from the logged records alone."""
    run = log.run
    rows = [
        {
            "city": run["city"],
            "method": record.method,
            "variant": run["variant"],
            "train_seed": int(run["train_seed"]),
            "seed": int(record.seed),
            **episode_metrics(
                record,
                float(run["threshold_dbm"]),
                float(run["percentile"]),
                floor_dbm=float(run["rss_floor_dbm"]),
                load_users=run["load_users"],
            ),
        }
        for record, _ in log.episodes
    ]
    return pd.DataFrame(rows, columns=None if rows else KEYS)


def check_replay(replayed: pd.DataFrame, table: pd.DataFrame, tol: float = 1e-6) -> pd.DataFrame:
    """Mismatches between replayed metrics and an eval table.

    Rows are matched on :data:`KEYS`; every metric of
    :data:`~sparsepilot.evaluation.metrics.METRICS` present in both frames is compared with
    ``|a - b| <= tol * (1 + |b|)`` (NaN equals NaN). A replayed episode missing from the
    table is a mismatch too (``metric`` ``"<row>"``).

    Returns
    -------
    DataFrame
        ``city, method, variant, train_seed, seed, metric, replayed, table``; empty when
        all agree.
    """
    missing = [k for k in KEYS if k not in table.columns]
    if missing:
        raise ArtifactError(f"the eval table lacks the column(s) {', '.join(missing)}.")
    metrics = [m for m in METRICS if m in table.columns and m in replayed.columns]
    if not metrics:
        raise ArtifactError(f"the eval table has none of the metric columns {', '.join(METRICS)}.")
    columns = KEYS + ["metric", "replayed", "table"]
    if replayed.empty:
        return pd.DataFrame(columns=columns)
    right = table[KEYS + metrics].copy()
    left = replayed[KEYS + metrics].copy()
    for frame in (left, right):
        frame["seed"] = frame["seed"].astype(np.int64)
        frame["train_seed"] = frame["train_seed"].astype(np.int64)
        for column in ("city", "method", "variant"):
            frame[column] = frame[column].astype(str)
    # A re-run eval may have appended rows: the last one of a key is the current one.
    right = right.drop_duplicates(KEYS, keep="last")
    merged = left.merge(right, on=KEYS, how="left", suffixes=("", "@table"), indicator=True)
    rows = []
    for _, row in merged.iterrows():
        key = {k: row[k] for k in KEYS}
        if row["_merge"] == "left_only":
            rows.append({**key, "metric": "<row>", "replayed": np.nan, "table": np.nan})
            continue
        for metric in metrics:
            a, b = float(row[metric]), float(row[metric + "@table"])
            same = (np.isnan(a) and np.isnan(b)) or abs(a - b) <= tol * (1 + abs(b))
            if not same:
                rows.append({**key, "metric": metric, "replayed": a, "table": b})
    return pd.DataFrame(rows, columns=columns)
