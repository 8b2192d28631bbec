"""The value of perfect information in the twin (issue 15, section 2), before any training.

What could a belief be worth? This bounds it from both sides, per configuration (city,
radio fidelity, parameter profile), on the same evaluation episodes every method sees
(seeds ``eval.seed`` + e, users and start drawn by ``SparsePilotEnv.reset``). Every
coverage is the final one the evaluation reports: the share of users whose best RSS over
the UAVs and the BSs reaches ``coverage.threshold_dbm``.

- ``BSs alone``: the users the BSs cover without any UAV;
- ``Static``: the initial deployment (clustered low at the depot), as the environment scores
  it at reset (Static never moves, so this is its final coverage);
- ``best fixed placement``: ONE set of M positions, the same in every episode, chosen
  greedily and then improved by single swaps
  (:func:`sparsepilot.evaluation.oracle.fixed_placement`) for the mean coverage over
  ``--train-episodes`` OTHER episodes (seeds ``--train-seed`` + e, 5000 by default), then
  scored on the evaluation episodes: the best blind deployment, which uses nothing about
  the episode. It ignores the movement limits;
- ``best fixed placement, reachable from every start``: the same among the candidates a UAV
  reaches in T steps from ANY possible start. The start is a depot at
  ``initial_depot_radius_m`` in a random direction with the UAVs within
  ``initial_spread_m`` of it at ``initial_z_m``; a candidate qualifies if it is within
  ``T * max_dxy_m`` per horizontal axis (and ``T * max_dz_m`` vertically) of every depot
  centre on that circle (720 bearings, the axes included) with the spread (and half the
  start altitudes' width) as slack, i.e. of every point a UAV can start from (with the
  paper's limits: |x|, |y| <= 1250 - 800 - 100 = 350 m). Every UAV reaches every such
  position, so UAV i flies to position i: a guaranteed, open-loop trajectory;
- ``best fixed placement, flown within the limits``: the unconstrained fixed set, flown:
  the UAVs are matched to its positions by the fewest steps needed (they know only their
  own positions, so this is still blind) and each flies straight at full speed, stopping
  where T steps leave it; scored by the environment itself;
- ``oracle``: per episode, M positions chosen with the true users and the hidden maps,
  greedily (within 1 - 1/e of the best) and then improved by single swaps; it ignores the
  movement limits;
- ``oracle, reachable``: per episode, each UAV held to the candidates it can reach from its
  own start in T steps, positions assigned greedily
  (:func:`~sparsepilot.evaluation.oracle.greedy_assignment`) and improved by swaps;
- with ``--exact``, both oracles also solved exactly by integer programming (HiGHS, after
  merging identical and dropping dominated candidates), to measure what greedy leaves; an
  episode the solver does not close within ``--time-limit`` contributes its best set found
  (a lower bound on its optimum; the count of proved episodes is printed).

The gaps are paired by episode, with 95 % t intervals: oracle - fixed is the value of
perfect information (the most any belief could add over the best blind deployment; within
the limits, oracle (reachable) - fixed flown), fixed - Static what a good spread alone
buys, oracle - oracle (reachable) what the movement limits cost. The reachable placements
are checked by flying them: each UAV is driven to its position within the limits for T
steps in the environment itself, whose final coverage must equal the one computed here.

Candidates: the UAV lattice's points at ``--lattice-xy`` m horizontally (default the
environment's own map lattice ``radio.uav_lattice_xy_m``, 50 m: every map a UAV can be served)
over the whole region, and at the lattice's altitudes (``--lattice-z``, default
``radio.uav_lattice_z_m`` = 20 m: 60..220 m) inside ``episode.uav_z_range_m``; positions
inside a footprint below its roof plus the safety margin (invalid placements, penalised by
the reward) are left out. Each candidate's map is read once through the environment's own
provider (``artifacts/uav-maps/<city>`` memoises it; a map absent there is computed, ~0.1
s at paper fidelity) at every episode's user cells, so the RSS is exactly what the
environment's hidden state reads for a UAV at that position. Raleigh at 50 m: ~15,000
candidates, ~30 s (without ``--exact``).

With ``--out DIR`` (the DVC stage ``perfect-information``: ``artifacts/eval/
perfect-information``) the per-episode coverages are also written, for the report's
cross-city table, where the best fixed deployment flown within the limits is the baseline
the paper lacks: ``episodes.csv`` (one row per city and evaluation episode, a column per
deployment of :data:`DEPLOYMENTS`, its coverage as a share), ``summary.csv`` (per city
and deployment: its name, the mean coverage [%] and its 95 % interval over episodes),
``average.csv`` (per deployment: its name, the mean over the cities [%] and the std
across them, NaN for one city), ``placements.csv`` (the fixed sets, per city),
``table.md`` and a manifest (the scenes' hashes and the run time).

    nice -n 10 python benchmarks/perfect_information.py [--city raleigh ...]
        [--episodes 20] [--train-episodes 100] [--train-seed 5000] [--lattice-xy M]
        [--lattice-z 20] [--fidelity paper|converged] [--profile NAME]
        [--exact [--time-limit 120]] [--out DIR]

``--city`` defaults to every evaluated city (``eval.cities`` of the profile). Each city is
one task of the executor of the profile (``executor:`` in ``params.yaml``); the driver
prints the tables and alone writes ``--out``, whose manifest records each city's seconds.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections import defaultdict
from dataclasses import dataclass

import numpy as np
import pandas as pd

from sparsepilot.artifacts import ArtifactLayout, atomic_directory, write_manifest
from sparsepilot.config import load_params
from sparsepilot.env.episode import invalid_placements
from sparsepilot.env.sparsepilot_env import SparsePilotEnv
from sparsepilot.evaluation import oracle
from sparsepilot.evaluation.stats import t_interval
from sparsepilot.executor import executor_from
from sparsepilot.scene.export import read_scene


@dataclass
class Episode:
    """One episode's hidden state at the start: what the oracles are given."""

    seed: int
    users: np.ndarray  # [N_u, 2] [m]
    cells: np.ndarray  # [N_u] flat map cells
    starts: np.ndarray  # [M, 3] [m]
    base: np.ndarray  # [N_u] bool, covered by the BSs
    static: float  # coverage of the initial deployment (the env's own)


