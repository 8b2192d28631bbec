"""The belief-value study's trainings: one configuration's SparsePilot and its twin trained
without reports (``sparsepilot train --belief-config NAME``).

A model already trained on the same inputs, in the configuration's root or in the main
one's ``models/``, is kept or linked rather than trained again; the others are trained on
the executor, each with its manifest (its training's seconds among them). The evaluation
is a study of its own (:mod:`.belief_value`), so that a change to it retrains nothing.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import pandas as pd

from ..agents.train import MODEL_SECTIONS, train_models
from ..artifacts import MANIFEST, ArtifactLayout
from ..config import Params
from ..executor import Executor
from .belief_configs import TRAINED, configuration_layout, configuration_params
from .result import StudyResult

__all__ = ["train_configuration"]


def _same_inputs(manifest_path: Path, params: Params, city: str, steps: int) -> bool:
    """Whether the model of ``manifest_path`` was trained on these parameters, in ``city``,
    for ``steps`` steps (its seed and checkpoint interval aside)."""
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    # As the manifest holds them: JSON (tuples read back as lists).
    wanted = json.loads(
        json.dumps({k: dataclasses.asdict(getattr(params, k)) for k in MODEL_SECTIONS})
    )
    for section in (manifest.get("params", {}), wanted):
        section.get("sac", {}).pop("seeds", None)  # one model is one seed
        section.get("sac", {}).pop("checkpoint_every", None)  # changes no result
    return (
        manifest.get("params") == wanted
        and manifest.get("inputs", {}).get("city") == city
        and manifest.get("summary", {}).get("steps") == steps
    )


def train_configuration(
    params: Params, main: ArtifactLayout, executor: Executor, config: str
) -> StudyResult:
    """Train what the configuration ``config`` lacks of :data:`~.belief_configs.TRAINED`,
    in ``sac.train_city`` for ``sac.total_steps``, into its
    ``experiments/belief-value-<config>/models/``.

    Parameters
    ----------
    params
        The parameters the configuration's profile is laid over
        (:func:`~.belief_configs.configuration_params`).
    main
        The main artifact root (its scenes, BS maps, and models to reuse).

    Returns
    -------
    StudyResult
        The models folder and one table: per method and seed, whether it was trained
        (and in how many minutes), linked from the main root, or already there.
    """
    params = configuration_params(params, config)
    layout = configuration_layout(main, config)
    city, steps = params.sac.train_city, params.sac.total_steps
    rows = []
    for method in TRAINED:
        todo = []
        for seed in params.sac.seeds:
            here, there = layout.model(method, seed), main.model(method, seed)
            if _same_inputs(here / MANIFEST, params, city, steps):
                rows.append({"method": method, "seed": seed, "model": "already trained"})
            elif _same_inputs(there / MANIFEST, params, city, steps):
                here.parent.mkdir(parents=True, exist_ok=True)
                if here.is_symlink():
                    here.unlink()
                os.symlink(os.path.relpath(there, here.parent), here)
                rows.append({"method": method, "seed": seed, "model": f"linked to {there}"})
            else:
                todo.append(seed)
        if todo:
            manifests = train_models(method, city, params, layout.root, todo, steps, executor)
            rows += [
                {
                    "method": method,
                    "seed": seed,
                    "model": f"trained in {m['summary']['seconds'] / 60:.1f} min",
                }
                for seed, m in zip(todo, manifests)
            ]
    table = pd.DataFrame(rows, columns=["method", "seed", "model"])
    caption = f"Belief value ({config}): the models, {steps} steps in {city} ({executor.kind})"
    return StudyResult(f"belief-value-{config}", layout.root / "models", ((caption, table),))
