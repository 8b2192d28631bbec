"""``sparsepilot figures``: the paper's figures from the artifacts, nothing recomputed."""

from __future__ import annotations

import inspect
from pathlib import Path

import typer
from rich.markup import escape
from rich.table import Table

from ..errors import ArtifactError, ConfigError
from .common import (
    ARTIFACTS_OPTION,
    PARAMS_OPTION,
    PROFILE_OPTION,
    SET_OPTION,
    console,
    err_console,
    guarded,
    params_from_options,
)


def figures(only: list[str] = typer.Option([], "--only", help="Only this figure "
                                           "(repeatable); its missing inputs are an error."),
            out: Path = typer.Option(Path("paper_figures"), "--out", file_okay=False,
                                     help="Folder the figures are written to."),
            allow_missing: bool = typer.Option(False, "--allow-missing", help="Exit 0 even "
                                               "if figures were skipped for missing inputs."),
            params: Path | None = PARAMS_OPTION, profile: str | None = PROFILE_OPTION,
            set_: list[str] = SET_OPTION, artifacts: Path = ARTIFACTS_OPTION) -> None:
    """Draw the paper's figures (PDF and PNG) and tables from artifacts/ into --out."""
    def body() -> None:
        from ..figures import FIGURES

        unknown = [name for name in only if name not in FIGURES]
        if unknown:
            raise ConfigError(f"--only {', '.join(unknown)}: no such figure; figures: "
                              f"{', '.join(FIGURES)}.")
        p = params_from_options(params, set_, profile)
        table = Table("figure", "files", title=f"figures in {out}", title_justify="left")
        skipped: list[ArtifactError] = []
        for name in only or FIGURES:
            make = FIGURES[name]
            # Only the figures that compute from the radio cache need the parameters.
            kwargs = {"params": p} if "params" in inspect.signature(make).parameters else {}
            try:
                paths = make(artifacts, out, **kwargs)
            except ArtifactError as exc:
                skipped.append(exc)
                table.add_row(name, f"[yellow]skipped:[/] {escape(str(exc))}")
                continue
            table.add_row(name, ", ".join(str(path) for path in paths))
        console.print(table)
        if skipped and only:
            raise skipped[0]
        if skipped and not allow_missing:
            err_console.print(f"[bold red]error:[/] {len(skipped)} figure(s) skipped for "
                              f"missing inputs (--allow-missing to accept).")
            raise typer.Exit(code=1)
    guarded(body)
