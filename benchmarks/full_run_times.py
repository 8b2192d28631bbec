"""The full profile's run time per stage, from the timestamped logs of a `dvc repro`
(``benchmarks/repro_timed.sh``; one log per part of the run, in order, where the run was cut short
and resumed), and the projection to 4 and 16 Ray nodes from the measured tasks (the cluster
targets).

A stage's wall time runs from DVC's "Running stage" line to its next "Updating lock file"
line; a stage cut short and run again later counts every part's time (and is marked).
The projection schedules each stage's tasks, longest first, on nodes of ``--workers``
workers, stage after stage: a training stage's tasks are its seeds (each model's own
measured time, from its manifest; a resumed one's scaled up to the whole training from the
rest's rate); an evaluation stage's are its shards (city x method x variant x
training seed), each taken as the stage's time x workers / shards, which assumes the shards
were balanced on the workers that ran them; the perfect-information study's are its
cities (each one's seconds, from its manifest, where that manifest is the logged run's);
a belief-value configuration's trainings (``belief-value-models@``) are its models as a
training stage's are, less those linked from the main run; any other stage is one task.
A belief-value-models stage the logs do not show (its trainings ran inside
``belief-value@`` before the two were separate stages, and ``dvc commit`` recorded them)
takes its time from its models' manifests, scheduled on the local workers, and is marked
so.

    python benchmarks/full_run_times.py pipeline/run-logs/*.log
        [--lock dvc.lock] [--workers 2] [--ended LOG=TIME ...] [--json]

``--json`` prints, instead of the table, each stage's wall time [s], parts (0: from its
manifests) and tasks [s] as one JSON object.
"""

from __future__ import annotations

import argparse
import json
import re
from datetime import datetime
from pathlib import Path

import yaml

from sparsepilot.artifacts import MANIFEST
from sparsepilot.studies.executors import makespan

NODES = (1, 4, 16)
_LINE = re.compile(r"^(\S+Z) (.*)$")
_RUNNING = re.compile(r"Running stage '([^']+)'")


def stage_seconds(lines: list[str]) -> dict[str, tuple[float, int]]:
    """Each finished stage's wall time [s] and the number of parts of the run it ran in, from the
    logs' lines in order (a new "driver start" ends a part; a stage run again after it
    finished counts its last run)."""
    finished: dict[str, float] = {}
    parts: dict[str, int] = {}
    cut_short: dict[str, float] = {}  # time spent in parts that ended mid-stage
    running: tuple[str, float] | None = None
    last = 0.0
    for line in lines:
        match = _LINE.match(line)
        if not match:
            continue
        when = datetime.fromisoformat(match[1].replace("Z", "+00:00")).timestamp()
        text = match[2]
        started = _RUNNING.search(text)
        if running is not None and (started or text == "driver start"):
            cut_short[running[0]] = cut_short.get(running[0], 0.0) + last - running[1]
            running = None
        if started:
            if started[1] in finished:  # run again (its code changed): that run replaces it
                parts[started[1]] = 0
            running = (started[1], when)
            parts[started[1]] = parts.get(started[1], 0) + 1
        elif text.startswith("Updating lock file") and running is not None:
            finished[running[0]] = cut_short.pop(running[0], 0.0) + when - running[1]
            running = None
        last = when
    return {stage: (seconds, parts[stage]) for stage, seconds in finished.items()}


def _tasks(stage: str, outs: list[Path], seconds: float, workers: int) -> list[float]:
    """The stage's tasks [s] (see the module's docstring)."""
    if stage.startswith(("train@", "belief-value-models@")):
        models = []
        pattern = "seed-*" if stage.startswith("train@") else "*/seed-*"  # [method/]seed
        for folder in sorted(outs[0].glob(pattern)):
            if (folder / MANIFEST).is_file() and not folder.is_symlink():
                s = json.loads((folder / MANIFEST).read_text())["summary"]
                rest = s["steps"] - s.get("resumed_from_step", 0)
                models.append(s["seconds"] * s["steps"] / rest if rest else 0.0)
        return models or [seconds]
    if stage == "perfect-information" and (outs[0] / MANIFEST).is_file():
        summary = json.loads((outs[0] / MANIFEST).read_text())["summary"]
        cities = summary.get("city_seconds")
        # Only the run the logs timed: an output from another run says nothing of its tasks.
        same_run = abs(summary.get("seconds", 0.0) - seconds) <= max(0.1 * seconds, 30.0)
        return list(cities.values()) if cities and same_run else [seconds]
    if stage.startswith("eval@") and (outs[0] / MANIFEST).is_file():
        manifest = json.loads((outs[0] / MANIFEST).read_text())
        logs = outs[1] if len(outs) > 1 else None
        shards = len(list(logs.glob("*.mcap"))) if logs is not None and logs.is_dir() else 0
        if shards:
            return [seconds * min(workers, shards) / shards] * shards
        return [float(manifest["summary"].get("seconds", seconds))]
    return [seconds]


