"""``sparsepilot quickstart``: the whole pipeline on the quick profile, in minutes."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import console, guarded, print_error


def quickstart(
    out: Annotated[
        Path,
        typer.Option(
            "--out",
            file_okay=False,
            help="The project folder of the quick run; an existing one is resumed.",
        ),
    ] = Path("quickstart"),
    scene_dir: Annotated[
        Path | None,
        typer.Option(
            "--scene-dir",
            file_okay=False,
            help="A folder of Sionna scenes to build from.",
            show_default="the scene source of pipeline/run.yaml",
        ),
    ] = None,
    repo: Annotated[
        Path, typer.Option("--repo", file_okay=False, help="The clone of the repository to copy.")
    ] = Path("."),
) -> None:
    """Run the pipeline end to end on the quick profile (two cities, short training) in a
    project folder of its own, leaving the repository's full-run dvc.lock untouched; print
    where the report and figures are."""

    def body() -> None:
        from ..quickstart import quickstart_project, run_quickstart

        project = quickstart_project(repo, out, scene_dir)
        console.print(f"quick profile in {project.root}: dvc repro", soft_wrap=True, markup=False)
        status = run_quickstart(project)
        if status != 0:
            print_error(f"dvc repro failed (exit {status}); rerun the same command to resume.")
            raise typer.Exit(code=status)
        console.print(
            f"report: {project.report}\nfigures: {project.figures}\nartifacts: {project.artifacts}",
            soft_wrap=True,
            markup=False,
        )

    guarded(body)
