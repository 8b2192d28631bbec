"""The belief-value study (issue 15, section 3): SparsePilot against its no-information
twin, trained and evaluated with its belief held at the prior, per configuration.

A configuration is a profile over ``pipeline/params.yaml``
(``pipeline/profiles/belief-value-<name>.yaml``, also usable alone as ``--profile
belief-value-<name>``; ``default`` has no overrides), applied here over ``--profile``.
For one configuration this trains SparsePilot and ``sparsepilot-noinfo`` for every seed
of ``--seeds`` (the executor of ``params.yaml``; a model already trained on the same
inputs, here or in the main ``artifacts/models``, is reused; the models go to
``<artifacts>/experiments/belief-value-<name>/models``), evaluates both, the
evaluation-only "no reports" variant and Static on the same paired episodes of the
training city, and writes the tables to ``<artifacts>/eval/belief-value/<name>/``.
``--summarise`` reads every configuration's episodes and writes the study's table
(``<artifacts>/eval/belief-value-summary/``: ``table.md``, ``values.csv``,
``coverage.csv``).

    python benchmarks/belief_value.py --config one-hotspot [--seeds 0 1] [--episodes 20]
    python benchmarks/belief_value.py --summarise
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shutil
import time
from pathlib import Path

import pandas as pd
import yaml

from sparsepilot.agents.train import MODEL_SECTIONS, train_models
from sparsepilot.artifacts import ArtifactLayout, atomic_directory, atomic_write_bytes, json_bytes
from sparsepilot.config import Params, load_params
from sparsepilot.evaluation.metrics import paired_differences
from sparsepilot.evaluation.stage import evaluate_study
from sparsepilot.evaluation.stats import Interval, crossed_interval
from sparsepilot.evaluation.studies import Study
from sparsepilot.executor import executor_from

PROFILES = Path(__file__).resolve().parents[1] / "pipeline" / "profiles"
PREFIX = "belief-value-"
METHODS = ("static", "sparsepilot-blind", "sparsepilot-noinfo", "sparsepilot")
TRAINED = ("sparsepilot", "sparsepilot-noinfo")
CONTRASTS = (("value of the belief (SparsePilot - trained without reports)", "sparsepilot",
              "sparsepilot-noinfo"),
             ("SparsePilot - its policy given no reports", "sparsepilot", "sparsepilot-blind"))


def configurations() -> list[str]:
    """``default`` and every ``belief-value-<name>`` profile."""
    return ["default"] + sorted(p.stem[len(PREFIX):] for p in PROFILES.glob(f"{PREFIX}*.yaml"))


def _params(config: str, profile: str | None, seeds: list[int] | None) -> Params:
    """The profile's parameters with the configuration's overrides over them; ``seeds``
    (default: the first two of ``sac.seeds``)."""
    params = load_params(profile=profile)
    if config != "default":
        changes = yaml.safe_load((PROFILES / f"{PREFIX}{config}.yaml").read_text()) or {}
        for section, values in changes.items():
            params = params.replace(section, **values)
    return params.replace("sac", seeds=tuple(seeds or params.sac.seeds[:2]))


def _root(main: ArtifactLayout, config: str) -> ArtifactLayout:
    """The configuration's artifacts: its own models and tables, the main scenes, BS maps
    and UAV-map memo (content-addressed, so shared safely)."""
    layout = main.experiments(f"{PREFIX}{config}")
    layout.root.mkdir(parents=True, exist_ok=True)
    for name in ("scenes", "radiomaps", "uav-maps"):
        link = layout.root / name
        if not link.exists():
            os.symlink(os.path.relpath(main.root / name, layout.root), link)
    return layout


def _executor(params: Params):
    e = params.executor
    return executor_from(e.kind, e.jobs, e.address or None, e.max_retries)


def _same_inputs(manifest_path: Path, params: Params, city: str, steps: int) -> bool:
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    # As the manifest holds them: JSON (tuples read back as lists).
    wanted = json.loads(json.dumps({k: dataclasses.asdict(getattr(params, k))
                                    for k in MODEL_SECTIONS}))
    for section in (manifest.get("params", {}), wanted):
        section.get("sac", {}).pop("seeds", None)  # one model is one seed
        section.get("sac", {}).pop("checkpoint_every", None)  # changes no result
    return (manifest.get("params") == wanted and manifest.get("inputs", {}).get("city") == city
            and manifest.get("summary", {}).get("steps") == steps)


def _train(layout: ArtifactLayout, main: ArtifactLayout, params: Params, city: str) -> dict:
    """Train what is missing; link models the main artifacts already hold for these inputs.
    The seconds each training took, per method."""
    executor = _executor(params)
    steps = params.sac.total_steps
    seconds: dict[str, list[float]] = {}
    for method in TRAINED:
        todo = []
        for seed in params.sac.seeds:
            here = layout.model(method, seed)
            if _same_inputs(here / "manifest.json", params, city, steps):
                continue
            there = main.model(method, seed)
            if _same_inputs(there / "manifest.json", params, city, steps):
                here.parent.mkdir(parents=True, exist_ok=True)
                if here.is_symlink():
                    here.unlink()
                os.symlink(os.path.relpath(there, here.parent), here)
                continue
            todo.append(seed)
        if todo:
            print(f"training {method}, seeds {todo}, {steps} steps ({executor.kind})",
                  flush=True)
            manifests = train_models(method, city, params, layout.root, todo, steps, executor)
            seconds[method] = [m["summary"]["seconds"] for m in manifests]
    return seconds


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
    params = _params(config, profile, seeds)
    episodes = episodes or params.eval.episodes
    city = params.sac.train_city
    layout = _root(main, config)
    start = time.perf_counter()
    trained = _train(layout, main, params, city)
    train_s = time.perf_counter() - start
    study = Study("belief-value", f"Belief value ({config})", METHODS, (city,),
                  metrics=("coverage", "mean_rss_dbm", "measurements", "distinct_cells"))
    start = time.perf_counter()
    result = evaluate_study(study, params, layout.root, episodes=episodes,
                            executor=_executor(params))
    eval_s = time.perf_counter() - start
    timing = {"config": config, "train_seconds": round(train_s, 1),
              "trainings": trained, "eval_seconds": round(eval_s, 1)}
    with atomic_directory(main.eval("belief-value") / config) as tmp:
        shutil.copytree(result.directory, tmp, dirs_exist_ok=True)
        atomic_write_bytes(tmp / "timing.json", json_bytes(timing))
    print(f"{config}: trained in {train_s / 60:.1f} min {trained}, evaluated in "
          f"{eval_s / 60:.1f} min")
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
