"""``sparsepilot eval``: one study of the registry (:mod:`sparsepilot.studies.registry`)."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from ..errors import ConfigError
from ..studies.registry import STUDIES, run_study
from ..studies.result import StudyRequest
from .common import (
    ARTIFACTS_OPTION,
    JOBS_OPTION,
    PARAMS_OPTION,
    PROFILE_OPTION,
    RAY_ADDRESS_OPTION,
    RAY_OPTION,
    SET_OPTION,
    THREADS_OPTION,
    at_least,
    console,
    err_console,
    executor_from_options,
    guarded,
    params_from_options,
    set_torch_threads,
)


def _rich_table(frame, title: str) -> Table:
    # Units in brackets ("[dBm]") would read as rich markup.
    table = Table(title=escape(title), title_justify="left")
    for column in frame.columns:
        table.add_column(escape(str(column)))
    for row in frame.itertuples(index=False):
        table.add_row(*(escape(str(v)) for v in row))
    return table


def evaluate(study: str = typer.Option("cross-city", "--study",
                                       help=f"One of {', '.join(STUDIES)} (belief-value "
                                            f"with --belief-config)."),
             belief_config: str | None = typer.Option(
                 None, "--belief-config", help="The belief-value study's configuration: "
                 "default (none over the parameters) or <name> of "
                 "pipeline/profiles/belief-value-<name>.yaml."),
             all_cities: bool = typer.Option(False, "--all-cities",
                                             help="Every city of the registry."),
             city: list[str] = typer.Option([], "--city", help="A city (repeatable) "
                                            "(default: the study's cities)."),
             methods: str | None = typer.Option(None, "--methods", help="Comma-separated "
                                                "methods (default: the study's)."),
             episodes: int | None = typer.Option(None, "--episodes", callback=at_least(1),
                                                 help="(default: eval.episodes)"),
             seed: int | None = typer.Option(None, "--seed", help="(default: eval.seed)"),
             jobs: int | None = JOBS_OPTION, ray: bool = RAY_OPTION,
             ray_address: str | None = RAY_ADDRESS_OPTION,
             logs: bool = typer.Option(True, "--logs/--no-logs",
                                       help="Write MCAP episode logs to artifacts/logs/."),
             params: Path | None = PARAMS_OPTION, profile: str | None = PROFILE_OPTION,
             set_: list[str] = SET_OPTION,
             threads: int = THREADS_OPTION, artifacts: Path = ARTIFACTS_OPTION) -> None:
    """Run a study: its tables to artifacts/eval/<study>/ (an evaluation's logs to
    artifacts/logs/<study>/)."""
    def body() -> None:
        from ..artifacts import ArtifactLayout
        from ..cities import load_registry
        from ..methods import METHODS
        from ..studies.belief_configs import check_configuration

        names = [m.strip() for m in methods.split(",")] if methods else None
        unknown = [n for n in names or () if n not in METHODS]
        if unknown:
            raise ConfigError(f"--methods {','.join(unknown)}: no such method; methods: "
                              f"{', '.join(METHODS)}.")
        if study not in STUDIES:
            raise ConfigError(f"--study {study!r} is not one of {', '.join(STUDIES)}.")
        if belief_config is not None:
            check_configuration(belief_config)
        if all_cities and city:
            raise ConfigError("give either --all-cities or --city, not both.")
        # A --city may be any place with a scene artifact (also one built with --name).
        p = params_from_options(params, set_, profile)
        set_torch_threads(threads)
        executor = executor_from_options(p, jobs, ray, ray_address)
        cities = tuple(load_registry()) if all_cities else (tuple(city) or None)
        with Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                      TextColumn("{task.completed}/{task.total} episodes"), TimeElapsedColumn(),
                      TimeRemainingColumn(), console=console) as bar:
            task = bar.add_task(f"eval {study}", total=None)
            request = StudyRequest(
                study, cities=cities, methods=tuple(names) if names else None,
                episodes=episodes, seed=seed, logs=logs, belief_config=belief_config,
                progress=lambda done, total: bar.update(task, completed=done, total=total))
            result = run_study(p, ArtifactLayout(artifacts), executor, request)
        for caption, frame in result.tables:
            console.print(_rich_table(frame, caption))
        console.print(f"tables: {result.directory}", soft_wrap=True)
        for warning in result.warnings:  # last, where they are read
            err_console.print(f"[yellow]warning:[/] {escape(warning)}", soft_wrap=True)
    guarded(body)
