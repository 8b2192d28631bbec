"""What the belief is worth, and whether UCB beats random probing, over training seeds.

Runs the trained SparsePilot (UCB) and SparsePilot w/o UCB models of every seed of
``sac.seeds``, SparsePilot with its belief held at the prior ("no reports") and Static on
the same paired evaluation episodes of one city, then prints the Markdown evidence table
that ``pipeline/differences.md`` quotes: per method the coverage
mean over seeds with its 95 % interval across seeds and each seed's mean, and the paired
differences with their crossed seeds x episodes 95 % intervals.

    python benchmarks/belief_evidence.py                       # Raleigh, 20 episodes
    python benchmarks/belief_evidence.py --artifacts A --set reward.load_users=covered \
        --against artifacts          # and the paired differences to the first run
The episodes go to ``<artifacts>/eval/belief-evidence/`` (tables and logs as every study).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.config import apply_overrides, load_params
from sparsepilot.evaluation.metrics import paired_differences
from sparsepilot.evaluation.stage import evaluate_study
from sparsepilot.evaluation.stats import crossed_interval, t_interval
from sparsepilot.evaluation.studies import Study
from sparsepilot.methods import METHODS

METHOD_ORDER = ("static", "sparsepilot-blind", "sparsepilot-random", "sparsepilot")
#: (label, method, reference): each row of the paired table is method - reference.
CONTRASTS = (
    ("value of the belief (SparsePilot - no reports)", "sparsepilot", "sparsepilot-blind"),
    ("UCB - random probing", "sparsepilot", "sparsepilot-random"),
    ("SparsePilot - Static", "sparsepilot", "static"),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--artifacts", type=Path, default=Path("artifacts"))
    parser.add_argument("--city", default="raleigh")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--profile", default=None)
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    parser.add_argument(
        "--against",
        type=Path,
        default=None,
        help="artifacts of another evidence run: this run minus that one, "
        "paired by training seed and episode",
    )
    parser.add_argument(
        "--methods",
        nargs="+",
        default=list(METHOD_ORDER),
        choices=METHOD_ORDER,
        help="a subset (e.g. without a model not trained)",
    )
    args = parser.parse_args()
    params = apply_overrides(load_params(profile=args.profile), args.overrides)
    methods = [m for m in METHOD_ORDER if m in args.methods]
    study = Study(
        "belief-evidence",
        "Belief evidence",
        tuple(methods),
        (args.city,),
        metrics=("coverage", "mean_rss_dbm", "measurements", "distinct_cells"),
    )
    frame = evaluate_study(study, params, args.artifacts, episodes=args.episodes).episodes
    seeds = sorted(int(s) for s in frame["train_seed"].unique() if s >= 0)
    print(
        f"{args.city}, {args.episodes} paired episodes (seeds from {params.eval.seed}), "
        f"training seeds {seeds}, reward.load_users={params.reward.load_users}\n"
    )
    print(
        "| method | coverage [%], mean over seeds [95 % CI] | per seed | distinct cells "
        "| measurements | load variance, all / covered [users²] |"
    )
    print("| --- | --- | --- | --- | --- | --- |")
    for method in methods:
        rows = frame[frame["method"] == method]
        per_seed = rows.groupby("train_seed")["coverage"].mean()
        interval = t_interval(per_seed.to_numpy())
        ci = "" if np.isnan(interval.low) else f" [{interval.low:.1f}, {interval.high:.1f}]"
        print(
            f"| {METHODS[method].label} | {interval.mean:.1f}{ci} | "
            f"{' / '.join(f'{v:.1f}' for v in per_seed) if len(per_seed) > 1 else '-'} | "
            f"{rows['distinct_cells'].mean():.2f} | {rows['measurements'].mean():.2f} | "
            f"{rows['load_variance_all'].mean():.1f} / "
            f"{rows['load_variance_covered'].mean():.1f} |"
        )
    print("\n| paired difference, coverage [pp] | mean [95 % CI] | seeds x episodes |")
    print("| --- | --- | --- |")
    for label, method, reference in CONTRASTS:
        if not {method, reference} <= set(methods):
            continue
        table = paired_differences(frame, method, reference, "coverage", ["city", "seed"])
        interval = crossed_interval(table.to_numpy())
        print(f"| {label} | {interval} | {interval.seeds} x {interval.episodes} |")
    if args.against is not None:
        _against(frame, ArtifactLayout(args.against), study.name, methods)


def _against(
    frame: pd.DataFrame, other_run: ArtifactLayout, study: str, methods: list[str]
) -> None:
    """This run minus another one (its artifacts root), per method and metric, paired by
    seed and episode."""
    other = pd.read_parquet(other_run.require_eval(study))
    print(f"\n| this run - {other_run.root} | metric | mean [95 % CI] | seeds x episodes |")
    print("| --- | --- | --- | --- |")
    for method in methods:
        for metric in ("coverage", "load_variance_all", "fairness_all"):
            a = frame[frame["method"] == method].set_index(["train_seed", "seed"])[metric]
            b = other[other["method"] == method].set_index(["train_seed", "seed"])[metric]
            table = (a - b).dropna().unstack("seed").dropna(axis=1)
            if table.size:
                interval = crossed_interval(table.to_numpy())
                print(
                    f"| {METHODS[method].label} | {metric} | {interval} | "
                    f"{interval.seeds} x {interval.episodes} |"
                )


if __name__ == "__main__":
    main()
