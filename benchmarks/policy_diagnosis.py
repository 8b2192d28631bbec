"""Why the trained controller stops short of a fixed deployment.

Two measurements on a city's evaluation episodes, for each training seed of a method:

- from its episode logs (``artifacts/logs/<study>/``): where its UAVs end (mean altitude,
  the closest pair's distance, the mean distance from the region's centre), how far it
  moves per step (the mean |action|, 1 = the movement limit), and the coverage after
  each step (0 = the start): a policy still climbing at the last step is short of time
  or speed, not of information;
- the same policy rolled out with its deterministic action scaled by ``--gains`` (clipped
  to the limits), so the same directions flown faster: where that raises coverage, the
  policy knows where to go and goes there too slowly (SAC's squashed Gaussian rarely
  commands the limit, and the movement penalty w_M charges every metre);
- and with its horizontal action kept and every UAV climbing at the limit ("climb"): where
  that raises coverage, the policy flies too low.

    python benchmarks/policy_diagnosis.py [--artifacts artifacts] [--study belief-evidence]
        [--city raleigh] [--method sparsepilot] [--episodes 20] [--gains 1 1.5 2 4]
"""

from __future__ import annotations

import argparse
import io
from pathlib import Path

import numpy as np

from sparsepilot.agents.sac import env_kwargs_for
from sparsepilot.artifacts import MODEL_FILE, ArtifactLayout
from sparsepilot.config import load_params
from sparsepilot.env.sparsepilot_env import SparsePilotEnv
from sparsepilot.evaluation.stats import t_interval
from sparsepilot.logs.reader import read_log
from sparsepilot.scene.export import read_scene


def log_figures(path: Path) -> dict[str, float | list[float]]:
    """Where a logged policy's UAVs end, how fast it moves, and its coverage per step."""
    z, pair, centre, speed, per_step = [], [], [], [], []
    for episode, _ in read_log(path).episodes:
        final = episode.steps[-1].uavs  # [M, 3] [m]
        d = np.linalg.norm(final[:, None, :2] - final[None, :, :2], axis=2)
        z.append(final[:, 2].mean())
        pair.append(d[np.triu_indices(len(final), 1)].min())
        centre.append(np.linalg.norm(final[:, :2], axis=1).mean())
        speed.append(np.abs(np.array([s.action for s in episode.steps])).mean())
        per_step.append([episode.initial_coverage] + [s.coverage for s in episode.steps])
    return {
        "z": float(np.mean(z)),
        "pair": float(np.mean(pair)),
        "centre": float(np.mean(centre)),
        "speed": float(np.mean(speed)),
        "coverage": list(100 * np.mean(per_step, axis=0)),
    }


def rollout(env: SparsePilotEnv, model, seed: int, gain: float, climb: bool = False) -> float:
    """Final coverage of one episode with the policy's action scaled by ``gain`` (and, with
    ``climb``, its vertical action replaced by the full climb)."""
    obs, info = env.reset(seed=seed)
    for _ in range(env.params.episode.horizon):
        action, _ = model.predict(obs, deterministic=True)
        action = np.clip(gain * action, -1.0, 1.0).reshape(-1, 3)  # [M, 3]
        if climb:
            action[:, 2] = 1.0
        obs, _, _, _, info = env.step(action.ravel())
    return float(info["coverage"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--artifacts", type=Path, default=Path("artifacts"))
    parser.add_argument(
        "--study", default="belief-evidence", help="the study whose episode logs are read"
    )
    parser.add_argument("--city", default="raleigh")
    parser.add_argument("--method", default="sparsepilot")
    parser.add_argument("--episodes", type=int, default=None)
    parser.add_argument("--gains", type=float, nargs="+", default=[1.0, 1.5, 2.0, 4.0])
    parser.add_argument("--profile", default=None)
    args = parser.parse_args()
    from stable_baselines3 import SAC

    params = load_params(profile=args.profile)
    layout = ArtifactLayout(args.artifacts)
    episodes = args.episodes or params.eval.episodes
    seeds = [params.eval.seed + e for e in range(episodes)]
    print(
        f"{args.city}: every method's logs of the {args.study} study (for comparison), "
        f"then {args.method} rolled out"
    )
    print(
        f"{'run':44} {'z [m]':>6} {'pair [m]':>9} {'centre [m]':>11} {'|a|':>5}  "
        f"coverage after each step [%]"
    )
    for path in sorted(layout.logs(args.study).glob(f"{args.city}__*.mcap")):
        f = log_figures(path)
        print(
            f"{path.stem:44} {f['z']:6.0f} {f['pair']:9.0f} {f['centre']:11.0f} "
            f"{f['speed']:5.2f}  " + " ".join(f"{c:.0f}" for c in f["coverage"])
        )
    scene = read_scene(layout.require_scene(args.city))
    env = SparsePilotEnv(
        scene,
        params,
        **env_kwargs_for(args.method),
        cache_dir=str(layout.radiomaps(args.city)),
        uav_cache_dir=str(layout.uav_maps(args.city)),
    )
    print(
        f"\n{args.method} rolled out with its action x gain, {episodes} episodes "
        f"(seeds {seeds[0]}..{seeds[-1]}), final coverage [%] [95 % interval over "
        f"episodes]; last column: the gain's paired difference to gain 1 [pp]"
    )
    for seed in params.sac.seeds:
        path = layout.model(args.method, seed) / MODEL_FILE
        if not path.is_file():
            continue
        model = SAC.load(io.BytesIO(path.read_bytes()), device="cpu")
        base = np.array([rollout(env, model, s, 1.0) for s in seeds])
        for gain, climb in [(g, False) for g in args.gains] + [(1.0, True)]:
            cov = (
                base
                if (gain, climb) == (1.0, False)
                else np.array([rollout(env, model, s, gain, climb) for s in seeds])
            )
            i, d = t_interval(100 * cov), t_interval(100 * (cov - base))
            what = "climb    " if climb else f"gain {gain:4.1f}"
            print(
                f"  seed {seed}, {what}: {i.mean:5.1f} [{i.low:5.1f}, "
                f"{i.high:5.1f}]   {d.mean:+5.1f} [{d.low:+5.1f}, {d.high:+5.1f}]",
                flush=True,
            )


if __name__ == "__main__":
    main()
