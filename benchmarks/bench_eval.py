"""The cross-city evaluation's wall time once models and radio-map caches exist.

Runs ``sparsepilot eval --all-cities`` as the library does (7 methods x 7 cities x
``eval.episodes`` episodes, logs included) into a scratch artifact root that links the real
scenes, radio maps, UAV-map memo and models, and prints the time and the time per episode;
target < 5 min. Run it after one full evaluation has filled the UAV-map memo.

    python benchmarks/bench_eval.py [--artifacts artifacts] [--jobs 1]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from sparsepilot.config import load_params
from sparsepilot.evaluation.stage import evaluate_study
from sparsepilot.evaluation.studies import studies_from_params
from sparsepilot.studies.executors import executor_for


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--artifacts", type=Path, default=Path("artifacts"))
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--episodes", type=int, default=None)
    args = parser.parse_args()
    params = load_params()
    real = args.artifacts.resolve()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for stage in ("scenes", "radiomaps", "uav-maps", "models"):
            (root / stage).symlink_to(real / stage)
        start = time.perf_counter()
        result = evaluate_study(
            studies_from_params(params)["cross-city"],
            params,
            root,
            episodes=args.episodes,
            executor=executor_for(params, jobs=args.jobs),
        )
        seconds = time.perf_counter() - start
    n = len(result.episodes)
    print(
        f"eval --all-cities: {n} episodes ({result.episodes['city'].nunique()} cities x "
        f"{result.episodes['method'].nunique()} methods) in {seconds:.0f} s = "
        f"{seconds / 60:.1f} min, {1e3 * seconds / n:.0f} ms per episode, jobs={args.jobs} "
        f"(target 5 min)"
    )


if __name__ == "__main__":
    main()
