"""The paper's theory measured on rollouts (issue 15, section 1): Lemma 1, Lemma 2, Theorem 1.

For every training seed of ``sac.seeds`` (or ``--seeds``) and the same paired evaluation
episodes of one city it records, with the hidden state at every decision:

- SparsePilot (UCB probing), SparsePilot w/ eps-greedy (the UCB-trained model probing
  epsilon-greedily) and SparsePilot w/o UCB (its own random-probing model), each with the
  estimated belief: Lemma 1's per-cell errors against n_m and Lemma 2's probing regret;
- the SparsePilot model run again with the ideal belief B substituted in its observation
  (the env untouched), at the probed cells (Theorem 1's reading) and at every occupied
  cell: the coverage and return gaps of Theorem 1.

It writes ``lemma1``, ``lemma2``, ``theorem1``, ``episodes`` (.parquet), ``table.md`` and
the figure ``theory.pdf`` / ``.png`` to ``--out`` and prints the Markdown table.

    nice -n 10 python benchmarks/theory_study.py --city raleigh --episodes 20
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from sparsepilot.artifacts import ArtifactLayout, atomic_directory
from sparsepilot.config import apply_overrides, load_params
from sparsepilot.env.sparsepilot_env import SparsePilotEnv
from sparsepilot.errors import ArtifactError
from sparsepilot.evaluation.methods import policy_for
from sparsepilot.evaluation.stats import crossed_interval
from sparsepilot.evaluation.theory import (
    DELTA,
    Constants,
    episodes_frame,
    hoeffding_radius,
    interval_by,
    lemma1_rows,
    lemma2_rows,
    record_episode,
    seed_episode_interval,
    theorem1_rows,
)
from sparsepilot.figures.theory import PROBING_ORDER, make_theory
from sparsepilot.methods import METHODS
from sparsepilot.scene.export import read_scene

#: (method, belief shown to its policy)
RUNS = (("sparsepilot", "estimated"), ("sparsepilot-epsilon", "estimated"),
        ("sparsepilot-random", "estimated"), ("sparsepilot", "ideal-probed"),
        ("sparsepilot", "ideal-occupied"))
READING_LABELS = {"ideal-probed": "B true at the probed cells (n_m >= 1)",
                  "ideal-occupied": "B true at every occupied cell"}


def _ci(interval, fmt: str = "{:.3f}") -> str:
    if not np.isfinite(interval.mean):
        return "-"
    if not np.isfinite(interval.low):
        return fmt.format(interval.mean)
    return f"{fmt.format(interval.mean)} [{fmt.format(interval.low)}, " \
           f"{fmt.format(interval.high)}]"


def _row_ci(row, fmt: str = "{:.3f}") -> str:
    if not np.isfinite(row["low"]):
        return fmt.format(row["mean"])
    return f"{fmt.format(row['mean'])} [{fmt.format(row['low'])}, {fmt.format(row['high'])}]"


def run(args, params) -> tuple[list, dict]:
    c = Constants.from_params(params, args.delta)
    layout = ArtifactLayout(args.artifacts)
    scene = read_scene(layout.require_scene(args.city))
    bs_dir, uav_dir = layout.radiomaps(args.city), layout.uav_maps(args.city)
    envs, policies, episodes, skipped = {}, {}, [], []
    for train_seed in args.seeds:
        for name, belief in RUNS:
            method = METHODS[name]
            key = (method.model, train_seed)
            if key not in policies:
                try:
                    policies[key] = policy_for(method, args.artifacts, train_seed)
                except ArtifactError as exc:
                    policies[key] = None
                    skipped.append(f"{method.model} seed {train_seed}: {exc}")
            if policies[key] is None:
                continue
            if method.probing not in envs:
                envs[method.probing] = SparsePilotEnv(
                    scene, params, probing=method.probing, observation="belief",
                    cache_dir=str(bs_dir), uav_cache_dir=str(uav_dir))
            for e in range(args.episodes):
                episodes.append(record_episode(envs[method.probing], policies[key],
                                               args.seed + e, c, belief, method=name,
                                               train_seed=train_seed))
    return episodes, {"skipped": skipped, "constants": c}


def lemma1_tables(rows: pd.DataFrame, c: Constants) -> list[str]:
    n_max = int(rows["n"].max())
    counts = range(1, n_max + 1)
    head = " | ".join(f"n = {n}" for n in counts)
    out = [f"**Lemma 1** (delta = {c.delta:g}, N_g = {c.grid_size}): mean error over the "
           f"cells with n_m >= 1 after each probe [95 % t interval over episodes], against "
           f"the cell's true values over all its users at that decision.", "",
           f"| probing | error | {head} |", "| --- | --- | " + " | ".join("---" for _ in counts)
           + " |",
           "| | Lemma 1's radius sqrt(log(2 N_g²/δ)/(2n)) | " + " | ".join(
               f"{hoeffding_radius(n, c.delta, c.n_cells):.2f}" for n in counts) + " |",
           "| | one cell's radius sqrt(log(2/δ)/(2n)) | " + " | ".join(
               f"{hoeffding_radius(n, c.delta):.2f}" for n in counts) + " |"]
    labels = {"err_q": "\\|q − μ(t)\\|", "err_q_probed": "\\|q − μ at its probes\\|",
              "err_outage": "\\|ô − o(t)\\|", "err_deficiency": "\\|d̂ − d(t)\\|"}
    for probing in PROBING_ORDER:
        part = rows[rows["probing"] == probing]
        if part.empty:
            continue
        for column, label in labels.items():
            table = interval_by(part, column).set_index("n")
            cells = [(_row_ci(table.loc[n], "{:.3f}") if n in table.index else "-")
                     for n in counts]
            out.append(f"| {PROBING_ORDER[probing][0]} | {label} | {' | '.join(cells)} |")
    out += ["", "| probing | cell-decisions | cells > Lemma 1's radius (\\|q − μ(t)\\|) | "
            "decisions with any cell over it | cells > one cell's radius: vs μ(t) / vs μ at "
            "its probes | belief error (ô, d̂ mean), probed at t / stale | complete probes "
            "(every user reported): count, max belief error |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    for probing in PROBING_ORDER:
        part = rows[rows["probing"] == probing]
        if part.empty:
            continue
        over = part["err_q"] > part["bound"]
        snapshots = part.assign(over=over).groupby(["train_seed", "seed", "t"])["over"].any()
        fresh = part[part["fresh"]]["err_belief"].mean()
        stale = part[~part["fresh"]]["err_belief"].mean()
        complete = part[part["complete"]]
        max_complete = complete[["err_outage", "err_deficiency"]].max().max() \
            if len(complete) else float("nan")
        out.append(f"| {PROBING_ORDER[probing][0]} | {len(part)} | {int(over.sum())} | "
                   f"{int(snapshots.sum())} / {len(snapshots)} | "
                   f"{(part['err_q'] > part['bound_cell']).mean():.1%} / "
                   f"{(part['err_q_probed'] > part['bound_cell']).mean():.1%} | "
                   f"{fresh:.3f} / {stale:.3f} | {len(complete)}: {max_complete:.3f} |")
    return out


def _paired(frame: pd.DataFrame, column: str, a: str, b: str):
    x = frame[frame["probing"] == a].pivot_table(index="train_seed", columns="seed",
                                                 values=column)
    y = frame[frame["probing"] == b].pivot_table(index="train_seed", columns="seed",
                                                 values=column)
    seeds = x.index.intersection(y.index)
    eps = x.columns.intersection(y.columns)
    if len(seeds) == 0 or len(eps) == 0:
        return None
    return crossed_interval((x.loc[seeds, eps] - y.loc[seeds, eps]).to_numpy())


def lemma2_tables(rows: pd.DataFrame, c: Constants) -> list[str]:
    final = rows[rows["t"] == rows["t"].max()]
    horizon = int(rows["t"].max())
    out = [f"**Lemma 2** (K_c = {c.cells_per_step}, T = {horizon}): cumulative regret R_T "
           f"[95 % interval, crossed over seeds x episodes]; the bound at the episode's mean "
           f"μ_m (Δ_m to the K_c-th largest).", "",
           "| probing | R_T, oracle per decision | R_T, lemma's fixed S* | regret at t = 1 "
           "| regret at t = T | oracle cells hit per decision (of K_c) | oracle's Σ μ "
           "(ceiling of R_T) | Σ ln T/Δ_m (constant 1), mean [min] | UCB1 bound (Auer), "
           "mean | episodes with R_T > Σ ln T/Δ_m |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for probing in PROBING_ORDER:
        part = rows[rows["probing"] == probing]
        if part.empty:
            continue
        fin = part[part["t"] == horizon]
        first, last = part[part["t"] == 1], part[part["t"] == horizon]
        out.append(
            f"| {PROBING_ORDER[probing][0]} | {_ci(seed_episode_interval(fin, 'cumulative'))} "
            f"| {_ci(seed_episode_interval(fin, 'cumulative_fixed'))} "
            f"| {_ci(seed_episode_interval(first, 'regret'))} "
            f"| {_ci(seed_episode_interval(last, 'regret'))} "
            f"| {part['overlap'].mean():.2f} "
            f"| {fin['oracle_cumulative'].mean():.2f} "
            f"| {fin['bound_log'].mean():.1f} [{fin['bound_log'].min():.1f}] "
            f"| {fin['bound_auer'].mean():.0f} "
            f"| {int((fin['cumulative'] > fin['bound_log']).sum())} / {len(fin)} |")
    out += ["", "| paired difference of R_T (oracle per decision) | mean [95 % CI] |",
            "| --- | --- |"]
    for a, b in (("ucb", "random"), ("ucb", "epsilon-greedy")):
        interval = _paired(final, "cumulative", a, b)
        if interval is not None:
            out.append(f"| {PROBING_ORDER[a][0]} − {PROBING_ORDER[b][0]} | {interval} |")
    return out


def theorem1_tables(rows: pd.DataFrame, c: Constants) -> list[str]:
    out = [f"**Theorem 1** (the SparsePilot model of each training seed, delta = "
           f"{c.delta:g}): ideal − estimated, paired by seed and episode [95 % interval, "
           f"crossed]; ‖B − B̂‖₁,w and the term Σ w_m sqrt(log(2 N_g²/δ)/(2 n_m)) "
           f"(w_m: users' share of the probed cells) of the estimated run, mean over "
           f"decisions.", "",
           "| ideal belief | coverage, estimated → ideal [%] | coverage gap [pp] | gap per "
           "training seed [pp] | mean \\|gap\\| per episode [pp] | return gap | "
           "‖B − B̂‖₁,w at the probed cells | the term | "
           "L_B the theorem needs (coverage in pp): \\|mean gap\\| / term [max over "
           "episodes] | same, return | distance of this B to B̂ (user-density w) | L_B "
           "Assumption 1 needs: \\|mean gap\\| / distance [pp] |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for belief, label in READING_LABELS.items():
        part = rows[rows["belief"] == belief]
        if part.empty:
            continue
        cov = seed_episode_interval(part, "coverage_gap")
        ret = seed_episode_interval(part, "return_gap")
        term, distance = part["term"].mean(), part["distance"].mean()
        per_seed = " / ".join(f"{v:+.1f}" for v in
                              part.groupby("train_seed")["coverage_gap"].mean())
        out.append(f"| {label} | {part['coverage_estimated'].mean():.1f} → "
                   f"{part['coverage_ideal'].mean():.1f} | {_ci(cov, '{:+.2f}')} | "
                   f"{per_seed} | {part['coverage_gap'].abs().mean():.1f} | "
                   f"{_ci(ret, '{:+.2f}')} | {part['belief_error'].mean():.3f} | "
                   f"{term:.3f} | {abs(cov.mean) / term:.2f} [{part['lb_needed'].max():.1f}] "
                   f"| {abs(ret.mean) / term:.2f} [{part['lb_needed_return'].max():.1f}] "
                   f"| {distance:.3f} | {abs(cov.mean) / distance:.0f} |")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--city", default="raleigh")
    parser.add_argument("--episodes", type=int, default=None,
                        help="paired episodes per run (default: eval.episodes)")
    parser.add_argument("--artifacts", type=Path, default=Path("artifacts"))
    parser.add_argument("--seeds", type=int, nargs="+", default=None,
                        help="training seeds (default: sac.seeds)")
    parser.add_argument("--seed", type=int, default=None,
                        help="first episode seed (default: eval.seed)")
    parser.add_argument("--delta", type=float, default=DELTA)
    parser.add_argument("--out", type=Path, default=None,
                        help="tables and figure (default: <artifacts>/eval/theory)")
    parser.add_argument("--profile", default=None)
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    args = parser.parse_args()
    params = apply_overrides(load_params(profile=args.profile), args.overrides)
    args.seeds = list(params.sac.seeds) if args.seeds is None else args.seeds
    args.seed = params.eval.seed if args.seed is None else args.seed
    args.episodes = args.episodes or params.eval.episodes
    out = args.out or ArtifactLayout(args.artifacts).eval("theory")
    start = time.perf_counter()
    episodes, info = run(args, params)
    c = info["constants"]
    rollouts = time.perf_counter() - start
    estimated = [e for e in episodes if e.belief == "estimated"]
    frames = {"lemma1": pd.concat([lemma1_rows(e, c) for e in estimated], ignore_index=True),
              "lemma2": pd.concat([lemma2_rows(e, c) for e in estimated], ignore_index=True),
              "theorem1": theorem1_rows(episodes, c), "episodes": episodes_frame(episodes)}
    seeds = sorted({e.train_seed for e in episodes})
    lines = [f"{args.city}, {args.episodes} paired episodes per run (seeds from {args.seed}), "
             f"training seeds {seeds}; rollouts {rollouts:.0f} s, total "
             f"{time.perf_counter() - start:.0f} s.", ""]
    lines += [f"(skipped: {s})" for s in info["skipped"]] + ([""] if info["skipped"] else [])
    lines += lemma1_tables(frames["lemma1"], c) + [""] + lemma2_tables(frames["lemma2"], c)
    lines += [""] + theorem1_tables(frames["theorem1"], c)
    text = "\n".join(lines) + "\n"
    # One atomic folder: an interrupted run leaves the previous study, never half of one.
    with atomic_directory(out) as tmp:
        for name, frame in frames.items():
            frame.to_parquet(tmp / f"{name}.parquet", index=False)
        (tmp / "table.md").write_text(text, encoding="utf-8")
        (tmp / "run.json").write_text(json.dumps(
            {"city": args.city, "episodes": args.episodes, "first_seed": args.seed,
             "train_seeds": seeds, "delta": c.delta, "grid_size": c.grid_size,
             "rollout_s": round(rollouts, 1),
             "total_s": round(time.perf_counter() - start, 1),
             "episodes_recorded": len(episodes), "skipped": info["skipped"]}, indent=2))
    figures = make_theory(args.artifacts, out, source=out)
    sys.stdout.write(text)
    print("figure:", ", ".join(str(p) for p in figures))


if __name__ == "__main__":
    main()
