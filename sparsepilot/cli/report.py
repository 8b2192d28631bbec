"""``sparsepilot report``: REPRODUCTION.md from the artifacts and the paper's numbers."""

from __future__ import annotations

import os
from pathlib import Path

import typer
import yaml

from ..errors import ConfigError
from .common import ARTIFACTS_OPTION, console, guarded


def report(out: Path = typer.Option(Path("REPRODUCTION.md"), "--out", dir_okay=False,
                                    help="The report to write."),
           figures: Path = typer.Option(Path("paper_figures"), "--figures", file_okay=False,
                                        help="Where 'sparsepilot figures' wrote the figures."),
           paper: Path = typer.Option(Path("pipeline/paper.yaml"), "--paper", dir_okay=False,
                                      help="The paper's reported numbers."),
           notes: Path | None = typer.Option(Path("pipeline/differences.md"), "--notes",
                                             dir_okay=False,
                                             help="Prose on what differs from the paper."),
           artifacts: Path = ARTIFACTS_OPTION) -> None:
    """Write the reproduction report: the paper's numbers beside ours, the shape checks,
    the figures and the run times."""
    def body() -> None:
        from ..report import reproduction_report

        if not paper.is_file():
            raise ConfigError(f"--paper {str(paper)!r} does not exist; it holds the paper's "
                              f"numbers (pipeline/paper.yaml in the repository).")
        numbers = yaml.safe_load(paper.read_text(encoding="utf-8"))
        text = notes.read_text(encoding="utf-8") if notes and notes.is_file() else ""
        markdown = reproduction_report(artifacts, figures, numbers, out.resolve().parent, text)
        tmp = out.with_name(f".{out.name}.tmp-{os.getpid()}")
        tmp.write_text(markdown, encoding="utf-8")
        os.replace(tmp, out)
        console.print(f"wrote {out}")
    guarded(body)
