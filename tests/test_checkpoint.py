"""Training checkpoints: a training stopped half-way and run again resumes from its last
checkpoint and ends exactly where an uninterrupted run ends."""

from __future__ import annotations

import json
import warnings

import gymnasium
import pandas as pd
import pytest
import torch

from sparsepilot.agents.sac import CheckpointIgnored, train_sac
from sparsepilot.env import ENV_ID
from sparsepilot.env.sparsepilot_env import SparsePilotEnv
from sparsepilot.errors import ConfigError

STEPS, EVERY, KILL_AT = 220, 50, 163  # SB3 learns from step 101 (learning_starts = 100)


class Killed(Exception):
    """What a worker killed at some step looks like to the caller."""


@pytest.fixture(scope="module")
def tiny(small):
    return small.replace("sac", net_arch=(32, 32), batch_size=32, checkpoint_every=EVERY)


@pytest.fixture(scope="module")
def maps(tmp_path_factory):
    return str(tmp_path_factory.mktemp("radiomaps"))


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _train(town, params, maps, seed=3, checkpoint_dir=None, kill_at=None, seen=None, raw=False):
    """A fresh environment (as in a new worker, from ``gymnasium.make``; ``raw``: the
    environment itself), trained with ``seed``; the steps run are appended to ``seen``."""
    env = (
        SparsePilotEnv(town, params, cache_dir=maps)
        if raw
        else gymnasium.make(ENV_ID, scene=town, params=params, cache_dir=maps)
    )

    def progress(step):
        if seen is not None:
            seen.append(step)
        if step == kill_at:
            raise Killed(step)

    return train_sac(env, params.sac, seed, STEPS, progress, checkpoint_dir=checkpoint_dir)


def _checkpoints(directory):
    return sorted(p.name for p in directory.iterdir())


def _assert_same(a, b):
    (model_a, curves_a), (model_b, curves_b) = a, b
    params_a, params_b = model_a.policy.state_dict(), model_b.policy.state_dict()
    assert params_a.keys() == params_b.keys()
    for name in params_a:
        assert torch.equal(params_a[name], params_b[name]), name
    assert torch.equal(model_a.log_ent_coef, model_b.log_ent_coef)
    pd.testing.assert_frame_equal(curves_a.episodes, curves_b.episodes, check_exact=True)
    pd.testing.assert_frame_equal(curves_a.updates, curves_b.updates, check_exact=True)


@pytest.fixture(scope="module")
def uninterrupted(town, tiny, maps):
    # A first run fills the map cache. A map computed in a run is used at float64 while the
    # cache keeps float32 gains, so a run that reads the maps differs from one that made
    # them in the last digits (sparsepilot.propagation.cache, not the checkpoints): every
    # run compared here reads them.
    _train(town, tiny, maps)
    return _train(town, tiny, maps)


def test_gymnasium_make_trains_what_the_raw_environment_trains(town, tiny, maps, uninterrupted):
    _assert_same(_train(town, tiny, maps, raw=True), uninterrupted)


def test_a_killed_training_resumes_where_it_stopped(town, tiny, maps, uninterrupted, tmp_path):
    with pytest.raises(Killed):
        _train(town, tiny, maps, checkpoint_dir=tmp_path, kill_at=KILL_AT)
    # The last complete checkpoint: at an episode's end, every 50 steps.
    assert _checkpoints(tmp_path) == ["step-000000150"]
    meta = json.loads((tmp_path / "step-000000150" / "checkpoint.json").read_text())
    assert meta["steps_done"] == 150 and set(meta["files"]) == {
        "model.pt",
        "buffer.npz",
        "state.pkl",
    }
    seen = []
    with warnings.catch_warnings():
        warnings.simplefilter("error", CheckpointIgnored)
        resumed = _train(town, tiny, maps, checkpoint_dir=tmp_path, seen=seen)
    assert seen == list(range(151, STEPS + 1))
    _assert_same(resumed, uninterrupted)
    assert (resumed[1].resumed_from_step, uninterrupted[1].resumed_from_step) == (150, 0)
    assert len(resumed[1].episodes) == STEPS // tiny.episode.horizon
    assert resumed[1].updates["step"].tolist() == list(range(102, STEPS + 1))
    # A finished training leaves its final state: a rerun returns it without training.
    assert _checkpoints(tmp_path) == [f"step-{STEPS:09d}"]
    seen = []
    again = _train(town, tiny, maps, checkpoint_dir=tmp_path, seen=seen)
    assert seen == []
    _assert_same(again, uninterrupted)
    assert again[1].resumed_from_step == STEPS


def test_a_checkpoint_of_other_inputs_is_not_resumed(town, tiny, maps, uninterrupted, tmp_path):
    other = tiny.replace("sac", learning_rate=1e-3)
    with pytest.raises(Killed):
        _train(town, other, maps, checkpoint_dir=tmp_path, kill_at=KILL_AT)
    with pytest.warns(
        CheckpointIgnored, match="step-000000150 ignored: it was made with other inputs"
    ):
        result = _train(town, tiny, maps, checkpoint_dir=tmp_path)
    _assert_same(result, uninterrupted)  # trained from zero
    assert _checkpoints(tmp_path) == [f"step-{STEPS:09d}"]  # the stale one replaced
    # Another seed is another training too.
    with pytest.warns(CheckpointIgnored, match="other inputs"), pytest.raises(Killed):
        _train(town, tiny, maps, seed=4, checkpoint_dir=tmp_path, kill_at=KILL_AT)
    # The schedule is not: with checkpoints every 100 steps it resumes from step 150.
    sparser = tiny.replace("sac", checkpoint_every=100)
    with warnings.catch_warnings():
        warnings.simplefilter("error", CheckpointIgnored)
        seen = []
        _, curves = _train(town, sparser, maps, seed=4, checkpoint_dir=tmp_path, seen=seen)
    assert seen[0] == 151 and len(curves.episodes) == STEPS // tiny.episode.horizon


@pytest.mark.parametrize("damage", ["truncate", "delete", "garble-json"])
def test_a_damaged_checkpoint_is_not_resumed(town, tiny, maps, uninterrupted, tmp_path, damage):
    with pytest.raises(Killed):
        _train(town, tiny, maps, checkpoint_dir=tmp_path, kill_at=KILL_AT)
    folder = tmp_path / "step-000000150"
    if damage == "truncate":
        data = (folder / "buffer.npz").read_bytes()
        (folder / "buffer.npz").write_bytes(data[: len(data) // 2])
        why = "buffer.npz is damaged"
    elif damage == "delete":
        (folder / "state.pkl").unlink()
        why = "state.pkl is missing"
    else:
        (folder / "checkpoint.json").write_text("{not json")
        why = "checkpoint.json cannot be read"
    # A write killed half-way leaves a temporary folder, which is cleared.
    (tmp_path / ".step-000000200.tmp-x").mkdir()
    with pytest.warns(CheckpointIgnored, match=why):
        result = _train(town, tiny, maps, checkpoint_dir=tmp_path)
    _assert_same(result, uninterrupted)
    assert _checkpoints(tmp_path) == [f"step-{STEPS:09d}"]


def test_checkpoint_every_is_validated(tiny):
    with pytest.raises(ConfigError, match="checkpoint_every"):
        tiny.replace("sac", checkpoint_every=0)
