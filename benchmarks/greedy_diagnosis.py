"""Why Greedy scores below Static, measured on paired seeds.

The paper's Greedy: "identifies currently uncovered GUs at each step and moves all UAVs
toward their horizontal centroid under the same movement constraints, with altitudes
unchanged". Ours flew every UAV onto that one centroid and scored below Static. This runs,
on the same evaluation seeds (``eval.seed`` .. + episodes) of one city, with the
environment built as the evaluation stage builds it:

- the references: Static, Open-loop and the registered Greedy (``greedy``: the
  ``greedy-separation`` reading at 250 m: its row should equal that one);
- readings of the paper's text that keep its rule (one centroid of the uncovered users,
  altitudes unchanged, the same limits):

  * ``greedy-collapse``: every UAV straight to the centroid (the literal reading; the
    reference of the paired differences),
  * ``greedy-formation``: the formation moves, every UAV by the same displacement, the one
    that takes the formation's mean to the centroid (offsets kept),
  * ``greedy-separation``: every UAV straight towards the centroid, nearest first, each
    stopping before it would come within ``--separation`` m of a UAV ahead of it (or
    closer to one than it already is): the registered ``greedy``;

- beyond the text (one centroid per UAV, i.e. k-means-like, not "their centroid"):
  ``greedy-nearest``, each UAV towards the centroid of the uncovered users nearest to it;
- diagnostics that change the setting, not the rule: Static and Greedy from a higher
  start (``--start-z``), and, with ``--fidelity converged``, on converged radio maps
  (~1 s a new UAV map; they are memoised in a scratch folder, not in artifacts/).

Per episode it records the final coverage (what the evaluation reports), the best coverage
over the steps, the final spread of the UAVs (mean horizontal distance to their mean) and,
for the centroid rule, the users within ``--radius`` m of the final uncovered centroid and
its distance to the nearest hotspot centre (the layout's centres, redrawn from the seed as
``sample_users`` draws them). It prints one table: mean coverage [%], the paired
difference to ``greedy-collapse`` with a 95 % paired t interval [pp], best-step coverage and
mean final spread [m]; for each start altitude the paired difference greedy-collapse -
Static; and a co-location check: at the collapsed Greedy's final point, the coverage of
the five UAVs on that point against the five at their start offsets around it, per radio
fidelity (``--colocation``; whether stacking costs coverage beyond the paper maps'
sampling holes). The separation (250 m) was chosen with ``--seed 2000``, not on the
evaluation seeds. Paper-fidelity UAV maps come from the memo in artifacts/uav-maps.

    python benchmarks/greedy_diagnosis.py [--city raleigh] [--episodes 20] [--seed 1000]
        [--separation 250] [--start-z 130 150 200 220] [--fidelity paper|converged]
        [--colocation paper converged]
"""

from __future__ import annotations

import argparse
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from gymnasium.utils import seeding
from scipy import stats

from sparsepilot.agents.baselines import BASELINES, GreedyPolicy, _towards
from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.config import load_params
from sparsepilot.env.sparsepilot_env import SparsePilotEnv
from sparsepilot.env.view import NetworkView
from sparsepilot.evaluation.rollout import run_episode
from sparsepilot.methods import METHODS
from sparsepilot.scene.export import read_scene

REFERENCE = "greedy-collapse"


def _uncovered_centroid(view: NetworkView) -> np.ndarray | None:
    uncovered = view.users[~view.covered]
    return uncovered.mean(axis=0) if len(uncovered) else None


@dataclass
class Formation:
    """The formation's mean to the centroid, every UAV by the same displacement."""

    name: str = "greedy-formation"

    def reset(self, rng, view):
        pass

    def act(self, observation, view):
        centroid = _uncovered_centroid(view)
        if centroid is None:
            return np.zeros(3 * len(view.uavs), np.float32)
        shift = np.clip(centroid - view.uavs[:, :2].mean(axis=0), -view.limits[:2], view.limits[:2])
        return _towards(view, view.uavs[:, :2] + shift)


@dataclass
class Nearest:
    """Each UAV towards the centroid of the uncovered users nearest to it (stays if none)."""

    name: str = "greedy-nearest"

    def reset(self, rng, view):
        pass

    def act(self, observation, view):
        uncovered = view.users[~view.covered]
        targets = view.uavs[:, :2].copy()
        if len(uncovered):
            owner = np.argmin(
                np.linalg.norm(uncovered[:, None] - view.uavs[None, :, :2], axis=2), axis=1
            )
            for i in np.unique(owner):
                targets[i] = uncovered[owner == i].mean(axis=0)
        return _towards(view, targets)


def _hotspots(seed: int, episode) -> np.ndarray:
    """The hotspot centres of ``seed``: ``sample_users``' first draw from the env's rng."""
    rng, _ = seeding.np_random(seed)
    return rng.uniform(
        -episode.hotspot_extent_m, episode.hotspot_extent_m, size=(episode.n_hotspots, 2)
    )


