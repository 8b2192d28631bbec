"""What a caller asks of a study, and what the study gives back."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from ..config import Params

__all__ = ["StudyRequest", "StudyResult", "Table", "params_read"]

#: A table to show: its caption and its rows (cells already as text or numbers).
Table = tuple[str, pd.DataFrame]


def _no_progress(done: int, total: int) -> None:
    """The default progress callback: nothing to report to."""


@dataclass(frozen=True)
class StudyRequest:
    """One run of a study: its name and what the caller chose beyond the parameters.

    Every choice left at its default takes the parameters' value; a study refuses a choice
    it does not read (:attr:`~sparsepilot.studies.registry.StudyEntry.reads`).

    Attributes
    ----------
    study
        The study's name (:data:`~sparsepilot.studies.registry.STUDIES`).
    cities
        The cities to run (default: the study's own, or ``eval.cities``).
    methods
        The methods to run (default: the study's).
    episodes, seed
        Episodes per run and the first episode's seed (default ``eval.episodes``,
        ``eval.seed``); episode ``e`` has seed ``seed + e`` for every method.
    logs
        Whether an evaluation writes its MCAP episode logs.
    belief_config
        The belief-value configuration (:func:`~.belief_configs.configurations`).
    experiment
        The experiment (:func:`~.experiments.experiments`).
    progress
        Called with (units done, units in all) as tasks finish.
    """

    study: str
    cities: tuple[str, ...] | None = None
    methods: tuple[str, ...] | None = None
    episodes: int | None = None
    seed: int | None = None
    logs: bool = True
    belief_config: str | None = None
    experiment: str | None = None
    progress: Callable[[int, int], None] = field(default=_no_progress, compare=False)

    def given(self) -> set[str]:
        """The choices set away from their defaults (the study's name and the progress
        callback aside)."""
        return {
            f.name
            for f in dataclasses.fields(self)
            if f.name not in ("study", "progress") and getattr(self, f.name) != f.default
        }


@dataclass(frozen=True)
class StudyResult:
    """A study's artifact and what to tell the user about it.

    Attributes
    ----------
    study
        The study's name.
    directory
        Its output folder.
    tables
        The tables to show, in order.
    warnings
        One sentence each: what the caller should tell the user.
    """

    study: str
    directory: Path
    tables: tuple[Table, ...]
    warnings: tuple[str, ...] = ()


def params_read(params: Params, sections: Iterable[str]) -> dict[str, dict[str, Any]]:
    """The sections a study reads, as its manifest records them."""
    return {name: dataclasses.asdict(getattr(params, name)) for name in sections}
