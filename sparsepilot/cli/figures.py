"""``sparsepilot figures``: the paper's figures from the artifacts, nothing recomputed."""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from ..errors import ArtifactError, ConfigError
from .common import (
    ARTIFACTS,
    ArtifactsOption,
    ParamsOption,
    ProfileOption,
    SetOption,
    console,
    guarded,
    make_context,
    print_error,
    unknown_choice,
)


def figures(
    only: Annotated[
        list[str] | None,
        typer.Option(
            "--only",
            help="Only this figure (repeatable); its missing inputs are an error.",
            show_default="every figure",
        ),
    ] = None,
    out: Annotated[
        Path, typer.Option("--out", file_okay=False, help="The folder the figures are written to.")
    ] = Path("paper_figures"),
    allow_missing: Annotated[
        bool,
        typer.Option(
            "--allow-missing", help="Exit 0 even if figures were skipped for missing inputs."
        ),
    ] = False,
    params: ParamsOption = None,
    profile: ProfileOption = None,
    set_: SetOption = None,
    artifacts: ArtifactsOption = ARTIFACTS,
) -> None:
    """Draw the paper's figures (PDF and PNG) and tables from artifacts/ into --out."""

    def body() -> None:
        # The figures' registry imports matplotlib: here, not when the CLI starts.
        from ..figures import FIGURES

        unknown = [name for name in only or () if name not in FIGURES]
        if unknown:
            raise ConfigError(
                unknown_choice("--only", unknown, list(FIGURES), repeatable=True, noun="figure")
            )
        ctx = make_context(params, profile, set_, artifacts)
        table = Table(
            "figure", "files", title=f"figures in {escape(str(out))}", title_justify="left"
        )
        skipped: list[ArtifactError] = []
        for name in only or FIGURES:
            make = FIGURES[name]
            # Only the figures that compute from the radio cache need the parameters.
            kwargs = (
                {"params": ctx.params} if "params" in inspect.signature(make).parameters else {}
            )
            try:
                paths = make(ctx.artifacts, out, **kwargs)
            except ArtifactError as exc:
                skipped.append(exc)
                table.add_row(name, f"[yellow]skipped:[/] {escape(str(exc))}")
                continue
            table.add_row(name, escape(", ".join(str(path) for path in paths)))
        console.print(table)
        if skipped and only:
            raise skipped[0]
        if skipped and not allow_missing:
            print_error(
                f"{len(skipped)} figure(s) skipped for missing inputs (--allow-missing to accept)."
            )
            raise typer.Exit(code=1)

    guarded(body)
