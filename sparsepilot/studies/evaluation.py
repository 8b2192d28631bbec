"""The evaluation studies (:mod:`sparsepilot.evaluation.studies`: cross-city, probing,
fairness, motivation, horizon, budget, robustness, fidelity) as registry studies."""

from __future__ import annotations

from ..artifacts import ArtifactLayout
from ..config import Params
from ..evaluation.stage import evaluate_study
from ..evaluation.studies import studies_from_params
from ..executor import Executor
from .result import StudyRequest, StudyResult

__all__ = ["run"]


def run(
    params: Params, layout: ArtifactLayout, executor: Executor, request: StudyRequest
) -> StudyResult:
    """Run (or, for a derived study, read) the evaluation study ``request.study`` with the
    points of ``params.studies``; its episodes, tables and manifest go to
    ``eval/<study>/``, its logs to ``logs/<study>/``
    (:func:`~sparsepilot.evaluation.stage.evaluate_study`)."""
    study = studies_from_params(params)[request.study]
    result = evaluate_study(
        study,
        params,
        layout.root,
        cities=list(request.cities) if request.cities else None,
        methods=list(request.methods) if request.methods else None,
        episodes=request.episodes,
        seed=request.seed,
        executor=executor,
        logs=request.logs,
        progress=request.progress,
    )
    return StudyResult(result.study, result.directory, result.tables.shown, result.warnings)
