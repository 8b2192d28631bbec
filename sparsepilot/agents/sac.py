"""SAC training with stable-baselines3, as the paper sets it.

Methods: ``sparsepilot`` (belief observation, UCB probing), ``sparsepilot-random``
(belief observation, random probing: SparsePilot w/o UCB) and ``raw-sac`` (the full
per-user observation, no belief map). The environment is ``SparsePilot-v0`` as
:func:`gymnasium.make` gives it (its default wrappers change no observation, reward or
random draw, so training on it equals training on the raw environment bit for bit).

Checkpoints
-----------
With a ``checkpoint_dir``, :func:`train_sac` saves the whole training state there at the
first episode end at least ``sac.checkpoint_every`` steps after the previous checkpoint,
and once more when training completes; a later call with the same directory and inputs
resumes from the newest complete checkpoint and ends with the model and curves of an
uninterrupted run, bit for bit (same machine, library versions and torch thread count),
whenever the radio maps are read rather than computed during the run: a map computed in
a run is used at float64 while the map cache stores float32 gains
(:mod:`sparsepilot.propagation.cache`), so a run that computes maps and one that reads them
drift apart in the last digits, interrupted or not.

A checkpoint holds everything the rest of a run reads: the policy's, the optimizers' and
the entropy coefficient's state; the replay buffer's filled rows, ``pos`` and ``full``;
SB3's counters, last observation, episode-info buffers and logger values; the state of
Python's, NumPy's and torch's generators, of the action space's and of the environment's
``np_random`` before the reset of the episode that starts at the checkpoint; and the curves
so far. Checkpoints are taken only between two SB3 iterations at an episode's end, where
the environment carries nothing across episodes but ``np_random``: resuming restores that
generator and replays the reset, which must return the saved observation. Not restored,
because nothing of the model or the curves reads them: the ``Monitor`` wrapper's lists of
past episodes and wall times, the environment's ``np_random_seed`` attribute and a pending
``VecEnv`` seed.

A checkpoint is the folder ``<checkpoint_dir>/step-<n>/`` (``model.pt``, ``buffer.npz``,
``state.pkl``, ``checkpoint.json``), written whole or not at all
(:func:`~sparsepilot.artifacts.atomic_directory`); older ones are removed once a newer one
is in place. ``checkpoint.json`` records a key (a hash of the SAC parameters that shape
training, the steps, the seed, the environment's class, spaces, parameters, scene hash,
observation, probing, imperfections, radio engine, fidelity and seed, and the versions of
SB3, torch, NumPy and Gymnasium) and the SHA-256 of every file. A checkpoint with another
key, a missing or damaged file, or a reset that does not replay is ignored with a
:class:`CheckpointIgnored` warning and training starts from zero, then overwrites it.
``state.pkl`` is a pickle: load checkpoints only from directories this toolkit wrote. One
training per directory at a time (a new run removes the temporary folders of writes that
were killed).
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import pickle
import random
import re
import shutil
import warnings
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypedDict

import gymnasium as gym
import numpy as np
import pandas as pd

from ..artifacts import atomic_directory, sha256_file
from ..config import Params, SACParams
from ..methods import METHODS, trained_method

__all__ = ["env_kwargs_for", "method_params", "TrainingCurves", "train_sac", "CheckpointIgnored"]

_FORMAT = 1
_FILES = ("model.pt", "buffer.npz", "state.pkl")
_STEP_DIR = re.compile(r"step-(\d+)")
_UPDATE_COLUMNS = ["step", "actor_loss", "critic_loss", "ent_coef"]
# The parameters the environment reads (the scene's come with its hash).
_ENV_SECTIONS = ("radio", "coverage", "episode", "probing", "belief", "reward")


class CheckpointIgnored(UserWarning):
    """A training checkpoint was not resumed from (other inputs, damaged, not replayable)."""


class EnvKwargs(TypedDict):
    """The keyword arguments of ``SparsePilot-v0`` that a trained method fixes."""

    observation: str
    probing: str


def method_params(params: Params, method: str) -> Params:
    """The parameters ``method`` trains and flies with: ``params`` itself, or for a tuned
    method (:attr:`sparsepilot.methods.Method.tuned`) with the ``tuned`` section's SAC
    settings in place of ``sac``'s."""
    if method not in METHODS or not METHODS[method].tuned:
        return params
    t = params.tuned
    return params.replace(
        "sac",
        action=t.action,
        warm_start=t.warm_start,
        ent_coef=t.ent_coef,
        residual_reach_m=t.residual_reach_m,
    )


