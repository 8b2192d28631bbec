"""The value of perfect information in the twin, before any training.

What could a belief be worth? This bounds it from both sides, per city, on the same
evaluation episodes every method sees (seeds ``eval.seed`` + e, users and start drawn by
the environment's reset). Every coverage is the final one the evaluation reports: the
share of users whose best RSS over the UAVs and the BSs reaches ``coverage.threshold_dbm``.

- ``BSs alone``: the users the BSs cover without any UAV;
- ``Static``: the initial deployment (clustered low at the depot), as the environment
  scores it at reset (Static never moves, so this is its final coverage);
- ``best fixed placement``: ONE set of M positions, the same in every episode, chosen
  greedily and then improved by single swaps
  (:func:`sparsepilot.evaluation.oracle.fixed_placement`) for the mean coverage over
  ``perfect_information.train_episodes`` OTHER episodes (seeds from
  ``perfect_information.train_seed``), then scored on the evaluation episodes: the best
  blind deployment, which uses nothing about the episode. It ignores the movement limits;
- ``best fixed placement, reachable from every start``: the same among the candidates a
  UAV reaches in T steps from ANY possible start. The start is a depot at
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
- with ``perfect_information.exact``, both oracles also solved exactly by integer
  programming (HiGHS, after merging identical and dropping dominated candidates), to
  measure what greedy leaves; an episode the solver does not close within
  ``perfect_information.time_limit_s`` contributes its best set found (a lower bound on its
  optimum; the count of proved episodes is in the city's table).

The gaps are paired by episode, with 95 % t intervals: oracle - fixed is the value of
perfect information (the most any belief could add over the best blind deployment; within
the limits, oracle (reachable) - fixed flown), fixed - Static what a good spread alone
buys, oracle - oracle (reachable) what the movement limits cost. The reachable placements
are checked by flying them: each UAV is driven to its position within the limits for T
steps in the environment itself, whose final coverage must equal the one computed here.

Candidates (:mod:`.placements`): the lattice's points at ``perfect_information.
lattice_xy_m`` horizontally (default the environment's own map lattice,
``radio.uav_lattice_xy_m``: every map a UAV can be served) over the whole region, and at
``lattice_z_m`` (default ``radio.uav_lattice_z_m``) inside ``episode.uav_z_range_m``;
positions inside a footprint below its roof plus the safety margin (invalid placements,
penalised by the reward) are left out. Each candidate's map is read once through the
environment's own provider (the UAV-map memo keeps it) at every episode's user cells, so
the RSS is exactly what the environment's hidden state reads for a UAV at that position.

Each city is one task of the executor. The study writes ``eval/perfect-information/``:
``episodes.csv`` (one row per city and evaluation episode, a column per deployment of
:data:`DEPLOYMENTS`, its coverage as a share), ``summary.csv`` (per city and deployment:
its name, the mean coverage [%] and its 95 % interval over episodes), ``average.csv`` (per
deployment: its name, the mean over the cities [%] and the std across them, NaN for one
city), ``placements.csv`` (the fixed sets, per city), ``table.md`` and a manifest (the
scenes' hashes, the parameters, each city's seconds).
"""

from __future__ import annotations

import time
from collections import defaultdict
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import pandas as pd

from ..artifacts import ArtifactLayout, atomic_directory, write_manifest
from ..config import Params
from ..env import ENV_ID
from ..env.sparsepilot_env import unwrap
from ..errors import ConfigError
from ..evaluation import oracle
from ..evaluation.stats import t_interval
from ..evaluation.tables import markdown
from ..executor import Executor
from ..propagation.lookup import bs_maps_for
from ..propagation.radiomap import RadioMap
from ..scene.export import SceneArtifact, read_scene
from .placements import (
    assign_targets,
    candidate_positions,
    covers_per_episode,
    depot_centres,
    fly,
    read_episode,
)
from .result import StudyRequest, StudyResult, Table, params_read

__all__ = ["run", "run_city", "city_inputs", "CityInputs", "CityResult", "DEPLOYMENTS", "SECTIONS"]

