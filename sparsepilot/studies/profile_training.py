"""A configuration's trainings (:mod:`.profiles`): a model that the configuration's root, or
the main root's ``models/``, already holds on the same inputs is kept or linked, not trained
again; the others are trained on the executor, each with its manifest."""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..agents.sac import method_params
from ..agents.train import MODEL_SECTIONS, train_runs
from ..artifacts import MANIFEST, ArtifactLayout
from ..config import Params
from ..executor import Executor

__all__ = ["train_missing"]


#: Parameters added after models were trained, each with the value that behaves as the
#: models trained before it did: a manifest without the key was trained at that value.
ADDED_PARAMS = {
    ("sac", "action"): "displacement",
    ("sac", "warm_start"): "none",
    ("sac", "warm_start_episodes"): 200,
    ("sac", "warm_start_steps"): 2000,
    ("sac", "residual_reach_m"): [250.0, 250.0, 80.0],
    ("sac", "features"): "flat",
}


def _same_inputs(manifest_path: Path, params: Params, city: str, steps: int) -> bool:
    """Whether the model of ``manifest_path`` was trained on these parameters, in ``city``,
    for ``steps`` steps (its seed and checkpoint interval aside; a key of
    :data:`ADDED_PARAMS` it lacks counts at its value there)."""
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    # As the manifest holds them: JSON (tuples read back as lists).
    wanted = json.loads(
        json.dumps({k: dataclasses.asdict(getattr(params, k)) for k in MODEL_SECTIONS})
    )
    for (section_name, key), value in ADDED_PARAMS.items():
        manifest.get("params", {}).get(section_name, {}).setdefault(key, value)
    # A manifest from before the section was recorded counts as trained on the wanted one:
    # the models trained then either did not read it (no warm start, no residual action)
    # or read params.yaml's, which no profile changes.
    if "params" in manifest:
        manifest["params"].setdefault("perfect_information", wanted["perfect_information"])
    for section in (manifest.get("params", {}), wanted):
        section.get("sac", {}).pop("seeds", None)  # one model is one seed
        section.get("sac", {}).pop("checkpoint_every", None)  # changes no result
    return (
        manifest.get("params") == wanted
        and manifest.get("inputs", {}).get("city") == city
        and manifest.get("summary", {}).get("steps") == steps
    )


def train_missing(
    params: Params,
    main: ArtifactLayout,
    layout: ArtifactLayout,
    methods: Sequence[str],
    executor: Executor,
) -> list[dict[str, Any]]:
    """Train into ``layout`` what it lacks of ``methods`` for every seed of ``sac.seeds``,
    in ``sac.train_city`` for ``sac.total_steps``: a model already there on the same
    inputs is kept, one in ``main``'s ``models/`` linked, the rest trained on the executor.

    Returns
    -------
    list of dict
        Per method and seed: ``method``, ``seed`` and ``model`` (how it came to be there).
    """
    city, steps = params.sac.train_city, params.sac.total_steps
    rows: list[dict[str, Any]] = []
    todo: list[tuple[str, int]] = []
    for method in methods:
        wanted = method_params(params, method)
        for seed in params.sac.seeds:
            here, there = layout.model(method, seed), main.model(method, seed)
            if _same_inputs(here / MANIFEST, wanted, city, steps):
                rows.append({"method": method, "seed": seed, "model": "already trained"})
            elif here != there and _same_inputs(there / MANIFEST, wanted, city, steps):
                here.parent.mkdir(parents=True, exist_ok=True)
                if here.is_symlink():
                    here.unlink()
                os.symlink(os.path.relpath(there, here.parent), here)
                rows.append({"method": method, "seed": seed, "model": f"linked to {there}"})
            else:
                todo.append((method, seed))
    if todo:
        # One map over every method's missing seeds: no worker idles between methods.
        manifests = train_runs(todo, city, params, layout.root, steps, executor)
        rows += [
            {
                "method": method,
                "seed": seed,
                "model": f"trained in {m['summary']['seconds'] / 60:.1f} min",
            }
            for (method, seed), m in zip(todo, manifests)
        ]
    return rows