def env_kwargs_for(method: str) -> EnvKwargs:
    """The environment a trained method learns in (:data:`sparsepilot.methods.TRAINED`)."""
    m = trained_method(method)
    return {"observation": m.observation, "probing": m.probing}


@dataclass(frozen=True)
class TrainingCurves:
    """Per-episode returns and per-update losses, as recorded during training."""

    episodes: pd.DataFrame  # step, episode_reward, coverage, measurements
    updates: pd.DataFrame  # step, actor_loss, critic_loss, ent_coef
    #: The steps a checkpoint held when this call began (0: trained from the start), so
    #: that the time the call took is not read as the whole training's.
    resumed_from_step: int = 0


#: A reset to replay: its seed, or (seed None) the environment's generator state before it.
_Reset = tuple[int | None, Mapping[str, Any] | None]


class _ReplayableReset(gym.Wrapper):
    """Remembers the environment's generator state before each reset, so that a resumed
    run can replay the reset of the episode a checkpoint was taken at."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.last_reset: _Reset = (None, None)
        self._replay: _Reset | None = None

    def replay_next_reset(self, last_reset: _Reset | None) -> None:
        self._replay = last_reset

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if self._replay is not None:  # the checkpoint's reset instead of this one
            seed, state = self._replay
            self._replay = None
            if state is not None:
                self.unwrapped.np_random.bit_generator.state = copy.deepcopy(state)
        state = (
            None
            if seed is not None
            else copy.deepcopy(self.unwrapped.np_random.bit_generator.state)
        )
        self.last_reset = (seed, state)
        return self.env.reset(seed=seed, options=options)


def _callback(
    progress: Callable[[int], None], checkpoint: Callable[[Any], None] | None, every: int
):
    from stable_baselines3.common.callbacks import BaseCallback

    class Recorder(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.episodes: list[dict[str, Any]] = []
            self.updates: list[dict[str, Any]] = []
            self._return = 0.0
            self.last_checkpoint = 0

        def _on_step(self) -> bool:
            reward, done = float(self.locals["rewards"][0]), bool(self.locals["dones"][0])
            self._return += reward
            if done:
                info = self.locals["infos"][0]
                self.episodes.append(
                    {
                        "step": self.num_timesteps,
                        "episode_reward": self._return,
                        "coverage": info["coverage"],
                        "measurements": info["measurements"],
                    }
                )
                self._return = 0.0
            values = self.model.logger.name_to_value
            if "train/actor_loss" in values:
                self.updates.append(
                    {
                        "step": self.num_timesteps,
                        "actor_loss": values["train/actor_loss"],
                        "critic_loss": values["train/critic_loss"],
                        "ent_coef": values.get("train/ent_coef", np.nan),
                    }
                )
            progress(self.num_timesteps)
            return True

        # Between two SB3 iterations: the last step is stored and trained on.
        def _on_rollout_start(self) -> None:
            n = self.model.num_timesteps
            starts = self.model._last_episode_starts
            assert starts is not None  # SB3 sets it before the first rollout
            if checkpoint is not None and n - self.last_checkpoint >= every and bool(starts[0]):
                checkpoint(self)
                self.last_checkpoint = n

        def _on_training_end(self) -> None:
            if checkpoint is not None and self.model.num_timesteps > self.last_checkpoint:
                checkpoint(self)
                self.last_checkpoint = self.model.num_timesteps

        def state(self) -> dict[str, Any]:
            return {"episodes": self.episodes, "updates": self.updates, "return": self._return}

        def restore(self, state: dict[str, Any], steps_done: int) -> None:
            self.episodes, self.updates = list(state["episodes"]), list(state["updates"])
            self._return, self.last_checkpoint = state["return"], steps_done

    return Recorder()


def _new_model(env, sac: SACParams, seed: int, steps: int):
    from stable_baselines3 import SAC
    from stable_baselines3.common.logger import Logger

    from .features import policy_kwargs

    model = SAC(
        "MlpPolicy",
        env,
        learning_rate=sac.learning_rate,
        buffer_size=min(sac.buffer_size, steps),
        batch_size=sac.batch_size,
        tau=sac.tau,
        gamma=sac.gamma,
        ent_coef=sac.ent_coef,
        target_entropy=sac.target_entropy,
        policy_kwargs=policy_kwargs(
            sac.features, list(sac.net_arch), env.unwrapped.params.probing.grid_size
        ),
        seed=seed,
        device="cpu",
        verbose=0,
    )
    # SB3 would make a logger (and a temporary folder) per learn(); this one writes nothing
    # and its current values (the losses the curves read) are part of a checkpoint.
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def train_sac(
    env: gym.Env,
    sac: SACParams,
    seed: int,
    steps: int | None = None,
    progress: Callable[[int], None] = lambda step: None,
    checkpoint_dir: Path | None = None,
):
    """Train SAC on ``env`` with ``seed``; return the model and its curves.

    Parameters
    ----------
    env
        ``SparsePilot-v0`` from :func:`gymnasium.make` (or the raw environment); its
        privileged state is read through ``env.unwrapped``.
    sac
        The SAC parameters. The replay buffer holds ``min(sac.buffer_size, steps)``
        transitions: a buffer larger than the training never fills, so this is the same
        algorithm without allocating the unused part.
    seed
        Seeds the networks, replay sampling, and the environment's episodes through SB3's
        seeding.
    steps
        Environment steps (default ``sac.total_steps``).
    progress
        Called with the step count after every environment step; an exception it raises
        stops training, as a killed worker would, and leaves the last complete checkpoint.
    checkpoint_dir
        Where the training state is saved every ``sac.checkpoint_every`` steps (at the next
        episode's end) and when training completes; a call that finds a checkpoint of the
        same inputs there resumes from the newest one (a completed one returns at once), and
        its model and curves equal those of an uninterrupted run bit for bit (the module's
        docstring). A checkpoint of other inputs, or a damaged one, is ignored with a
        :class:`CheckpointIgnored` warning and training starts from zero.

    Returns
    -------
    model, curves
        The SB3 ``SAC`` model and its :class:`TrainingCurves`.
    """
    steps = steps or sac.total_steps
    wrapped = _ReplayableReset(env)
    if checkpoint_dir is None:
        model, recorder, done = (
            _new_model(wrapped, sac, seed, steps),
            _callback(progress, None, sac.checkpoint_every),
            0,
        )
    else:
        model, recorder, done = _resumable(
            wrapped, sac, seed, steps, progress, Path(checkpoint_dir)
        )
    if done == 0 and sac.warm_start != "none":
        from .warm_start import warm_start

        warm_start(model, wrapped.env, sac, seed)
    if done < steps:
        model.learn(total_timesteps=steps - done, callback=recorder, reset_num_timesteps=done == 0)
    updates = (
        pd.DataFrame(recorder.updates).drop_duplicates("step")
        if recorder.updates
        else pd.DataFrame(columns=_UPDATE_COLUMNS)
    )
    return model, TrainingCurves(pd.DataFrame(recorder.episodes), updates, done)


# --- checkpoints -----------------------------------------------------------------------------
class _Unusable(Exception):
    """Why a checkpoint cannot be resumed from."""


def _resumable(
    wrapped: _ReplayableReset,
    sac: SACParams,
    seed: int,
    steps: int,
    progress: Callable[[int], None],
    directory: Path,
):
    """A model and recorder that checkpoint to ``directory``, resumed from its newest usable
    checkpoint; and the steps already done."""
    key, identity = _checkpoint_key(wrapped, sac, seed, steps)

    def fresh():
        model = _new_model(wrapped, sac, seed, steps)
        return model, _callback(
            progress,
            lambda recorder: _write_checkpoint(directory, key, identity, model, wrapped, recorder),
            sac.checkpoint_every,
        )

    _remove_leftovers(directory)
    model, recorder = fresh()
    found = _latest_checkpoint(directory, key)
    if found is None:
        return model, recorder, 0
    path, state = found
    try:
        return model, recorder, _restore(model, wrapped, recorder, state, steps)
    except Exception as error:  # noqa: BLE001 - any failure to resume means: start over
        wrapped.replay_next_reset(None)
        warnings.warn(
            f"training checkpoint {path} ignored: {error}; training starts from zero",
            CheckpointIgnored,
            stacklevel=3,
        )
        model, recorder = fresh()
        return model, recorder, 0


def _checkpoint_key(
    env: gym.Env, sac: SACParams, seed: int, steps: int
) -> tuple[str, dict[str, Any]]:
    """What a checkpoint must have been made with to be resumed, and its hash."""
    import stable_baselines3
    import torch

    u = env.unwrapped
    params = getattr(u, "params", None)
    provider = getattr(getattr(u, "_radio", None), "provider", None)  # engine and fidelity
    solver = getattr(provider, "solver", None)
    sections = (
        {name: dataclasses.asdict(getattr(params, name)) for name in _ENV_SECTIONS}
        if dataclasses.is_dataclass(params)
        else repr(params)
    )
    identity = {
        "format": _FORMAT,
        "seed": seed,
        "steps": steps,
        # The schedule and the other seeds do not change this training.
        "sac": {
            k: v
            for k, v in dataclasses.asdict(sac).items()
            if k not in ("checkpoint_every", "seeds", "total_steps")
        },
        "env": {
            "class": f"{type(u).__module__}.{type(u).__qualname__}",
            "observation_space": repr(env.observation_space),
            "action_space": repr(env.action_space),
            "params": sections,
            "scene": getattr(getattr(u, "scene", None), "content_hash", None),
            "observation": getattr(u, "observation_kind", None),
            "probing": repr(getattr(u, "strategy", None)),
            "imperfections": repr(getattr(u, "imperfections", None)),
            "radio": [
                type(solver).__name__,
                getattr(solver, "mode", None),
                getattr(provider, "seed", None),
            ],
        },
        "versions": {
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__,
            "numpy": np.__version__,
            "gymnasium": gym.__version__,
        },
    }
    text = json.dumps(identity, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest(), json.loads(text)


def _write_checkpoint(
    directory: Path, key: str, identity: dict[str, Any], model, wrapped: _ReplayableReset, recorder
) -> None:
    import torch
    from stable_baselines3.common.save_util import recursive_getattr

    n = model.num_timesteps
    _, variables = model._get_torch_save_params()
    tensors = {
        "state_dicts": model.get_parameters(),
        "variables": {name: recursive_getattr(model, name).detach().clone() for name in variables},
        "rng": torch.get_rng_state(),
    }
    buffer = model.replay_buffer
    filled = buffer.buffer_size if buffer.full else buffer.pos
    arrays = {
        name: value[:filled]
        for name, value in vars(buffer).items()
        if isinstance(value, np.ndarray) and value.shape[:1] == (buffer.buffer_size,)
    }
    logger = model.logger
    state = {
        "num_timesteps": n,
        "episode_num": model._episode_num,
        "n_updates": model._n_updates,
        "last_obs": model._last_obs,
        "last_episode_starts": model._last_episode_starts,
        "ep_info": list(model.ep_info_buffer or ()),
        "ep_success": list(model.ep_success_buffer or ()),
        "logger": {
            "values": dict(logger.name_to_value),
            "counts": dict(logger.name_to_count),
            "excluded": dict(logger.name_to_excluded),
        },
        "buffer": {"pos": buffer.pos, "full": buffer.full},
        "last_reset": wrapped.last_reset,
        "recorder": recorder.state(),
        "rng": {
            "python": random.getstate(),
            "numpy": np.random.get_state(),
            "action_space": model.action_space.np_random.bit_generator.state,
        },
    }
    final = directory / f"step-{n:09d}"
    with atomic_directory(final) as tmp:
        torch.save(tensors, tmp / "model.pt")
        with open(tmp / "buffer.npz", "wb") as fh:
            # The buffer's arrays are numeric; _read_checkpoint loads them without pickle.
            np.savez(fh, allow_pickle=False, **arrays)
        (tmp / "state.pkl").write_bytes(pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL))
        meta = {
            "format": _FORMAT,
            "key": key,
            "steps_done": n,
            "identity": identity,
            "files": {name: sha256_file(tmp / name) for name in _FILES},
        }
        (tmp / "checkpoint.json").write_text(json.dumps(meta, indent=1) + "\n")
    for other in directory.iterdir():  # the older ones, and any of other inputs
        if other != final and _STEP_DIR.fullmatch(other.name):
            shutil.rmtree(other, ignore_errors=True)


def _remove_leftovers(directory: Path) -> None:
    """Temporary folders of checkpoint writes that were killed half-way."""
    if directory.is_dir():
        for other in directory.iterdir():
            if re.fullmatch(r"\.step-\d+\.(tmp|old)-.+", other.name) and other.is_dir():
                shutil.rmtree(other, ignore_errors=True)


def _latest_checkpoint(directory: Path, key: str) -> tuple[Path, dict[str, Any]] | None:
    """The newest checkpoint of ``key`` that reads whole; each one passed over is named in
    a :class:`CheckpointIgnored` warning."""
    if not directory.is_dir():
        return None
    found = sorted(
        (
            (int(m.group(1)), p)
            for p in directory.iterdir()
            if (m := _STEP_DIR.fullmatch(p.name)) and p.is_dir()
        ),
        reverse=True,
    )
    for _, path in found:
        try:
            return path, _read_checkpoint(path, key)
        except _Unusable as why:
            warnings.warn(
                f"training checkpoint {path} ignored: {why}", CheckpointIgnored, stacklevel=4
            )
    return None


def _read_checkpoint(path: Path, key: str) -> dict[str, Any]:
    import torch

    try:
        meta = json.loads((path / "checkpoint.json").read_text())
        files = meta["files"]
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise _Unusable(f"checkpoint.json cannot be read ({error})") from error
    if meta.get("format") != _FORMAT or meta.get("key") != key:
        raise _Unusable(
            "it was made with other inputs (SAC parameters, steps, seed, "
            "environment or library versions)"
        )
    for name in _FILES:
        if not (path / name).is_file():
            raise _Unusable(f"{name} is missing")
        if sha256_file(path / name) != files.get(name):
            raise _Unusable(f"{name} is damaged (its SHA-256 is not checkpoint.json's)")
    name = "state.pkl"
    try:
        state = pickle.loads((path / name).read_bytes())
        name = "model.pt"
        state["tensors"] = torch.load(path / name, map_location="cpu", weights_only=True)
        name = "buffer.npz"
        with np.load(path / name, allow_pickle=False) as arrays:
            state["buffer"]["arrays"] = {k: arrays[k] for k in arrays.files}
    except Exception as error:  # noqa: BLE001 - whatever a damaged file raises
        raise _Unusable(f"{name} cannot be read ({type(error).__name__}: {error})") from error
    return state


def _restore(model, wrapped: _ReplayableReset, recorder, state: dict[str, Any], steps: int) -> int:
    """Put the checkpoint's training state into a model just made with the same inputs;
    return the steps it had done."""
    import torch
    from stable_baselines3.common.save_util import recursive_getattr

    done = state["num_timesteps"]
    tensors = state["tensors"]
    model.set_parameters(tensors["state_dicts"], exact_match=True)
    with torch.no_grad():
        for name, value in tensors["variables"].items():
            recursive_getattr(model, name).copy_(value)  # in place: the optimizer holds it
    buffer = model.replay_buffer
    for name, value in state["buffer"]["arrays"].items():
        getattr(buffer, name)[: len(value)] = value
    buffer.pos, buffer.full = state["buffer"]["pos"], state["buffer"]["full"]
    model.num_timesteps, model._episode_num = done, state["episode_num"]
    model._n_updates = state["n_updates"]
    model._last_episode_starts = state["last_episode_starts"]
    model.ep_info_buffer = deque(state["ep_info"], maxlen=model._stats_window_size)
    model.ep_success_buffer = deque(state["ep_success"], maxlen=model._stats_window_size)
    logger = model.logger
    logger.name_to_value.update(state["logger"]["values"])
    logger.name_to_count.update(state["logger"]["counts"])
    logger.name_to_excluded.update(state["logger"]["excluded"])
    if done < steps:
        # The episode that starts at the checkpoint, drawn again from the same generator
        # state (through the VecEnv, which uses up the seed SAC() gave it, as the first
        # reset of an uninterrupted run does).
        wrapped.replay_next_reset(state["last_reset"])
        obs = model.env.reset()
        if not np.array_equal(obs, state["last_obs"]):
            raise _Unusable(
                "the environment's reset does not give the checkpoint's "
                "observation (another scene or radio map?)"
            )
    model._last_obs = state["last_obs"]
    recorder.restore(state["recorder"], done)
    rng = state["rng"]
    random.setstate(rng["python"])
    np.random.set_state(rng["numpy"])
    torch.set_rng_state(tensors["rng"])
    model.action_space.np_random.bit_generator.state = rng["action_space"]
    return done
