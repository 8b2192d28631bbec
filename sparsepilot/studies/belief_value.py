"""The belief-value study of one configuration: SparsePilot against its twin trained and
evaluated with its belief held at the prior.

SparsePilot, ``sparsepilot-noinfo``, the evaluation-only "no reports" variant of
SparsePilot and Static run on the same paired episodes of the training city, with the
configuration's own models (:mod:`.belief_training`). The study's episodes, tables and
manifest go to ``eval/belief-value/<config>/`` of the main root.
"""

from __future__ import annotations

import shutil
import time

import pandas as pd

from ..artifacts import MANIFEST, ArtifactLayout, atomic_directory, read_manifest, write_manifest
from ..config import Params
from ..errors import ConfigError
from ..evaluation.stage import evaluate_study
from ..evaluation.studies import Study
from ..executor import Executor
from .belief_configs import (
    configuration_layout,
    configuration_params,
    configurations,
    require_models,
)
from .belief_contrasts import METHODS, contrasts
from .result import StudyRequest, StudyResult, params_read

__all__ = ["run", "SECTIONS"]

#: The sections the study reads, recorded in its manifest.
SECTIONS = (
    "episode",
    "probing",
    "belief",
    "reward",
    "radio",
    "coverage",
    "sac",
    "eval",
    "belief_value",
)


def run(
    params: Params, layout: ArtifactLayout, executor: Executor, request: StudyRequest
) -> StudyResult:
    """Evaluate the configuration ``request.belief_config`` (``request.episodes`` paired
    episodes from ``request.seed``, default ``eval.*``).

    Raises
    ------
    ConfigError
        If the request names no configuration.
    ArtifactError
        If the configuration lacks a model (naming the command that trains it).
    """
    config = request.belief_config
    if config is None:
        raise ConfigError(
            f"the belief-value study evaluates one configuration; name one of "
            f"{', '.join(configurations())}."
        )
    params = configuration_params(params, config)
    require_models(layout, config, params)
    own = configuration_layout(layout, config)
    city = params.sac.train_city
    study = Study(
        "belief-value",
        f"Belief value ({config})",
        METHODS,
        (city,),
        metrics=("coverage", "mean_rss_dbm", "measurements", "distinct_cells"),
    )
    start = time.perf_counter()
    result = evaluate_study(
        study,
        params,
        own.root,
        episodes=request.episodes,
        seed=request.seed,
        executor=executor,
        progress=request.progress,
    )
    found = contrasts(result.episodes)
    out = layout.eval("belief-value") / config
    with atomic_directory(out) as tmp:
        shutil.copytree(
            result.directory, tmp, dirs_exist_ok=True, ignore=shutil.ignore_patterns(MANIFEST)
        )
        write_manifest(
            tmp,
            stage="belief-value",
            inputs={"config": config, **read_manifest(result.directory)["inputs"]},
            params=params_read(params, SECTIONS),
            summary={
                "config": config,
                "episodes": len(result.episodes),
                "cities": [city],
                "methods": list(METHODS),
                "train_seeds": list(params.sac.seeds),
                "executor": executor.describe(),
                "seconds": round(time.perf_counter() - start, 1),
            },
        )
    table = pd.DataFrame(
        {
            "contrast": [c.label for c in found],
            "coverage [pp], mean [95 % CI]": [str(c.interval) for c in found],
            "seeds x episodes": [f"{c.interval.seeds} x {c.interval.episodes}" for c in found],
            "verdict": [c.verdict for c in found],
        }
    )
    shown = (
        *result.tables.shown,
        (
            f"Belief value ({config}): SparsePilot against its no-information twins, paired "
            f"by training seed and episode",
            table,
        ),
    )
    return StudyResult("belief-value", out, shown, result.warnings)