@dataclass(frozen=True)
class CityResult:
    """What one city's task returns to the driver, which alone prints and writes."""

    episodes: pd.DataFrame  # a row per evaluation episode, a column per deployment
    placements: pd.DataFrame  # the fixed sets [m]
    table: str  # the city's printed table
    seconds: float


def candidate_positions(env: SparsePilotEnv, xy_m: float, z_m: float) -> np.ndarray:
    """``[n_c, 3]`` flown positions [m]: the lattice at ``xy_m`` over the region and ``z_m``
    inside the altitude range, without invalid placements."""
    e, half = env.params.episode, env.half
    xs = np.arange(-np.floor(half / xy_m), np.floor(half / xy_m) + 1) * xy_m
    lo, hi = e.uav_z_range_m
    zs = np.arange(np.ceil(lo / z_m), np.floor(hi / z_m) + 1) * z_m
    grid = np.array([(x, y, z) for x in xs for y in xs for z in zs], float)
    return grid[~invalid_placements(grid, env.obstacles, e)]


def read_episode(env: SparsePilotEnv, seed: int) -> Episode:
    _, info = env.reset(seed=seed)
    view = env.network_view()
    radio, thr = env._radio, env.params.coverage.threshold_dbm  # the env's own maps
    cells = radio.grid.flat_index(view.users)
    bs = np.array([m.rss_at_cells(cells) for m in radio.bs_maps]).reshape(-1, len(cells))
    return Episode(seed, view.users, cells, view.uavs,
                   oracle.base_coverage(bs, len(cells), thr), float(info["coverage"]))


def covers_per_episode(env: SparsePilotEnv, candidates: np.ndarray,
                       episodes: list[Episode]) -> tuple[list[np.ndarray], dict[str, int]]:
    """Each candidate's map read once (through the env's provider) at every episode's
    users: ``[n_c, N_u]`` bool per episode, and how many maps were read or computed."""
    provider, thr = env._radio.provider, env.params.coverage.threshold_dbm
    provider.memory_maps = 64  # a sweep, not a rollout: keep memory flat
    cells = np.concatenate([ep.cells for ep in episodes])
    covers = np.empty((len(candidates), len(cells)), bool)
    before, computed = provider.misses, 0
    for c, position in enumerate(candidates):
        radio_map = provider.map_at(position)
        computed += not radio_map.metadata.get("cached", False)
        covers[c] = radio_map.rss_at_cells(cells) >= thr
    bounds = np.cumsum([0] + [len(ep.cells) for ep in episodes])
    # A view per episode; computed counts maps that were new to the memo.
    split = [covers[:, a:b] for a, b in zip(bounds[:-1], bounds[1:])]
    return split, {"maps": provider.misses - before, "computed": computed}


