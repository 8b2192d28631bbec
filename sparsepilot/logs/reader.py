"""Read an episode log back into its run metadata and episode records."""

from __future__ import annotations

import json
import struct
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from mcap.exceptions import McapError
from mcap.reader import make_reader

from ..errors import ArtifactError
from ..records import EpisodeRecord, StepRecord

__all__ = ["EpisodeLog", "read_log", "log_channels"]

_RECORD_TOPICS = ("/run", "/episode", "/step")
#: What reading a damaged or foreign file can raise (beyond our own ArtifactError).
_READ_ERRORS = (
    McapError,
    OSError,
    EOFError,
    struct.error,
    ValueError,
    KeyError,
    TypeError,
    IndexError,
    AssertionError,
)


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
        for _, channel, message in make_reader(fh).iter_messages(
            topics=list(topics), log_time_order=False
        ):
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
            return dict(
                Counter(
                    channel.topic
                    for _, channel, _ in make_reader(fh).iter_messages(log_time_order=False)
                )
            )
    except FileNotFoundError:
        raise ArtifactError(f"no episode log at {str(path)!r}.") from None
    except ArtifactError:
        raise
    except _READ_ERRORS as exc:
        raise _damaged(path, exc) from None


def _step(m: dict[str, Any]) -> StepRecord:
    return StepRecord(
        t=int(m["t"]),
        action=np.asarray(m["action"], np.float32),
        uavs=np.asarray(m["uavs"], float).reshape(-1, 3),
        probed_cells=tuple(int(c) for c in m["probed_cells"]),
        probed_users=tuple(int(u) for u in m["probed_users"]),
        reported_rss_dbm=tuple(float(r) for r in m["reported_rss_dbm"]),
        distinct_cells=int(m["distinct_cells"]),
        belief=np.asarray(m["belief"], np.float32),
        best_rss_dbm=np.asarray(m["best_rss_dbm"], float),
        serving=np.asarray(m["serving"], np.int64),
        coverage=float(m["coverage"]),
        reward=float(m["reward"]),
        reward_terms={k: float(v) for k, v in m["reward_terms"].items()},
        invalid=int(m["invalid"]),
    )


def _record(m: dict[str, Any], steps: list[StepRecord]) -> EpisodeRecord:
    return EpisodeRecord(
        method=m["method"],
        seed=int(m["seed"]),
        users=np.asarray(m["users"], float).reshape(-1, 2),
        initial_uavs=np.asarray(m["initial_uavs"], float).reshape(-1, 3),
        initial_best_rss_dbm=np.asarray(m["initial_best_rss_dbm"], float),
        initial_serving=np.asarray(m["initial_serving"], np.int64),
        initial_coverage=float(m["initial_coverage"]),
        n_transmitters=int(m["n_transmitters"]),
        probing_measurements=int(m["probing_measurements"]),
        steps=tuple(sorted(steps, key=lambda s: s.t)),
    )


def _assemble(path: Path, messages) -> EpisodeLog:
    run: dict[str, Any] | None = None
    episodes: dict[int, dict[str, Any]] = {}  # the /episode messages by episode
    steps: dict[int, list[StepRecord]] = {}  # the /step messages by episode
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
            raise _bad(
                path,
                f"episode {index} (seed {m['seed']}) has {len(mine)} of its {m['horizon']} steps",
            )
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
