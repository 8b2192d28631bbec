"""``sparsepilot report``: REPRODUCTION.md from the artifacts and the paper's numbers."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
import yaml

from ..errors import ConfigError
from .common import ARTIFACTS, ArtifactsOption, console, guarded, yaml_problem


def _paper_numbers(paper: Path) -> dict[str, Any]:
    """The paper's numbers of ``--paper``: a mapping read from YAML."""
    if not paper.is_file():
        raise ConfigError(
            f"--paper {str(paper)!r} does not exist; it holds the paper's "
            f"numbers (pipeline/paper.yaml in the repository)."
        )
    try:
        numbers = yaml.safe_load(paper.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise ConfigError(
            f"--paper {str(paper)!r} is not valid YAML ({yaml_problem(exc)}); "
            f"pass the repository's pipeline/paper.yaml."
        ) from None
    if not isinstance(numbers, dict):
        raise ConfigError(
            f"--paper {str(paper)!r} must hold a mapping of the paper's "
            f"numbers, got {type(numbers).__name__}; pass the repository's "
            f"pipeline/paper.yaml."
        )
    return numbers


def report(
    out: Annotated[Path, typer.Option("--out", dir_okay=False, help="The report to write.")] = Path(
        "REPRODUCTION.md"
    ),
    figures: Annotated[
        Path,
        typer.Option(
            "--figures", file_okay=False, help="Where 'sparsepilot figures' wrote the figures."
        ),
    ] = Path("paper_figures"),
    paper: Annotated[
        Path, typer.Option("--paper", dir_okay=False, help="The paper's reported numbers.")
    ] = Path("pipeline/paper.yaml"),
    previous: Annotated[
        Path | None,
        typer.Option(
            "--previous",
            dir_okay=False,
            help="An earlier report whose headline numbers "
            "are shown beside today's (skipped where the file is absent).",
        ),
    ] = Path("pipeline/previous/REPRODUCTION.md"),
    artifacts: ArtifactsOption = ARTIFACTS,
) -> None:
    """Write the reproduction report: a one-screen summary, the paper's claims judged, its
    numbers beside ours at the same setting, the details, the figures and the run times."""

    def body() -> None:
        from ..report import write_report

        numbers = _paper_numbers(paper)
        if not out.parent.is_dir():
            raise ConfigError(
                f"--out {str(out)!r}: the folder {str(out.parent)!r} does not "
                f"exist; create it or write the report elsewhere."
            )
        earlier = previous.read_text(encoding="utf-8") if previous and previous.is_file() else None
        write_report(out, artifacts, figures, numbers, earlier)
        console.print(f"wrote {out}", soft_wrap=True, markup=False)

    guarded(body)