def _episode(env, policy, seed: int, radius: float) -> dict[str, float]:
    record = run_episode(env, METHODS["greedy"], policy, seed)
    xy = record.steps[-1].uavs[:, :2]
    # The uncovered centroid the last action aimed at (the view before the last step).
    before = record.steps[-2].best_rss_dbm if len(record.steps) > 1 else record.initial_best_rss_dbm
    uncovered = record.users[before < env.params.coverage.threshold_dbm]
    row = {
        "coverage": 100 * record.steps[-1].coverage,
        "best": 100 * max(s.coverage for s in record.steps),
        "spread": float(np.mean(np.linalg.norm(xy - xy.mean(axis=0), axis=1))),
    }
    if len(uncovered):
        centroid = uncovered.mean(axis=0)
        row["near_centroid"] = float(
            np.sum(np.linalg.norm(record.users - centroid, axis=1) < radius)
        )
        hotspots = _hotspots(seed, env.params.episode)
        row["centroid_to_hotspot"] = float(np.min(np.linalg.norm(hotspots - centroid, axis=1)))
        row["near_hotspot"] = float(
            np.max(
                np.sum(
                    np.linalg.norm(record.users[:, None] - hotspots[None], axis=2) < radius, axis=0
                )
            )
        )
    return row


def _ci(diff: np.ndarray) -> tuple[float, float, float]:
    mean = float(diff.mean())
    if len(diff) < 2 or np.allclose(diff, diff[0]):
        return mean, mean, mean
    half = stats.t.ppf(0.975, len(diff) - 1) * diff.std(ddof=1) / np.sqrt(len(diff))
    return mean, mean - half, mean + half


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--artifacts", type=Path, default=Path("artifacts"))
    parser.add_argument("--city", default="raleigh")
    parser.add_argument("--episodes", type=int, default=None, help="default eval.episodes")
    parser.add_argument("--seed", type=int, default=None, help="default eval.seed")
    parser.add_argument(
        "--separation", type=float, default=250.0, help="greedy-separation's minimum distance [m]"
    )
    parser.add_argument(
        "--radius",
        type=float,
        default=250.0,
        help="users within this of the final centroid are counted [m]",
    )
    parser.add_argument(
        "--start-z",
        nargs="*",
        type=float,
        default=[130.0, 150.0, 200.0, 220.0],
        help="extra start altitude ranges, pairs: low high ...",
    )
    parser.add_argument("--fidelity", default=None, help="radio fidelity (default radio.fidelity)")
    parser.add_argument(
        "--variants",
        nargs="*",
        default=None,
        help="a subset of the table's rows (greedy-collapse always runs)",
    )
    parser.add_argument(
        "--colocation",
        nargs="*",
        default=["paper"],
        help="fidelities of the co-location check (converged: ~2 min)",
    )
    args = parser.parse_args()
    params = load_params()
    episodes = args.episodes or params.eval.episodes
    first = params.eval.seed if args.seed is None else args.seed
    seeds = range(first, first + episodes)
    layout = ArtifactLayout(args.artifacts)
    scene = read_scene(layout.require_scene(args.city))
    bs_dir, uav_dir = layout.radiomaps(args.city), layout.uav_maps(args.city)
    scratch = None
    if args.fidelity and args.fidelity != params.radio.fidelity:
        scratch = tempfile.TemporaryDirectory(prefix="greedy-diagnosis-")
        uav_dir = Path(scratch.name)
        params = params.replace("radio", fidelity=args.fidelity)

    def environment(p):
        # As the evaluation stage builds it (static, greedy, open-loop: belief, UCB).
        return SparsePilotEnv(
            scene,
            p,
            probing="ucb",
            observation="belief",
            cache_dir=str(bs_dir),
            uav_cache_dir=str(uav_dir),
        )

    def run(env, factory) -> list[dict[str, float]]:
        return [_episode(env, factory(), s, args.radius) for s in seeds]

    env = environment(params)
    variants = {
        "static": (BASELINES["static"], "reference"),
        "open-loop": (BASELINES["open-loop"], "reference"),
        "greedy": (BASELINES["greedy"], "registered"),
        # The registered Greedy with no separation is the literal reading (every UAV onto
        # the centroid).
        "greedy-collapse": (lambda: GreedyPolicy("greedy-collapse", separation_m=0.0), "text"),
        "greedy-formation": (Formation, "text"),
        "greedy-separation": (
            lambda: GreedyPolicy("greedy-separation", separation_m=args.separation),
            "text",
        ),
        "greedy-nearest": (Nearest, "beyond text"),
    }
    chosen = args.variants or list(variants)
    unknown = set(chosen) - set(variants)
    if unknown:
        parser.error(f"unknown variants {sorted(unknown)}; known: {list(variants)}")
    chosen = list(dict.fromkeys([*chosen, REFERENCE]))
    rows = {
        name: (run(env, variants[name][0]), variants[name][1])
        for name in variants
        if name in chosen
    }
    reference = np.array([r["coverage"] for r in rows[REFERENCE][0]])
    print(
        f"{args.city}, {episodes} paired seeds {seeds.start}..{seeds.stop - 1}, fidelity "
        f"{params.radio.fidelity}, start z {params.episode.initial_z_m} m"
    )
    print(
        f"{'method / variant':<28} {'reading':<12} {'coverage %':>10} "
        f"{'vs ' + REFERENCE + ' [pp], 95% CI':>38} {'best step %':>11} {'spread m':>9}"
    )
    for name, (episode_rows, reading) in rows.items():
        coverage = np.array([r["coverage"] for r in episode_rows])
        if name == "greedy-separation":
            name = f"{name} {args.separation:.0f} m"
        mean, low, high = _ci(coverage - reference)
        print(
            f"{name:<28} {reading:<12} {coverage.mean():10.1f} "
            f"{mean:+18.1f} [{low:+6.1f}, {high:+6.1f}] "
            f"{np.mean([r['best'] for r in episode_rows]):11.1f} "
            f"{np.mean([r['spread'] for r in episode_rows]):9.0f}"
        )
    collapse = rows[REFERENCE][0]
    near = [r["near_centroid"] for r in collapse if "near_centroid" in r]
    hot = [r["centroid_to_hotspot"] for r in collapse if "centroid_to_hotspot" in r]
    best = [r["near_hotspot"] for r in collapse if "near_hotspot" in r]
    print(
        f"\n{REFERENCE}: the last uncovered centroid has {np.mean(near):.1f} of "
        f"{params.episode.n_users} users within {args.radius:.0f} m (median "
        f"{np.median(near):.0f}; the densest hotspot centre {np.mean(best):.1f}) and lies "
        f"{np.mean(hot):.0f} m (median {np.median(hot):.0f} m; hotspot std "
        f"{params.episode.hotspot_std_m:.0f} m) from the nearest hotspot centre"
    )

    heights = [tuple(params.episode.initial_z_m)] + list(
        zip(args.start_z[::2], args.start_z[1::2], strict=True)
    )
    print(f"\nstart altitude: Static vs {REFERENCE}, paired, {episodes} seeds")
    print(f"{'start z m':<12} {'static %':>9} {'greedy %':>9} {'greedy - static [pp], 95% CI':>32}")
    for z in heights:
        if z == tuple(params.episode.initial_z_m):
            env_z, greedy_rows = env, rows[REFERENCE][0]
        else:
            env_z = environment(params.replace("episode", initial_z_m=list(z)))
            greedy_rows = run(env_z, variants[REFERENCE][0])
        static = np.array([r["coverage"] for r in run(env_z, BASELINES["static"])])
        greedy = np.array([r["coverage"] for r in greedy_rows])
        mean, low, high = _ci(greedy - static)
        print(
            f"{z[0]:.0f}-{z[1]:<8.0f} {static.mean():9.1f} {greedy.mean():9.1f} "
            f"{mean:+12.1f} [{low:+6.1f}, {high:+6.1f}]"
        )

    # Co-location: the collapsed Greedy's final point, held fixed; the five UAVs on it (as
    # Greedy leaves them) or at their start offsets around it (as the formation keeps them).
    finals = [
        (s, run_episode(env, METHODS["greedy"], variants[REFERENCE][0](), s))
        for s in seeds
        if args.colocation
    ]
    print(f"\nco-location at the collapsed Greedy's final point, paired, {episodes} seeds")
    print(
        f"{'fidelity':<12} {'on one point %':>14} {'start offsets %':>15} "
        f"{'offsets - one point [pp], 95% CI':>34}"
    )
    for fidelity in args.colocation:
        memo = None
        if fidelity == params.radio.fidelity:
            check = env
        else:
            memo = tempfile.TemporaryDirectory(prefix="greedy-diagnosis-")
            check = SparsePilotEnv(
                scene,
                params.replace("radio", fidelity=fidelity),
                probing="ucb",
                observation="belief",
                cache_dir=str(bs_dir),
                uav_cache_dir=memo.name,
            )
        one, spread = [], []
        for s, record in finals:
            check.reset(seed=s)
            final = record.steps[-1].uavs
            offsets = record.initial_uavs[:, :2] - record.initial_uavs[:, :2].mean(axis=0)
            moved = final.copy()
            moved[:, :2] = final[:, :2].mean(axis=0) + offsets
            one.append(100 * check._network_state(final).coverage)
            spread.append(100 * check._network_state(moved).coverage)
        one, spread = np.array(one), np.array(spread)
        mean, low, high = _ci(spread - one)
        print(
            f"{fidelity:<12} {one.mean():14.1f} {spread.mean():15.1f} "
            f"{mean:+16.1f} [{low:+6.1f}, {high:+6.1f}]"
        )
        if memo is not None:
            memo.cleanup()
    if scratch is not None:
        scratch.cleanup()


if __name__ == "__main__":
    main()
