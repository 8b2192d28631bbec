"""``sparsepilot eval``: every method on the cities, or one study of SPEC section 7."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from ..errors import ConfigError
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
                                       help="cross-city, probing, fairness, motivation, "
                                            "horizon, budget, robustness or fidelity."),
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
    """Evaluate methods over fixed seeds; tables to artifacts/eval/<study>/, logs to
    artifacts/logs/<study>/."""
    def body() -> None:
        from ..cities import load_registry
        from ..evaluation.stage import evaluate_study
        from ..evaluation.studies import STUDY_NAMES, studies_from_params
        from ..methods import METHODS

        names = [m.strip() for m in methods.split(",")] if methods else None
        unknown = [n for n in names or () if n not in METHODS]
        if unknown:
            raise ConfigError(f"--methods {','.join(unknown)}: no such method; methods: "
                              f"{', '.join(METHODS)}.")
        if study not in STUDY_NAMES:
            raise ConfigError(f"--study {study!r} is not one of {', '.join(STUDY_NAMES)}.")
        if all_cities and city:
            raise ConfigError("give either --all-cities or --city, not both.")
        # A --city may be any place with a scene artifact (also one built with --name).
        p = params_from_options(params, set_, profile)
        set_torch_threads(threads)
        executor = executor_from_options(p, jobs, ray, ray_address)
        chosen = studies_from_params(p)[study]
        cities = list(load_registry()) if all_cities else (city or None)
        with Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                      TextColumn("{task.completed}/{task.total} episodes"), TimeElapsedColumn(),
                      TimeRemainingColumn(), console=console) as bar:
            task = bar.add_task(f"eval {study}", total=None)
            result = evaluate_study(
                chosen, p, artifacts, cities=cities,
                methods=names,
                episodes=episodes, seed=seed, executor=executor, logs=logs,
                progress=lambda done, total: bar.update(task, completed=done, total=total))
        for caption, frame in result.tables.shown:
            console.print(_rich_table(frame, caption))
        console.print(f"tables: {result.directory}", soft_wrap=True)
        for warning in result.warnings:  # last, where they are read
            err_console.print(f"[yellow]warning:[/] {escape(warning)}", soft_wrap=True)
    guarded(body)
