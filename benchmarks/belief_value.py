"""The belief-value study (issue 15, section 3): SparsePilot against its no-information
twin, trained and evaluated with its belief held at the prior, per configuration.

A configuration is a profile over ``pipeline/params.yaml`` (see
``benchmarks/belief_value_models.py``, which trains its models). For one configuration this
evaluates SparsePilot, ``sparsepilot-noinfo``, the evaluation-only "no reports" variant and
Static on the same paired episodes of the training city and writes the tables to
``<artifacts>/eval/belief-value/<name>/``. ``--summarise`` reads every configuration's
episodes and writes the study's table (``<artifacts>/eval/belief-value-summary/``:
``table.md``, ``values.csv``, ``coverage.csv``).

    python benchmarks/belief_value_models.py --config one-hotspot [--seeds 0 1]
    python benchmarks/belief_value.py --config one-hotspot [--seeds 0 1] [--episodes 20]
    python benchmarks/belief_value.py --summarise
"""

from __future__ import annotations

import argparse
import shutil
import time
from pathlib import Path

import pandas as pd
from belief_value_models import TRAINED, configurations, executor_of, layout_of, params_of

from sparsepilot.artifacts import (ArtifactLayout, atomic_directory, atomic_write_bytes,
                                   json_bytes, run_first)
from sparsepilot.evaluation.metrics import paired_differences
from sparsepilot.evaluation.stage import evaluate_study
from sparsepilot.evaluation.stats import Interval, crossed_interval
from sparsepilot.evaluation.studies import Study

METHODS = ("static", "sparsepilot-blind", "sparsepilot-noinfo", "sparsepilot")
CONTRASTS = (("value of the belief (SparsePilot - trained without reports)", "sparsepilot",
              "sparsepilot-noinfo"),
             ("SparsePilot - its policy given no reports", "sparsepilot", "sparsepilot-blind"))


def _pays(interval: Interval) -> str:
    """"pays" where the whole 95 % interval is above zero, "hurts" where below."""
    if interval.low > 0:
        return "pays"
    if interval.high < 0:
        return "hurts"
    return "within noise"


def _contrasts(frame: pd.DataFrame) -> list[dict]:
    rows = []
    for label, method, reference in CONTRASTS:
        table = paired_differences(frame, method, reference, "coverage", ["city", "seed"])
        interval = crossed_interval(table.to_numpy())
        rows.append({"contrast": label, "method": method, "reference": reference,
                     "mean_pp": interval.mean, "low_pp": interval.low,
                     "high_pp": interval.high, "seeds": interval.seeds,
                     "episodes": interval.episodes,
                     "verdict": _pays(interval)})
    return rows


def run(config: str, profile: str | None, seeds: list[int] | None, episodes: int | None,
        main: ArtifactLayout) -> None:
    params = params_of(config, profile, seeds)
    episodes = episodes or params.eval.episodes
    city = params.sac.train_city
    layout = layout_of(main, config)
    for method in TRAINED:
        for seed in params.sac.seeds:
            if not (layout.model(method, seed) / "manifest.json").is_file():
                raise SystemExit(str(run_first(
                    f"the {config!r} configuration has no {method} model for seed {seed}",
                    f"python benchmarks/belief_value_models.py --config {config}")))
    study = Study("belief-value", f"Belief value ({config})", METHODS, (city,),
                  metrics=("coverage", "mean_rss_dbm", "measurements", "distinct_cells"))
    start = time.perf_counter()
    result = evaluate_study(study, params, layout.root, episodes=episodes,
                            executor=executor_of(params))
    eval_s = time.perf_counter() - start
    with atomic_directory(main.eval("belief-value") / config) as tmp:
        shutil.copytree(result.directory, tmp, dirs_exist_ok=True)
        atomic_write_bytes(tmp / "timing.json",
                           json_bytes({"config": config, "eval_seconds": round(eval_s, 1)}))
    print(f"{config}: evaluated in {eval_s / 60:.1f} min")
    for row in _contrasts(result.episodes):
        print(f"  {row['contrast']}: {row['mean_pp']:+.2f} [{row['low_pp']:+.2f}, "
              f"{row['high_pp']:+.2f}] pp ({row['seeds']} seeds x {row['episodes']} "
              f"episodes): {row['verdict']}")


def summarise(main: ArtifactLayout) -> None:
    rows, coverage = [], []
    for config in configurations():
        source = main.eval("belief-value") / config / "episodes.parquet"
        if not source.is_file():
            continue
        frame = pd.read_parquet(source)
        means = frame.groupby("method")["coverage"].mean()
        coverage.append({"config": config, **{m: means.get(m) for m in METHODS}})
        rows += [{"config": config, **row} for row in _contrasts(frame)]
    if not rows:
        raise SystemExit("no configuration has been run: python benchmarks/belief_value.py "
                         "--config default first.")
    values = pd.DataFrame(rows)
    with atomic_directory(main.eval("belief-value-summary")) as tmp:
        values.to_csv(tmp / "values.csv", index=False)
        pd.DataFrame(coverage).to_csv(tmp / "coverage.csv", index=False)
        lines = ["| configuration | contrast | mean [95 % CI], pp | seeds x episodes | verdict |",
                 "| --- | --- | --- | --- | --- |"]
        lines += [f"| {r.config} | {r.contrast} | {r.mean_pp:+.2f} [{r.low_pp:+.2f}, "
                  f"{r.high_pp:+.2f}] | {r.seeds} x {r.episodes} | {r.verdict} |"
                  for r in values.itertuples()]
        (tmp / "table.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--artifacts", type=Path, default=Path("artifacts"))
    parser.add_argument("--config", choices=configurations())
    parser.add_argument("--profile", default=None, help="quick, full or a YAML path")
    parser.add_argument("--seeds", type=int, nargs="+", default=None,
                        help="training seeds (default: the first two of sac.seeds)")
    parser.add_argument("--episodes", type=int, default=None, help="(default: eval.episodes)")
    parser.add_argument("--summarise", action="store_true")
    args = parser.parse_args()
    main_layout = ArtifactLayout(args.artifacts)
    if args.config:
        run(args.config, args.profile, args.seeds, args.episodes, main_layout)
    if args.summarise:
        summarise(main_layout)


if __name__ == "__main__":
    main()
