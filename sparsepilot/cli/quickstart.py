"""``sparsepilot quickstart``: the whole pipeline on the quick profile, in minutes."""

from __future__ import annotations

from pathlib import Path

import typer

from .common import console, guarded


def quickstart(out: Path = typer.Option(Path("quickstart"), "--out", file_okay=False,
                                        help="Project folder of the quick run; an existing "
                                             "one is resumed."),
               scene_dir: Path | None = typer.Option(
                   None, "--scene-dir", file_okay=False,
                   help="Folder of Sionna scenes to build from [default: the scene source "
                        "of pipeline/run.yaml]."),
               repo: Path = typer.Option(Path("."), "--repo", file_okay=False,
                                         help="The clone of the repository to copy.")) -> None:
    """Run the pipeline end to end on the quick profile (two cities, short training) in a
    project folder of its own, leaving the repository's full-run dvc.lock untouched; print
    where the report and figures are."""
    def body() -> None:
        from ..quickstart import quickstart_project, run_quickstart

        project = quickstart_project(repo, out, scene_dir)
        console.print(f"quick profile in {project.root}: dvc repro", soft_wrap=True)
        status = run_quickstart(project)
        if status != 0:
            console.print(f"dvc repro failed (exit {status}); rerun the same command to "
                          f"resume.", soft_wrap=True)
            raise typer.Exit(code=status)
        console.print(f"report: {project.report}\nfigures: {project.figures}\n"
                      f"artifacts: {project.artifacts}", soft_wrap=True)
    guarded(body)