#: The deployments written to the study's tables, in their order, with their names.
DEPLOYMENTS = {
    "bs": "BSs alone",
    "static": "Static (the start)",
    "fixed_flown": "best fixed deployment, flown within the limits (blind)",
    "fixed_reach": "best fixed deployment, reachable from every start (blind)",
    "fixed": "best fixed placement, movement limits ignored (blind)",
    "oracle_reach": "per-episode oracle, reachable (perfect information)",
    "oracle": "per-episode oracle, limits ignored (perfect information)",
}
#: The sections the study reads, recorded in its manifest.
SECTIONS = ("episode", "radio", "coverage", "eval", "perfect_information")
#: A city's coverage rows: (label, key), in the order of its table.
_COVERAGES = (
    ("BSs alone", "bs"),
    ("Static (initial deployment)", "static"),
    ("best fixed placement", "fixed"),
    ("  greedy alone, no swaps", "fixed_greedy"),
    ("best fixed placement, reachable from every start", "fixed_reach"),
    ("best fixed placement, flown within the limits", "fixed_flown"),
    ("oracle (per episode: greedy + swaps)", "oracle"),
    ("  greedy alone", "oracle_greedy"),
    ("  exact (MILP)", "oracle_exact"),
    ("oracle, reachable (greedy assignment + swaps)", "oracle_reach"),
    ("  greedy assignment alone", "oracle_reach_greedy"),
    ("  exact (MILP)", "oracle_reach_exact"),
)
#: A city's paired gaps: (label, a, b) for a - b, in the order of its table.
_GAPS = (
    ("VALUE OF PERFECT INFORMATION: oracle - fixed", "oracle", "fixed"),
    ("  with the exact oracle: exact oracle - fixed", "oracle_exact", "fixed"),
    ("  within the limits: oracle (reach.) - fixed flown", "oracle_reach", "fixed_flown"),
    ("  ... exact oracle (reach.) - fixed flown", "oracle_reach_exact", "fixed_flown"),
    ("  oracle (reach.) - fixed (reachable from all)", "oracle_reach", "fixed_reach"),
    ("fixed - Static", "fixed", "static"),
    ("fixed flown - Static", "fixed_flown", "static"),
    ("fixed - fixed flown", "fixed", "fixed_flown"),
    ("fixed flown - fixed (reachable from all)", "fixed_flown", "fixed_reach"),
    ("oracle - oracle (reachable)", "oracle", "oracle_reach"),
    ("oracle - greedy oracle", "oracle", "oracle_greedy"),
    ("exact oracle - oracle", "oracle_exact", "oracle"),
    ("exact oracle (reach.) - oracle (reach.)", "oracle_reach_exact", "oracle_reach"),
    ("fixed - BSs alone", "fixed", "bs"),
)


@dataclass(frozen=True)
class CityInputs:
    """What every city's task reads, sent once per worker: values, except the UAV-map
    memo (content-addressed: a worker that cannot reach it computes the maps again)."""

    params: Params
    scenes: dict[str, SceneArtifact]
    bs_maps: dict[str, tuple[RadioMap, ...] | None]
    memo: dict[str, str]  # city -> UAV-map memo folder
    episodes: int
    seed: int
    lattice_m: tuple[float, float]  # the candidates' spacing across and in altitude [m]


@dataclass(frozen=True)
class CityResult:
    """What one city's task returns to the driver, which alone writes."""

    episodes: pd.DataFrame  # a row per evaluation episode, a column per deployment
    placements: pd.DataFrame  # the fixed sets [m]
    tables: tuple[Table, ...]  # the city's own tables
    maps: dict[str, int]  # UAV maps read, and how many of them were computed
    seconds: float


def city_inputs(
    params: Params, layout: ArtifactLayout, cities: list[str], episodes: int, seed: int
) -> CityInputs:
    """The cities' inputs from ``layout``: their scenes, BS maps and memo folders (an
    :class:`~sparsepilot.errors.ArtifactError` naming the stage that makes a missing scene
    or radio-map stage); the candidates' lattice from ``perfect_information`` (else the
    UAV-map lattice)."""
    scenes = {c: read_scene(layout.require_scene(c)) for c in cities}
    for c in cities:
        layout.require_radiomaps(c)
    pi, radio = params.perfect_information, params.radio
    return CityInputs(
        params,
        scenes,
        {c: bs_maps_for(layout, c, scenes[c], radio) for c in cities},
        {c: str(layout.uav_maps(c).resolve()) for c in cities},
        episodes,
        seed,
        (pi.lattice_xy_m or radio.uav_lattice_xy_m, pi.lattice_z_m or radio.uav_lattice_z_m),
    )


