"""Every study by name, and the one function that runs one.

A study's module is imported only when the study runs, so that what a stage runs (and so
its DVC code dependencies, ``tests/test_dvc_deps.py``) is its own study's code, not every
study's.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from ..artifacts import ArtifactLayout
from ..config import Params
from ..errors import ConfigError
from ..evaluation.studies import STUDY_NAMES
from ..executor import Executor
from .result import StudyRequest, StudyResult

__all__ = ["StudyEntry", "STUDIES", "run_study"]


@dataclass(frozen=True)
class StudyEntry:
    """A study of the registry.

    Attributes
    ----------
    name
        What ``--study`` names it; its artifact is ``eval/<name>/``.
    module
        The module whose ``run(params, layout, executor, request)`` runs it.
    reads
        The :class:`~sparsepilot.studies.result.StudyRequest` choices it reads.
    """

    name: str
    module: str
    reads: frozenset[str]


_EVALUATION = frozenset({"cities", "methods", "episodes", "seed", "logs"})

#: Every study, by name: the evaluation studies, then the others.
STUDIES: dict[str, StudyEntry] = {
    e.name: e
    for e in (
        *(StudyEntry(name, "sparsepilot.studies.evaluation", _EVALUATION) for name in STUDY_NAMES),
        StudyEntry(
            "theory", "sparsepilot.studies.theory", frozenset({"cities", "episodes", "seed"})
        ),
        StudyEntry(
            "perfect-information",
            "sparsepilot.studies.perfect_information",
            frozenset({"cities", "episodes", "seed"}),
        ),
        StudyEntry(
            "belief-value",
            "sparsepilot.studies.belief_value",
            frozenset({"belief_config", "episodes", "seed"}),
        ),
        StudyEntry("belief-value-summary", "sparsepilot.studies.belief_summary", frozenset()),
        StudyEntry(
            "experiment",
            "sparsepilot.studies.experiments",
            frozenset({"experiment", "episodes", "seed"}),
        ),
        StudyEntry("experiments-summary", "sparsepilot.studies.experiments_summary", frozenset()),
        StudyEntry("twin-parity", "sparsepilot.studies.twin_parity", frozenset({"cities"})),
    )
}


def run_study(
    params: Params, layout: ArtifactLayout, executor: Executor, request: StudyRequest
) -> StudyResult:
    """Run the study ``request`` names and write its artifact.

    Raises
    ------
    ConfigError
        If no study has that name, or the request makes a choice the study does not read.
    """
    entry = STUDIES.get(request.study)
    if entry is None:
        raise ConfigError(
            f"no study is named {request.study!r}; the studies: {', '.join(STUDIES)}."
        )
    unread = sorted(request.given() - entry.reads)
    if unread:
        reads = ", ".join(sorted(entry.reads)) or "none"
        raise ConfigError(
            f"the {entry.name} study takes no {', '.join(unread)} (its choices: "
            f"{reads}); leave {'them' if len(unread) > 1 else 'it'} out."
        )
    return importlib.import_module(entry.module).run(params, layout, executor, request)