def _ended(values: list[str], logs: list[Path]) -> dict[Path, list[str]]:
    """``--ended`` as a closing log line per log (a line that starts or ends nothing)."""
    out: dict[Path, list[str]] = {}
    known = {log.resolve() for log in logs}
    for value in values:
        log, _, when = value.partition("=")
        path = Path(log).resolve()
        if path not in known:
            raise SystemExit(f"--ended {value!r}: {log!r} is not one of the logs given.")
        try:
            stamp = datetime.fromisoformat(when.replace("Z", "+00:00"))
        except ValueError:
            raise SystemExit(
                f"--ended {value!r}: {when!r} is not a UTC time like 2026-12-21T17:27:05Z."
            ) from None
        out[path] = [f"{stamp.strftime('%Y-%m-%dT%H:%M:%SZ')} part ended (--ended)"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "logs",
        type=Path,
        nargs="+",
        help="the timestamped logs of benchmarks/repro_timed.sh, in order",
    )
    parser.add_argument(
        "--lock",
        type=Path,
        default=Path("dvc.lock"),
        help="the run's lock file (its stages' outputs, beside it)",
    )
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--ended",
        action="append",
        default=[],
        metavar="LOG=TIME",
        help="when the part of the run LOG (one of the logs) records "
        "ended, where it was killed mid-stage before it logged that (UTC, "
        "ISO 8601; e.g. from the last file the stage wrote); repeatable",
    )
    parser.add_argument(
        "--json", action="store_true", help="print each stage's seconds, parts and tasks as JSON"
    )
    args = parser.parse_args()
    root = args.lock.resolve().parent
    lock = yaml.safe_load(args.lock.read_text())["stages"]
    ended = _ended(args.ended, args.logs)
    lines = [
        line
        for log in args.logs
        for line in log.read_text().splitlines() + ended.get(log.resolve(), [])
    ]
    stages = stage_seconds(lines)
    for stage in lock:
        if stage.startswith("belief-value-models@") and stage not in stages:
            outs = [root / out["path"] for out in lock[stage].get("outs", [])]
            tasks = _tasks(stage, outs, 0.0, args.workers)
            if sum(tasks):
                stages[stage] = (makespan(tasks, args.workers), 0)
    tasks = {}
    for stage, (seconds, _) in stages.items():
        outs = [root / out["path"] for out in lock.get(stage, {}).get("outs", [])]
        tasks[stage] = _tasks(stage, outs, seconds, args.workers) if outs else [seconds]
    if args.json:
        print(
            json.dumps(
                {
                    stage: {"seconds": seconds, "parts": parts, "tasks": tasks[stage]}
                    for stage, (seconds, parts) in stages.items()
                }
            )
        )
        return
    totals = dict.fromkeys(NODES, 0.0)
    print(
        f"{'stage':40} {'wall':>9} {'tasks':>6} " + " ".join(f"{f'{k} node(s)':>11}" for k in NODES)
    )
    wall = 0.0
    for stage, (seconds, parts) in stages.items():
        wall += seconds
        spans = {k: makespan(tasks[stage], k * args.workers) for k in NODES}
        for k in NODES:
            totals[k] += spans[k]
        label = stage + (f" ({parts} parts)" if parts > 1 else " (manifests)" if parts == 0 else "")
        print(
            f"{label:40} {seconds / 60:7.1f} m {len(tasks[stage]):>6} "
            + " ".join(f"{spans[k] / 60:9.1f} m" for k in NODES)
        )
    print(
        f"{'total (' + str(len(stages)) + ' stages)':40} {wall / 3600:7.2f} h {'':>6} "
        + " ".join(f"{totals[k] / 3600:9.2f} h" for k in NODES)
    )
    print(
        f"\nmeasured with {args.workers} local workers; the node columns schedule the "
        f"same tasks on nodes of {args.workers} workers (1 node: the tasks packed as a "
        f"perfect local run would, so it can be below the measured wall time)"
    )


if __name__ == "__main__":
    main()
