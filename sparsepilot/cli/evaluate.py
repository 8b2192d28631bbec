"""``sparsepilot eval``: one study of the registry (:mod:`sparsepilot.studies.registry`)."""

from __future__ import annotations

from enum import StrEnum
from typing import Annotated

import pandas as pd
import typer
from rich.markup import escape
from rich.table import Table

from ..errors import ConfigError
from ..methods import METHODS
from ..studies.registry import STUDIES, run_study
from ..studies.result import StudyRequest
from .common import (
    ARTIFACTS,
    ArtifactsOption,
    JobsOption,
    ParamsOption,
    ProfileOption,
    RayAddressOption,
    RayOption,
    SetOption,
    ThreadsOption,
    at_least,
    choice_option,
    console,
    guarded,
    make_context,
    print_warning,
    progress_bar,
)

# The choices, from the registries (members known at run time only, hence mypy's ignore).
Study = StrEnum("Study", [(n, n) for n in STUDIES])  # type: ignore[misc]
Method = StrEnum("Method", [(n, n) for n in METHODS])  # type: ignore[misc]


def _rich_table(frame: pd.DataFrame, title: str) -> Table:
    # Units in brackets ("[dBm]") would read as rich markup.
    table = Table(title=escape(title), title_justify="left")
    for column in frame.columns:
        table.add_column(escape(str(column)))
    for row in frame.itertuples(index=False):
        table.add_row(*(escape(str(v)) for v in row))
    return table


def evaluate(
    study: Annotated[
        Study,
        choice_option(
            "--study",
            enum=Study,
            help="The study to run (belief-value: of a --belief-config; experiment: of an "
            "--experiment).",
        ),
    ] = Study["cross-city"],
    belief_config: Annotated[
        str | None,
        typer.Option(
            "--belief-config",
            help="The belief-value study's configuration: default "
            "(none over the parameters) or <name> of "
            "pipeline/profiles/belief-value-<name>.yaml.",
        ),
    ] = None,
    experiment: Annotated[
        str | None,
        typer.Option(
            "--experiment",
            help="The experiment study's experiment: default (none over the "
            "parameters) or <name> of pipeline/profiles/experiment-<name>.yaml.",
        ),
    ] = None,
    all_cities: Annotated[
        bool, typer.Option("--all-cities", help="Every city of the registry.")
    ] = False,
    city: Annotated[
        list[str] | None,
        typer.Option(
            "--city",
            help="A city, or any place with a scene (repeatable).",
            show_default="the study's cities",
        ),
    ] = None,
    method: Annotated[
        list[Method] | None,
        choice_option(
            "--method",
            enum=Method,
            help="A method (repeatable).",
            show_default="the study's methods",
        ),
    ] = None,
    episodes: Annotated[
        int | None,
        typer.Option(
            "--episodes",
            callback=at_least(1),
            help="Episodes per city.",
            show_default="eval.episodes",
        ),
    ] = None,
    first_episode_seed: Annotated[
        int | None,
        typer.Option(
            "--first-episode-seed",
            help="The first episode's seed: episode e has seed first + e, for every method.",
            show_default="eval.seed",
        ),
    ] = None,
    logs: Annotated[
        bool,
        typer.Option(
            "--logs/--no-logs", help="Write MCAP episode logs to artifacts/logs/<study>/."
        ),
    ] = True,
    params: ParamsOption = None,
    profile: ProfileOption = None,
    set_: SetOption = None,
    jobs: JobsOption = None,
    ray: RayOption = False,
    ray_address: RayAddressOption = None,
    threads: ThreadsOption = 1,
    artifacts: ArtifactsOption = ARTIFACTS,
) -> None:
    """Run a study: its tables to artifacts/eval/<study>/ (an evaluation's logs to
    artifacts/logs/<study>/)."""

    def body() -> None:
        from ..cities import load_registry
        from ..studies.belief_configs import check_configuration
        from ..studies.experiment_configs import EXPERIMENTS

        if belief_config is not None:
            check_configuration(belief_config)
        if experiment is not None:
            EXPERIMENTS.check(experiment)
        if all_cities and city:
            raise ConfigError("give either --all-cities or --city, not both.")
        ctx = make_context(
            params,
            profile,
            set_,
            artifacts,
            jobs=jobs,
            ray=ray,
            ray_address=ray_address,
            threads=threads,
        )
        cities = tuple(load_registry()) if all_cities else (tuple(city) if city else None)
        with progress_bar() as bar:
            task = bar.add_task(f"eval {study.value}", total=None, unit="episodes")
            request = StudyRequest(
                study.value,
                cities=cities,
                methods=tuple(m.value for m in method) if method else None,
                episodes=episodes,
                seed=first_episode_seed,
                logs=logs,
                belief_config=belief_config,
                experiment=experiment,
                progress=lambda done, total: bar.update(task, completed=done, total=total),
            )
            result = run_study(ctx.params, ctx.layout, ctx.executor, request)
        for caption, frame in result.tables:
            console.print(_rich_table(frame, caption))
        console.print(f"tables: {result.directory}", soft_wrap=True)
        for warning in result.warnings:  # last, where they are read
            print_warning(warning)

    guarded(body)