def fly(env: SparsePilotEnv, seed: int, targets: np.ndarray) -> float:
    """Drive each UAV towards its target within the limits for T steps; the final coverage
    the environment reports (NaN where a target is missing)."""
    if np.any(np.isnan(targets)):
        return float("nan")
    env.reset(seed=seed)
    limits = np.array([env.params.episode.max_dxy_m] * 2 + [env.params.episode.max_dz_m])
    info = {}
    for _ in range(env.params.episode.horizon):
        here = env.network_view().uavs
        action = np.clip((targets - here) / limits, -1.0, 1.0)
        _, _, _, _, info = env.step(action.ravel())
    return float(info["coverage"])


def assign_targets(starts: np.ndarray, targets: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """``[M, 3]`` the targets reordered so that UAV i flies to row i: the assignment with
    the fewest steps needed in all (per-axis distance over the per-step limit, the largest
    axis), ties by distance. Blind: it uses only the UAVs' own positions."""
    from scipy.optimize import linear_sum_assignment

    d = np.abs(starts[:, None, :] - targets[None, :, :])  # [M, M, 3]
    cost = np.ceil((d / limits).max(axis=2) - 1e-9) + 1e-6 * np.linalg.norm(d, axis=2)
    rows, cols = linear_sum_assignment(cost)
    return targets[cols[np.argsort(rows)]]


def depot_centres(params, angles: int = 720) -> np.ndarray:
    """``[angles, 3]`` depot centres on the start circle (angles 0, 90, 180, 270 degrees
    included), at the middle of the start altitudes."""
    e = params.episode
    phi = np.arange(angles) * 2 * np.pi / angles
    z = np.full(angles, np.mean(e.initial_z_m))
    return np.column_stack([e.initial_depot_radius_m * np.cos(phi),
                            e.initial_depot_radius_m * np.sin(phi), z])


def _row(name: str, values, scale: float = 100.0, unit: str = "%") -> str:
    i = t_interval(np.asarray(values) * scale)
    return f"  {name:<52} {i.mean:7.1f} {unit:<2} [{i.low:6.1f}, {i.high:6.1f}]"


def run_city(city: str, shared: tuple) -> CityResult:
    """One city, a task of the executor (``shared``: the arguments and the parameters)."""
    args, params = shared
    start = time.perf_counter()
    lines: list[str] = []
    layout = ArtifactLayout(args.artifacts)
    scene = read_scene(layout.require_scene(city))
    env = SparsePilotEnv(scene, params, probing="ucb", observation="belief",
                         cache_dir=str(layout.radiomaps(city)),
                         uav_cache_dir=str(layout.uav_maps(city)),
                         fidelity=args.fidelity)
    e = params.episode
    m, horizon = e.n_uavs, e.horizon
    limits = (horizon, e.max_dxy_m, e.max_dz_m, e.uav_z_range_m)
    step_limits = np.array([e.max_dxy_m, e.max_dxy_m, e.max_dz_m])
    candidates = candidate_positions(env, args.lattice_xy, args.lattice_z)
    evaluation = [read_episode(env, params.eval.seed + k) for k in range(args.episodes)]
    training = [read_episode(env, args.train_seed + k) for k in range(args.train_episodes)]
    covers, maps = covers_per_episode(env, candidates, evaluation + training)
    cov_eval, cov_train = covers[:len(evaluation)], covers[len(evaluation):]

    # The best blind deployments, on the training episodes only.
    everywhere = oracle.reachable_from_all(
        candidates, depot_centres(params), *limits,
        slack_m=(e.initial_spread_m, (e.initial_z_m[1] - e.initial_z_m[0]) / 2))
    base_train = [ep.base for ep in training]
    fixed = oracle.fixed_placement(cov_train, base_train, m, swaps=True)
    fixed_reach = oracle.fixed_placement(cov_train, base_train, m, allowed=everywhere,
                                         swaps=True)
    greedy_only = oracle.fixed_placement(cov_train, base_train, m)

    rows: dict[str, list[float]] = defaultdict(list)
    proved = 0
    for ep, cov in zip(evaluation, cov_eval):
        reach = oracle.reachable(candidates, ep.starts, *limits)
        greedy = oracle.greedy_cover(cov, ep.base, m)[0]
        best = oracle.improve_by_swaps(cov, ep.base, greedy)
        assigned = oracle.greedy_assignment(cov, ep.base, reach)[0]
        best_reach = oracle.improve_by_swaps(cov, ep.base, assigned, allowed=reach)
        got = {"bs": float(ep.base.mean()), "static": ep.static,
               "fixed": oracle.coverage_of(fixed.indices, cov, ep.base),
               "fixed_greedy": oracle.coverage_of(greedy_only.indices, cov, ep.base),
               "fixed_reach": oracle.coverage_of(fixed_reach.indices, cov, ep.base),
               "oracle_greedy": oracle.coverage_of(greedy, cov, ep.base),
               "oracle": oracle.coverage_of(best, cov, ep.base),
               "oracle_reach_greedy": oracle.coverage_of(assigned, cov, ep.base),
               "oracle_reach": oracle.coverage_of(best_reach, cov, ep.base),
               "reach_share": float(reach.any(axis=0).mean()),
               "fixed_flown": fly(env, ep.seed, assign_targets(
                   ep.starts, candidates[fixed.indices], step_limits)),
               "flown_fixed_reach": fly(env, ep.seed, candidates[fixed_reach.indices]),
               "flown_oracle_reach": fly(env, ep.seed, _targets(candidates, best_reach))}
        if args.exact:
            exact, _, ok1 = oracle.exact_cover(cov, ep.base, m, time_limit_s=args.time_limit)
            exact_reach, _, ok2 = oracle.exact_assignment(cov, ep.base, reach,
                                                          time_limit_s=args.time_limit)
            proved += ok1 and ok2
            got |= {"oracle_exact": oracle.coverage_of(exact, cov, ep.base),
                    "oracle_reach_exact": oracle.coverage_of(exact_reach, cov, ep.base)}
        for key, value in got.items():
            rows[key].append(value)
    r = {k: np.array(v) for k, v in rows.items()}

    lines.append(f"\n{city}: fidelity {env._radio.provider.solver.mode}, profile "
                 f"{args.profile or 'paper'}, {len(evaluation)} evaluation episodes (seeds "
                 f"{evaluation[0].seed}..{evaluation[-1].seed}), fixed placements optimised on "
                 f"{len(training)} others ({training[0].seed}..{training[-1].seed})")
    lines.append(f"  candidates: {len(candidates)} (lattice {args.lattice_xy:g} m x "
                 f"{args.lattice_z:g} m, z {e.uav_z_range_m}, invalid placements dropped); "
                 f"{int(everywhere.sum())} reachable from every start; each episode's UAVs reach "
                 f"{100 * r['reach_share'].mean():.0f} % of them (T = {horizon}, "
                 f"{e.max_dxy_m:g} m / {e.max_dz_m:g} m a step)"
                 + (f"; MILP optimality proved in {proved}/{len(evaluation)} episodes"
                    if args.exact else ""))
    lines.append(f"  {'coverage (mean over episodes)':<52} {'mean':>7}    "
                 f"{'95 % t interval':>16}")
    for name, key in (("BSs alone", "bs"), ("Static (initial deployment)", "static"),
                      ("best fixed placement", "fixed"),
                      ("  greedy alone, no swaps", "fixed_greedy"),
                      ("best fixed placement, reachable from every start", "fixed_reach"),
                      ("best fixed placement, flown within the limits", "fixed_flown"),
                      ("oracle (per episode: greedy + swaps)", "oracle"),
                      ("  greedy alone", "oracle_greedy"),
                      ("  exact (MILP)", "oracle_exact"),
                      ("oracle, reachable (greedy assignment + swaps)", "oracle_reach"),
                      ("  greedy assignment alone", "oracle_reach_greedy"),
                      ("  exact (MILP)", "oracle_reach_exact")):
        if key in r:
            lines.append(_row(name, r[key]))
    lines.append(f"  {'paired gaps':<52} {'mean':>7}    {'95 % t interval':>16}")
    for name, a, b in (("VALUE OF PERFECT INFORMATION: oracle - fixed", "oracle", "fixed"),
                       ("  with the exact oracle: exact oracle - fixed", "oracle_exact",
                        "fixed"),
                       ("  within the limits: oracle (reach.) - fixed flown", "oracle_reach",
                        "fixed_flown"),
                       ("  ... exact oracle (reach.) - fixed flown", "oracle_reach_exact",
                        "fixed_flown"),
                       ("  oracle (reach.) - fixed (reachable from all)", "oracle_reach",
                        "fixed_reach"),
                       ("fixed - Static", "fixed", "static"),
                       ("fixed flown - Static", "fixed_flown", "static"),
                       ("fixed - fixed flown", "fixed", "fixed_flown"),
                       ("fixed flown - fixed (reachable from all)", "fixed_flown",
                        "fixed_reach"),
                       ("oracle - oracle (reachable)", "oracle", "oracle_reach"),
                       ("oracle - greedy oracle", "oracle", "oracle_greedy"),
                       ("exact oracle - oracle", "oracle_exact", "oracle"),
                       ("exact oracle (reach.) - oracle (reach.)", "oracle_reach_exact",
                        "oracle_reach"),
                       ("fixed - BSs alone", "fixed", "bs")):
        if a in r and b in r:
            lines.append(_row(name, r[a] - r[b], unit="pp"))
    for name, key, flown in (("fixed, reachable from all", "fixed_reach", "flown_fixed_reach"),
                             ("oracle, reachable", "oracle_reach", "flown_oracle_reach")):
        worst = np.nanmax(np.abs(r[flown] - r[key])) * 100
        lines.append(f"  flown in the env ({name}): {np.nanmean(r[flown]) * 100:.1f} %, "
                     f"largest difference to the computed coverage {worst:.2f} pp")
    for name, placement in (("best fixed placement", fixed),
                            ("best fixed placement, reachable from all", fixed_reach)):
        where = "; ".join(f"({x:+.0f}, {y:+.0f}, {z:.0f})"
                          for x, y, z in candidates[placement.indices])
        lines.append(f"  {name} [m]: {where}; training mean "
                     f"{100 * placement.coverage:.1f} %")
    lines.append(f"  run time {time.perf_counter() - start:.0f} s; maps read {maps['maps']} "
                 f"(of which computed, not in the memo: {maps['computed']})")
    episodes = pd.DataFrame({"city": city, "seed": [ep.seed for ep in evaluation],
                             **{k: r[k] for k in DEPLOYMENTS if k in r}})
    placements = pd.DataFrame(
        [{"city": city, "placement": name, "uav": i, "x_m": x, "y_m": y, "z_m": z}
         for name, placement in (("fixed", fixed), ("fixed_reach", fixed_reach))
         for i, (x, y, z) in enumerate(candidates[placement.indices])])
    return CityResult(episodes, placements, "\n".join(lines), time.perf_counter() - start)


def _targets(candidates: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """``[M, 3]`` the assigned candidates (NaN rows for -1)."""
    return np.where(indices[:, None] >= 0, candidates[np.maximum(indices, 0)], np.nan)


#: The deployments written to ``--out``, in the table's order, with their names.
DEPLOYMENTS = {"bs": "BSs alone", "static": "Static (the start)",
               "fixed_flown": "best fixed deployment, flown within the limits (blind)",
               "fixed_reach": "best fixed deployment, reachable from every start (blind)",
               "fixed": "best fixed placement, movement limits ignored (blind)",
               "oracle_reach": "per-episode oracle, reachable (perfect information)",
               "oracle": "per-episode oracle, limits ignored (perfect information)"}


def write_tables(out, results: list[CityResult], args, params, scenes: dict[str, str],
                 seconds: float, executor: dict) -> None:
    """The tables of ``--out``, written into place at once (only the driver writes)."""
    episodes = pd.concat([r.episodes for r in results], ignore_index=True)
    placements = pd.concat([r.placements for r in results], ignore_index=True)
    keys = [k for k in DEPLOYMENTS if k in episodes]
    rows = []
    for (city, key), values in episodes.melt(["city", "seed"], keys).groupby(
            ["city", "variable"], sort=False)["value"]:
        i = t_interval(values.to_numpy() * 100)
        rows.append({"city": city, "deployment": key, "name": DEPLOYMENTS[key],
                     "coverage_mean": i.mean, "coverage_low": i.low, "coverage_high": i.high})
    summary = pd.DataFrame(rows)
    by_city = summary.pivot(index="city", columns="deployment", values="coverage_mean")
    average = pd.DataFrame({"deployment": keys, "name": [DEPLOYMENTS[k] for k in keys],
                            "coverage_mean": [by_city[k].mean() for k in keys],
                            "coverage_std": [by_city[k].std(ddof=1) for k in keys]})
    lines = [f"Coverage [%], the mean over {episodes.groupby('city').size().iloc[0]} "
             f"evaluation episodes per city (their 95 % intervals: summary.csv) and over the "
             f"cities ± the std across them; fixed deployments optimised on "
             f"{args.train_episodes} other episodes (seeds from {args.train_seed}).", "",
             "| deployment | " + " | ".join(by_city.index) + " | average |",
             "| --- |" + " --- |" * (len(by_city) + 1)]
    for key in keys:
        cells = [f"{by_city.loc[c, key]:.1f}" for c in by_city.index]
        mean = average.set_index("deployment").loc[key]
        spread = "" if np.isnan(mean.coverage_std) else f" ± {mean.coverage_std:.1f}"
        lines.append(f"| {DEPLOYMENTS[key]} | " + " | ".join(cells)
                     + f" | {mean.coverage_mean:.1f}{spread} |")
    with atomic_directory(out) as tmp:
        episodes.to_csv(tmp / "episodes.csv", index=False)
        summary.to_csv(tmp / "summary.csv", index=False)
        average.to_csv(tmp / "average.csv", index=False)
        placements.to_csv(tmp / "placements.csv", index=False)
        (tmp / "table.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
        write_manifest(tmp, stage="perfect-information",
                       inputs={"cities": sorted(episodes["city"].unique()), "scenes": scenes},
                       params={"episode": dataclasses.asdict(params.episode),
                               "radio": dataclasses.asdict(params.radio),
                               "coverage": dataclasses.asdict(params.coverage),
                               "eval": dataclasses.asdict(params.eval)},
                       summary={"train_episodes": args.train_episodes,
                                "train_seed": args.train_seed,
                                "lattice_m": [args.lattice_xy, args.lattice_z],
                                "seconds": round(seconds, 1), "executor": executor,
                                "city_seconds": {r.episodes["city"].iloc[0]:
                                                 round(r.seconds, 1) for r in results}})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--city", nargs="+", default=None,
                        help="cities (default: eval.cities of the profile)")
    parser.add_argument("--episodes", type=int, default=None,
                        help="evaluation episodes (default eval.episodes)")
    parser.add_argument("--train-episodes", type=int, default=100)
    parser.add_argument("--train-seed", type=int, default=5000,
                        help="training episodes of the fixed placement use seeds from this")
    parser.add_argument("--lattice-xy", type=float, default=None,
                        help="candidates' horizontal spacing [m] (default "
                             "radio.uav_lattice_xy_m: the map lattice)")
    parser.add_argument("--lattice-z", type=float, default=None,
                        help="candidates' vertical spacing [m] (default radio.uav_lattice_z_m)")
    parser.add_argument("--fidelity", default=None, help="radio fidelity (default radio.fidelity)")
    parser.add_argument("--profile", default=None, help="a parameter profile (pipeline/profiles)")
    parser.add_argument("--exact", action="store_true",
                        help="also solve each episode's oracles exactly (MILP, HiGHS; ~75 s an "
                             "episode at 100 m, far more at 50 m)")
    parser.add_argument("--time-limit", type=float, default=120.0,
                        help="per-episode limit of each exact (MILP) oracle [s]")
    parser.add_argument("--artifacts", default="artifacts")
    parser.add_argument("--out", default=None,
                        help="also write the per-episode coverages and tables here")
    args = parser.parse_args()
    params = load_params(profile=args.profile)
    if args.fidelity:
        params = params.replace("radio", fidelity=args.fidelity)
    args.episodes = args.episodes or params.eval.episodes
    args.lattice_xy = args.lattice_xy or params.radio.uav_lattice_xy_m
    args.lattice_z = args.lattice_z or params.radio.uav_lattice_z_m
    overlap = (set(range(params.eval.seed, params.eval.seed + args.episodes))
               & set(range(args.train_seed, args.train_seed + args.train_episodes)))
    if overlap:
        raise SystemExit(f"--train-seed {args.train_seed}: its episodes' seeds overlap the "
                         f"evaluation's ({sorted(overlap)[:5]}...); give one past "
                         f"{params.eval.seed + args.episodes - 1}.")
    start = time.perf_counter()
    cities = list(args.city or params.eval.cities)
    e = params.executor
    executor = executor_from(e.kind, e.jobs, e.address or None, e.max_retries)
    results = executor.map(run_city, cities, names=cities, shared=(args, params))
    for result in results:
        print(result.table)
    if args.out:
        layout = ArtifactLayout(args.artifacts)
        scenes = {c: read_scene(layout.require_scene(c)).content_hash for c in cities}
        write_tables(args.out, results, args, params, scenes, time.perf_counter() - start,
                     executor.describe())


if __name__ == "__main__":
    main()
