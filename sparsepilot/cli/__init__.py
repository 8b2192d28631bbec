"""The ``sparsepilot`` command line: a thin typer layer over the library.

Only this package reads files given by the user and environment variables, prints, and
exits. Each command parses and checks its options, makes its
:class:`~sparsepilot.cli.common.Context` (parameters, artifacts, executor), calls the
library, and prints what it returns; the shared options and conventions are in
:mod:`sparsepilot.cli.common`.
"""

from __future__ import annotations

from typing import Annotated

import typer

from .common import App
from .evaluate import evaluate
from .figures import figures
from .logs import app as logs_app
from .quickstart import quickstart
from .radiomap import app as radiomap_app
from .report import report
from .scenes import app as scenes_app
from .train import train

app = App(
    name="sparsepilot",
    help="SparsePilot reproduction toolkit: scenes, radio maps, "
    "training, evaluation and the paper's figures.",
)
app.command("quickstart")(quickstart)
app.add_typer(scenes_app, name="scenes")
app.add_typer(radiomap_app, name="radiomap")
app.add_typer(logs_app, name="logs")
app.command("train")(train)
app.command("eval")(evaluate)
app.command("figures")(figures)
app.command("report")(report)


def _print_version(value: bool) -> None:
    if value:
        from .. import __version__

        typer.echo(f"sparsepilot {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_print_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """SparsePilot reproduction toolkit."""


def main() -> None:
    app(prog_name="sparsepilot")


__all__ = ["app", "main"]
