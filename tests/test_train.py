"""The training stage end to end, briefly (the full 20,000 steps are a benchmark)."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from sparsepilot.agents.sac import env_kwargs_for
from sparsepilot.agents.train import train_method
from sparsepilot.errors import ArtifactError


def test_short_training_writes_model_curves_and_manifest(town, small):
    artifacts = town.directory.parents[1]
    manifest = train_method("sparsepilot", "town", small, artifacts, steps=260, seed=3)
    out = artifacts / "models" / "sparsepilot" / "seed-3"  # one folder per training seed
    assert (out / "model.zip").is_file()
    episodes = pd.read_csv(out / "episodes.csv")
    updates = pd.read_csv(out / "updates.csv")
    assert len(episodes) == 260 // small.episode.horizon
    assert set(updates.columns) == {"step", "actor_loss", "critic_loss", "ent_coef"}
    assert len(updates) > 100 and updates["critic_loss"].notna().all()
    assert json.loads((out / "manifest.json").read_text())["summary"]["steps"] == 260
    assert manifest["inputs"]["method"] == "sparsepilot" and manifest["inputs"]["seed"] == 3
    # Every episode's report count is that of T probing rounds, before each decision.
    p = small.probing
    assert (
        episodes["measurements"] <= small.episode.horizon * p.cells_per_step * p.users_per_cell
    ).all()


def test_missing_scene_and_unknown_method(tmp_path, small):
    with pytest.raises(ArtifactError, match="scenes build"):
        train_method("sparsepilot", "nowhere", small, tmp_path, seed=0, steps=10)
    with pytest.raises(ValueError, match="unknown method"):
        env_kwargs_for("ppo")


def test_the_tuned_method_trains_and_flies_with_the_tuned_sac_settings(town, small, tmp_path):
    """``sparsepilot-tuned`` reads the ``tuned`` section in place of ``sac``'s settings (its
    manifest says so, and the reuse check compares with them); every other method and
    every other SAC setting keeps ``sac``'s."""
    import io

    from stable_baselines3 import SAC

    from sparsepilot.agents.sac import method_params
    from sparsepilot.evaluation.methods import policy_from_model
    from sparsepilot.evaluation.rollout import run_episode
    from sparsepilot.methods import METHODS
    from sparsepilot.studies.profile_training import _same_inputs

    p = small.replace("radio", uav_lattice_xy_m=250.0, uav_lattice_z_m=80.0)
    p = p.replace("perfect_information", train_episodes=2)
    p = p.replace("sac", warm_start_episodes=2, warm_start_steps=20)
    tuned = method_params(p, "sparsepilot-tuned")
    got = (tuned.sac.action, tuned.sac.warm_start, tuned.sac.ent_coef, tuned.sac.residual_reach_m)
    assert got == (
        p.tuned.action,
        p.tuned.warm_start,
        p.tuned.ent_coef,
        p.tuned.residual_reach_m,
    )
    assert tuned.sac.total_steps == p.sac.total_steps
    assert method_params(p, "sparsepilot") is p
    artifacts = town.directory.parents[1]
    manifest = train_method("sparsepilot-tuned", "town", p, artifacts, steps=60, seed=1)
    assert manifest["params"]["sac"]["action"] == p.tuned.action == "residual"
    out = artifacts / "models" / "sparsepilot-tuned" / "seed-1"
    steps = manifest["summary"]["steps"]
    assert _same_inputs(out / "manifest.json", tuned, "town", steps)
    assert not _same_inputs(out / "manifest.json", p, "town", steps)
    # Flown in evaluation with its residual action, anchored at the town's fixed deployment.
    import gymnasium as gym

    from sparsepilot.agents.actions import ActionMap
    from sparsepilot.env import ENV_ID

    env = gym.make(ENV_ID, scene=town, params=tuned, uav_cache_dir=str(tmp_path))
    model = (out / "model.zip").read_bytes()
    SAC.load(io.BytesIO(model), device="cpu")
    method = METHODS["sparsepilot-tuned"]
    policy = policy_from_model(method, model, 1, str(out), ActionMap.from_params(tuned.sac), env)
    assert policy.anchor is not None
    record = run_episode(env, method, policy, 7)
    assert len(record.steps) == p.episode.horizon
