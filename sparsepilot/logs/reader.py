"""Read an episode log back into records, and recompute its metrics from them alone."""

from __future__ import annotations

import json
import struct
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from mcap.exceptions import McapError
from mcap.reader import make_reader

from ..errors import ArtifactError
from ..evaluation.metrics import METRICS, episode_metrics
from ..evaluation.rollout import EpisodeRecord, StepRecord

__all__ = ["EpisodeLog", "read_log", "log_channels", "replay_metrics", "check_replay", "KEYS"]

#: Columns that identify an episode in the eval table.
KEYS = ["city", "method", "variant", "train_seed", "seed"]
_RECORD_TOPICS = ("/run", "/episode", "/step")
#: What reading a damaged or foreign file can raise (beyond our own ArtifactError).
_READ_ERRORS = (McapError, OSError, EOFError, struct.error, ValueError, KeyError, TypeError,
                IndexError, AssertionError)


@dataclass(frozen=True)
class EpisodeLog:
    """A log as read back: the run metadata and every episode with its logged metrics."""

    run: dict[str, Any]
    episodes: tuple[tuple[EpisodeRecord, dict[str, float]], ...]


def _bad(path: Path, why: str) -> ArtifactError:
    return ArtifactError(f"{str(path)!r} is not a readable sparsepilot episode log: {why}.")


def _damaged(path: Path, exc: Exception) -> ArtifactError:
    return _bad(path, f"not an MCAP file, or a damaged one ({type(exc).__name__}: {exc})")


def _messages(path: Path, topics) -> Iterator[tuple[str, dict[str, Any]]]:
    with open(path, "rb") as fh:
        for _, channel, message in make_reader(fh).iter_messages(topics=list(topics),
                                                                log_time_order=False):
            yield channel.topic, json.loads(message.data)


def log_channels(path: str | Path) -> dict[str, int]:
    """Message count per channel of an MCAP file, from its summary (or a full scan)."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            summary = make_reader(fh).get_summary()
        if summary is not None and summary.statistics is not None:
            counts = summary.statistics.channel_message_counts
            return {c.topic: counts.get(cid, 0) for cid, c in summary.channels.items()}
        with open(path, "rb") as fh:
            return dict(Counter(channel.topic for _, channel, _ in
                                make_reader(fh).iter_messages(log_time_order=False)))
    except FileNotFoundError:
        raise ArtifactError(f"no episode log at {str(path)!r}.") from None
    except ArtifactError:
        raise
    except _READ_ERRORS as exc:
        raise _damaged(path, exc) from None


def _step(m: dict[str, Any]) -> StepRecord:
    return StepRecord(
        t=int(m["t"]), action=np.asarray(m["action"], np.float32),
        uavs=np.asarray(m["uavs"], float).reshape(-1, 3),
        probed_cells=tuple(int(c) for c in m["probed_cells"]),
        probed_users=tuple(int(u) for u in m["probed_users"]),
        reported_rss_dbm=tuple(float(r) for r in m["reported_rss_dbm"]),
        distinct_cells=int(m["distinct_cells"]), belief=np.asarray(m["belief"], np.float32),
        best_rss_dbm=np.asarray(m["best_rss_dbm"], float),
        serving=np.asarray(m["serving"], np.int64), coverage=float(m["coverage"]),
        reward=float(m["reward"]),
        reward_terms={k: float(v) for k, v in m["reward_terms"].items()},
        invalid=int(m["invalid"]))


def _record(m: dict[str, Any], steps: list[StepRecord]) -> EpisodeRecord:
    return EpisodeRecord(
        method=m["method"], seed=int(m["seed"]),
        users=np.asarray(m["users"], float).reshape(-1, 2),
        initial_uavs=np.asarray(m["initial_uavs"], float).reshape(-1, 3),
        initial_best_rss_dbm=np.asarray(m["initial_best_rss_dbm"], float),
        initial_serving=np.asarray(m["initial_serving"], np.int64),
        initial_coverage=float(m["initial_coverage"]), n_transmitters=int(m["n_transmitters"]),
        probing_measurements=int(m["probing_measurements"]),
        steps=tuple(sorted(steps, key=lambda s: s.t)))


def _assemble(path: Path, messages) -> EpisodeLog:
    run, episodes, steps = None, {}, {}
    for topic, m in messages:
        if topic == "/run":
            run = m
        elif topic == "/episode":
            episodes[int(m["episode"])] = m
        else:
            steps.setdefault(int(m["episode"]), []).append(_step(m))
    if run is None:
        raise _bad(path, "it has no /run message")
    out = []
    for index in sorted(episodes):
        m, mine = episodes[index], steps.get(index, [])
        # A log cut short (a crash mid-episode cannot leave one, but a copy can) is refused
        # rather than replayed into metrics of a shorter episode.
        if sorted(s.t for s in mine) != list(range(1, int(m["horizon"]) + 1)):
            raise _bad(path, f"episode {index} (seed {m['seed']}) has {len(mine)} of its "
                             f"{m['horizon']} steps")
        metrics = {k: float("nan") if v is None else float(v) for k, v in m["metrics"].items()}
        out.append((_record(m, mine), metrics))
    return EpisodeLog(run, tuple(out))


def read_log(path: str | Path) -> EpisodeLog:
    """Rebuild the run metadata and the episode records of an episode log.

    Raises
    ------
    ArtifactError
        If the file is missing, is not MCAP, is damaged, or lacks the log's channels.
    """
    path = Path(path)
    if not path.is_file():
        raise ArtifactError(f"no episode log at {str(path)!r}.")
    try:
        return _assemble(path, _messages(path, _RECORD_TOPICS))
    except ArtifactError:
        raise
    except _READ_ERRORS as exc:
        raise _damaged(path, exc) from None


def replay_metrics(log: EpisodeLog) -> pd.DataFrame:
    """One row per episode (city, method, variant, seed, every metric), recomputed with
    :func:`~sparsepilot.evaluation.metrics.episode_metrics` from the logged records alone."""
    run = log.run
    rows = [{"city": run["city"], "method": record.method, "variant": run["variant"],
             "train_seed": int(run["train_seed"]), "seed": int(record.seed),
             **episode_metrics(record, float(run["threshold_dbm"]), float(run["percentile"]),
                               floor_dbm=float(run["rss_floor_dbm"]),
                               load_users=run["load_users"])}
            for record, _ in log.episodes]
    return pd.DataFrame(rows, columns=None if rows else KEYS)


def check_replay(replayed: pd.DataFrame, table: pd.DataFrame, tol: float = 1e-6
                 ) -> pd.DataFrame:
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
        raise ArtifactError(f"the eval table has none of the metric columns "
                            f"{', '.join(METRICS)}.")
    columns = KEYS + ["metric", "replayed", "table"]
    if replayed.empty:
        return pd.DataFrame(columns=columns)
    right = table[KEYS + metrics].copy()
    left = replayed[KEYS + metrics].copy()
    for frame in (left, right):
        frame["seed"] = frame["seed"].astype(np.int64)
        frame["train_seed"] = frame["train_seed"].astype(np.int64)
        for key in ("city", "method", "variant"):
            frame[key] = frame[key].astype(str)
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
