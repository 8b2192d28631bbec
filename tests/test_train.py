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
