"""The full profile's run time per stage, from a finished (or partial) `dvc repro`, and the
projection to 4 and 16 Ray nodes from the measured tasks (issue 16 targets).

A stage's wall time is the time between its outputs being written and the previous
stage's (DVC runs one stage at a time; ``dvc.lock`` lists the stages; an output's time is
its manifest's modification time, else its newest file's); the first stage
starts at ``--start`` (the driver's first timestamp), and a stage written before it (not
rerun) is left out. The projection schedules each stage's tasks, longest first, on nodes
of ``--workers`` workers, stage after stage: a training stage's tasks are its seeds (each
model's own measured time, a resumed one's scaled up to the whole training from the rest's
rate, and marked); an evaluation stage's are its shards (city x method x variant x
training seed), each taken as the stage's time x workers / shards, which assumes the
shards were balanced on the workers that ran them; any other stage is one task.

    python benchmarks/full_run_times.py --artifacts ../run/artifacts --lock ../run/dvc.lock
        --start 2026-12-15T07:52:00Z [--workers 2]
"""

from __future__ import annotations

import argparse
import json
from datetime import UTC, datetime
from pathlib import Path

import yaml
from bench_executor import makespan

from sparsepilot.artifacts import MANIFEST

NODES = (1, 4, 16)


def _written(path: Path) -> float | None:
    """When a stage's output was written [s since the epoch]: its manifest's modification
    time, else its newest file's."""
    if path.is_dir() and (path / MANIFEST).is_file():
        return (path / MANIFEST).stat().st_mtime
    if path.is_dir():
        files = [f.stat().st_mtime for f in path.rglob("*") if f.is_file()]
        return max(files) if files else None
    return path.stat().st_mtime if path.exists() else None


def _tasks(stage: str, outs: list[Path], seconds: float, workers: int) -> list[float]:
    """The stage's tasks [s] (see the module's docstring)."""
    if stage.startswith("train@"):
        models = []
        for folder in sorted(outs[0].glob("seed-*")):
            if (folder / MANIFEST).is_file():
                s = json.loads((folder / MANIFEST).read_text())["summary"]
                rest = s["steps"] - s.get("resumed_from_step", 0)
                models.append(s["seconds"] * s["steps"] / rest if rest else 0.0)
        return models or [seconds]
    if stage.startswith("eval@") and (outs[0] / MANIFEST).is_file():
        manifest = json.loads((outs[0] / MANIFEST).read_text())
        logs = outs[1] if len(outs) > 1 else None
        shards = len(list(logs.glob("*.mcap"))) if logs is not None and logs.is_dir() else 0
        if shards:
            return [seconds * min(workers, shards) / shards] * shards
        return [float(manifest["summary"].get("seconds", seconds))]
    return [seconds]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--artifacts", type=Path, default=Path("artifacts"))
    parser.add_argument("--lock", type=Path, default=Path("dvc.lock"))
    parser.add_argument("--start", required=True,
                        help="when the run began, ISO 8601 (the driver's first timestamp)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    root = args.lock.resolve().parent
    lock = yaml.safe_load(args.lock.read_text())["stages"]
    done = []
    start = datetime.fromisoformat(args.start.replace("Z", "+00:00")).timestamp()
    for stage, entry in lock.items():
        outs = [root / o["path"] for o in entry.get("outs", [])]
        times = [t for t in (_written(o) for o in outs) if t is not None]
        if times and max(times) >= start:
            done.append((max(times), stage, outs))
    done.sort()
    previous = start
    totals = dict.fromkeys(NODES, 0.0)
    print(f"{'stage':34} {'wall':>9} {'tasks':>6} "
          + " ".join(f"{f'{k} node(s)':>11}" for k in NODES))
    wall = 0.0
    for written, stage, outs in done:
        seconds = written - previous
        previous = written
        wall += seconds
        tasks = _tasks(stage, outs, seconds, args.workers)
        resumed = stage.startswith("train@") and any(
            json.loads((f / MANIFEST).read_text())["summary"].get("resumed_from_step")
            for f in outs[0].glob("seed-*") if (f / MANIFEST).is_file())
        stage += " (resumed)" if resumed else ""
        spans = {k: makespan(tasks, k * args.workers) for k in NODES}
        for k in NODES:
            totals[k] += spans[k]
        print(f"{stage:34} {seconds / 60:7.1f} m {len(tasks):>6} "
              + " ".join(f"{spans[k] / 60:9.1f} m" for k in NODES))
    print(f"{'total (' + str(len(done)) + ' stages)':34} {wall / 3600:7.2f} h {'':>6} "
          + " ".join(f"{totals[k] / 3600:9.2f} h" for k in NODES))
    print(f"\nmeasured here with {args.workers} local workers; the node columns schedule the "
          f"same tasks on nodes of {args.workers} workers (1 node: the tasks packed as a "
          f"perfect local run would, so it can be below the measured wall time); run at "
          f"{datetime.now(UTC):%Y-%m-%dT%H:%MZ}")


if __name__ == "__main__":
    main()