def _targets(candidates: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """``[M, 3]`` the assigned candidates (NaN rows for -1)."""
    return np.where(indices[:, None] >= 0, candidates[np.maximum(indices, 0)], np.nan)


def _interval(shares: np.ndarray) -> str:
    """The t interval over episodes of ``shares`` (coverage as a share), in % or pp."""
    return str(t_interval(np.asarray(shares) * 100))


def run_city(city: str, inputs: CityInputs) -> CityResult:
    """One city's deployments on its evaluation episodes, a task of the executor."""
    start = time.perf_counter()
    params, pi, e = inputs.params, inputs.params.perfect_information, inputs.params.episode
    env = gym.make(
        ENV_ID,
        scene=inputs.scenes[city],
        params=params,
        probing="ucb",
        observation="belief",
        uav_cache_dir=inputs.memo[city],
        bs_maps=inputs.bs_maps[city],
    )
    m, horizon = e.n_uavs, e.horizon
    limits = (horizon, e.max_dxy_m, e.max_dz_m, e.uav_z_range_m)
    step_limits = np.array([e.max_dxy_m, e.max_dxy_m, e.max_dz_m])
    candidates = candidate_positions(env, *inputs.lattice_m)
    evaluation = [read_episode(env, inputs.seed + k) for k in range(inputs.episodes)]
    training = [read_episode(env, pi.train_seed + k) for k in range(pi.train_episodes)]
    covers, maps = covers_per_episode(env, candidates, evaluation + training)
    cov_eval, cov_train = covers[: len(evaluation)], covers[len(evaluation) :]

    # The best blind deployments, on the training episodes only.
    everywhere = oracle.reachable_from_all(
        candidates,
        depot_centres(params),
        *limits,
        slack_m=(e.initial_spread_m, (e.initial_z_m[1] - e.initial_z_m[0]) / 2),
    )
    base_train = [ep.base for ep in training]
    fixed = oracle.fixed_placement(cov_train, base_train, m, swaps=True)
    fixed_reach = oracle.fixed_placement(cov_train, base_train, m, allowed=everywhere, swaps=True)
    greedy_only = oracle.fixed_placement(cov_train, base_train, m)

    rows: dict[str, list[float]] = defaultdict(list)
    proved = 0
    for ep, cov in zip(evaluation, cov_eval):
        reach = oracle.reachable(candidates, ep.starts, *limits)
        greedy = oracle.greedy_cover(cov, ep.base, m)[0]
        best = oracle.improve_by_swaps(cov, ep.base, greedy)
        assigned = oracle.greedy_assignment(cov, ep.base, reach)[0]
        best_reach = oracle.improve_by_swaps(cov, ep.base, assigned, allowed=reach)
        got = {
            "bs": float(ep.base.mean()),
            "static": ep.static,
            "fixed": oracle.coverage_of(fixed.indices, cov, ep.base),
            "fixed_greedy": oracle.coverage_of(greedy_only.indices, cov, ep.base),
            "fixed_reach": oracle.coverage_of(fixed_reach.indices, cov, ep.base),
            "oracle_greedy": oracle.coverage_of(greedy, cov, ep.base),
            "oracle": oracle.coverage_of(best, cov, ep.base),
            "oracle_reach_greedy": oracle.coverage_of(assigned, cov, ep.base),
            "oracle_reach": oracle.coverage_of(best_reach, cov, ep.base),
            "reach_share": float(reach.any(axis=0).mean()),
            "fixed_flown": fly(
                env, ep.seed, assign_targets(ep.starts, candidates[fixed.indices], step_limits)
            ),
            "flown_fixed_reach": fly(env, ep.seed, candidates[fixed_reach.indices]),
            "flown_oracle_reach": fly(env, ep.seed, _targets(candidates, best_reach)),
        }
        if pi.exact:
            exact, _, ok1 = oracle.exact_cover(cov, ep.base, m, time_limit_s=pi.time_limit_s)
            exact_reach, _, ok2 = oracle.exact_assignment(
                cov, ep.base, reach, time_limit_s=pi.time_limit_s
            )
            proved += ok1 and ok2
            got |= {
                "oracle_exact": oracle.coverage_of(exact, cov, ep.base),
                "oracle_reach_exact": oracle.coverage_of(exact_reach, cov, ep.base),
            }
        for key, value in got.items():
            rows[key].append(value)
    r = {k: np.array(v) for k, v in rows.items()}

    xy, z = inputs.lattice_m
    head = (
        f"{city}: fidelity {unwrap(env)._radio.provider.solver.mode}, "
        f"{len(evaluation)} evaluation episodes (seeds {evaluation[0].seed}.."
        f"{evaluation[-1].seed}), fixed placements optimised on {len(training)} others "
        f"({training[0].seed}..{training[-1].seed})"
    )
    notes = (
        f"candidates: {len(candidates)} (lattice {xy:g} m x {z:g} m, z "
        f"{e.uav_z_range_m}, invalid placements dropped); {int(everywhere.sum())} "
        f"reachable from every start; each episode's UAVs reach "
        f"{100 * r['reach_share'].mean():.0f} % of them (T = {horizon}, "
        f"{e.max_dxy_m:g} m / {e.max_dz_m:g} m a step)"
        + (f"; MILP optimality proved in {proved}/{len(evaluation)} episodes" if pi.exact else "")
    )
    coverage = pd.DataFrame(
        [(label, _interval(r[key])) for label, key in _COVERAGES if key in r],
        columns=["deployment", "mean [95 % t interval]"],
    )
    gaps = pd.DataFrame(
        [(label, _interval(r[a] - r[b])) for label, a, b in _GAPS if a in r and b in r],
        columns=["gap", "mean [95 % t interval]"],
    )
    checks = [
        (
            f"flown in the env ({name})",
            f"{np.nanmean(r[flown]) * 100:.1f} %, largest difference to the computed "
            f"coverage {np.nanmax(np.abs(r[flown] - r[key])) * 100:.2f} pp",
        )
        for name, key, flown in (
            ("fixed, reachable from all", "fixed_reach", "flown_fixed_reach"),
            ("oracle, reachable", "oracle_reach", "flown_oracle_reach"),
        )
    ]
    checks += [
        (
            f"{name} [m]",
            "; ".join(f"({x:+.0f}, {y:+.0f}, {z:.0f})" for x, y, z in candidates[placement.indices])
            + f"; training mean {100 * placement.coverage:.1f} %",
        )
        for name, placement in (
            ("best fixed placement", fixed),
            ("best fixed placement, reachable from all", fixed_reach),
        )
    ]
    tables = (
        (f"{head}: coverage [%], mean over episodes; {notes}", coverage),
        (f"{city}: paired gaps [pp], per episode", gaps),
        (
            f"{city}: the placements flown in the environment, and the fixed sets",
            pd.DataFrame(checks, columns=["check", "value"]),
        ),
    )
    episodes = pd.DataFrame(
        {
            "city": city,
            "seed": [ep.seed for ep in evaluation],
            **{k: r[k] for k in DEPLOYMENTS if k in r},
        }
    )
    placements = pd.DataFrame(
        [
            {"city": city, "placement": name, "uav": i, "x_m": x, "y_m": y, "z_m": z}
            for name, placement in (("fixed", fixed), ("fixed_reach", fixed_reach))
            for i, (x, y, z) in enumerate(candidates[placement.indices])
        ]
    )
    return CityResult(episodes, placements, tables, maps, time.perf_counter() - start)


def _summary(episodes: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """Per city and deployment: the mean coverage [%] and its 95 % t interval over
    episodes; per deployment, the mean over the cities and the std across them; and the
    table of both."""
    keys = [k for k in DEPLOYMENTS if k in episodes]
    rows = []
    for (city, key), values in episodes.melt(["city", "seed"], keys).groupby(
        ["city", "variable"], sort=False
    )["value"]:
        i = t_interval(values.to_numpy() * 100)
        rows.append(
            {
                "city": city,
                "deployment": key,
                "name": DEPLOYMENTS[key],
                "coverage_mean": i.mean,
                "coverage_low": i.low,
                "coverage_high": i.high,
            }
        )
    summary = pd.DataFrame(rows)
    by_city = summary.pivot(index="city", columns="deployment", values="coverage_mean")
    average = pd.DataFrame(
        {
            "deployment": keys,
            "name": [DEPLOYMENTS[k] for k in keys],
            "coverage_mean": [by_city[k].mean() for k in keys],
            "coverage_std": [by_city[k].std(ddof=1) for k in keys],
        }
    )
    table = pd.DataFrame(
        {
            "deployment": [DEPLOYMENTS[k] for k in keys],
            **{c: [f"{by_city.loc[c, k]:.1f}" for k in keys] for c in by_city.index},
            "average": [
                f"{a.coverage_mean:.1f}"
                + ("" if np.isnan(a.coverage_std) else f" ± {a.coverage_std:.1f}")
                for a in average.itertuples()
            ],
        }
    )
    return summary, average, table


def _check_seeds(params: Params, episodes: int, seed: int) -> None:
    """The fixed deployments' training episodes must be none of the evaluation's."""
    pi = params.perfect_information
    overlap = sorted(
        set(range(seed, seed + episodes))
        & set(range(pi.train_seed, pi.train_seed + pi.train_episodes))
    )
    if overlap:
        raise ConfigError(
            f"perfect_information.train_seed = {pi.train_seed} is invalid: its "
            f"{pi.train_episodes} episodes' seeds overlap the evaluation's "
            f"({', '.join(map(str, overlap[:5]))}...); set it past "
            f"{seed + episodes - 1}."
        )


def run(
    params: Params, layout: ArtifactLayout, executor: Executor, request: StudyRequest
) -> StudyResult:
    """Run the study in ``request.cities`` (default ``eval.cities``), on
    ``request.episodes`` evaluation episodes from ``request.seed`` (default ``eval.*``);
    write ``eval/perfect-information/``.

    Raises
    ------
    ConfigError
        If the fixed deployments' training episodes overlap the evaluation's.
    ArtifactError
        If a city's scene or radio maps are missing.
    """
    episodes = request.episodes or params.eval.episodes
    seed = params.eval.seed if request.seed is None else request.seed
    _check_seeds(params, episodes, seed)
    cities = list(request.cities or params.eval.cities)
    inputs = city_inputs(params, layout, cities, episodes, seed)
    start = time.perf_counter()
    results = executor.map(
        run_city,
        cities,
        names=cities,
        shared=inputs,
        progress=lambda done: request.progress(done * episodes, len(cities) * episodes),
    )
    frame = pd.concat([r.episodes for r in results], ignore_index=True)
    summary, average, table = _summary(frame)
    caption = (
        f"Coverage [%], the mean over {episodes} evaluation episodes per city (their "
        f"95 % intervals: summary.csv) and over the cities ± the std across them; "
        f"fixed deployments optimised on {params.perfect_information.train_episodes} "
        f"other episodes (seeds from {params.perfect_information.train_seed})"
    )
    out = layout.eval("perfect-information")
    with atomic_directory(out) as tmp:
        frame.to_csv(tmp / "episodes.csv", index=False)
        summary.to_csv(tmp / "summary.csv", index=False)
        average.to_csv(tmp / "average.csv", index=False)
        pd.concat([r.placements for r in results], ignore_index=True).to_csv(
            tmp / "placements.csv", index=False
        )
        (tmp / "table.md").write_text(markdown(table, caption), encoding="utf-8")
        write_manifest(
            tmp,
            stage="perfect-information",
            inputs={
                "cities": cities,
                "scenes": {c: s.content_hash for c, s in inputs.scenes.items()},
            },
            params=params_read(params, SECTIONS),
            summary={
                "episodes": len(frame),
                "first_seed": seed,
                "lattice_m": list(inputs.lattice_m),
                "seconds": round(time.perf_counter() - start, 1),
                "executor": executor.describe(),
                "city_seconds": {c: round(r.seconds, 1) for c, r in zip(cities, results)},
                "city_maps": dict(zip(cities, (r.maps for r in results))),
            },
        )
    tables = (*(t for r in results for t in r.tables), (caption, table))
    return StudyResult("perfect-information", out, tables)
