"""``sparsepilot report``: REPRODUCTION.md from the artifacts and the paper's numbers."""

from __future__ import annotations

from pathlib import Path

import typer
import yaml

from ..errors import ArtifactError, ConfigError
from .common import ARTIFACTS_OPTION, console, guarded, yaml_problem


def _verify_inputs(artifacts: Path) -> None:
    """Check every evaluation and trained model the report reads against its manifest, so
    that a damaged one is an error naming it and the command that remakes it."""
    from ..artifacts import MANIFEST, ArtifactLayout, eval_command, train_command, verify_artifact

    layout = ArtifactLayout(artifacts)
    remake = [(layout.eval(study), eval_command(study)) for study in layout.studies()]
    remake += [(layout.model(method, seed), train_command(method, seed))
               for method in layout.trained_methods() for seed in layout.model_seeds(method)]
    for directory, command in remake:
        if not (directory / MANIFEST).is_file():
            continue  # no artifact: the report skips it
        try:
            verify_artifact(directory)
        except ArtifactError as exc:
            raise ArtifactError(f"{str(exc).rstrip('.')}: {command}.") from None


def report(out: Path = typer.Option(Path("REPRODUCTION.md"), "--out", dir_okay=False,
                                    help="The report to write."),
           figures: Path = typer.Option(Path("paper_figures"), "--figures", file_okay=False,
                                        help="Where 'sparsepilot figures' wrote the figures."),
           paper: Path = typer.Option(Path("pipeline/paper.yaml"), "--paper", dir_okay=False,
                                      help="The paper's reported numbers."),
           notes: Path | None = typer.Option(Path("pipeline/differences.md"), "--notes",
                                             dir_okay=False,
                                             help="Prose on what differs from the paper."),
           previous: Path | None = typer.Option(
               Path("pipeline/previous/REPRODUCTION.md"), "--previous", dir_okay=False,
               help="An earlier report whose headline numbers are shown beside today's "
                    "(skipped where the file is absent)."),
           artifacts: Path = ARTIFACTS_OPTION) -> None:
    """Write the reproduction report: the paper's numbers beside ours, the shape checks,
    the figures and the run times."""
    def body() -> None:
        from ..artifacts import atomic_write_bytes
        from ..report import previous_values, reproduction_report

        if not paper.is_file():
            raise ConfigError(f"--paper {str(paper)!r} does not exist; it holds the paper's "
                              f"numbers (pipeline/paper.yaml in the repository).")
        try:
            numbers = yaml.safe_load(paper.read_text(encoding="utf-8"))
        except (yaml.YAMLError, UnicodeDecodeError) as exc:
            raise ConfigError(f"--paper {str(paper)!r} is not valid YAML ({yaml_problem(exc)});"
                              f" pass the repository's pipeline/paper.yaml.") from None
        if not isinstance(numbers, dict):
            raise ConfigError(f"--paper {str(paper)!r} must hold a mapping of the paper's "
                              f"numbers, got {type(numbers).__name__}; pass the repository's "
                              f"pipeline/paper.yaml.")
        if not out.parent.is_dir():
            raise ConfigError(f"--out {str(out)!r}: the folder {str(out.parent)!r} does not "
                              f"exist; create it or write the report elsewhere.")
        text = notes.read_text(encoding="utf-8") if notes and notes.is_file() else ""
        _verify_inputs(artifacts)
        earlier = (previous_values(previous.read_text(encoding="utf-8"))
                   if previous and previous.is_file() else None)
        markdown = reproduction_report(artifacts, figures, numbers, out.resolve().parent, text,
                                       earlier)
        atomic_write_bytes(out, markdown.encode("utf-8"))
        console.print(f"wrote {out}")
    guarded(body)
