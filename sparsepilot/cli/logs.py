"""``sparsepilot logs``: summarise an MCAP episode log, replay its metrics against the table,
and hand out the Foxglove layout that opens its views."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from ..artifacts import ArtifactLayout, eval_command, read_table
from ..errors import ArtifactError
from .common import ARTIFACTS, App, ArtifactsOption, console, guarded, print_error

app = App(help="MCAP episode logs (open them in Foxglove): summary, metric replay and the layout.")

FileArgument = Annotated[Path, typer.Argument(help="An episode log (.mcap).", dir_okay=False)]
RUN_FIELDS = (
    "study",
    "city",
    "method",
    "variant",
    "threshold_dbm",
    "percentile",
    "half_size_m",
    "grid_size",
    "params_hash",
    "code_version",
)


def default_table(artifacts: Path, run: dict[str, Any]) -> Path:
    """Where the eval stage writes the episodes of ``run``'s study."""
    return ArtifactLayout(artifacts).episodes(run["study"])


@app.command("show")
def show(file: FileArgument) -> None:
    """Run metadata, channels with message counts, and the episodes of a log."""

    def body() -> None:
        from ..logs import log_channels, read_log

        log = read_log(file)
        meta = Table(title=f"run of {escape(file.name)}", show_header=False)
        for key in RUN_FIELDS:
            meta.add_row(key, escape(str(log.run.get(key, ""))))
        channels = Table(title="channels")
        channels.add_column("channel")
        channels.add_column("messages", justify="right")
        for topic, count in log_channels(file).items():
            channels.add_row(escape(topic), str(count))
        episodes = Table(title=f"{len(log.episodes)} episodes")
        for column in ("seed", "method", "steps", "initial coverage [%]", "coverage [%]", "reward"):
            episodes.add_column(
                escape(column),  # "[%]" is no rich markup
                justify="left" if column == "method" else "right",
            )
        for record, metrics in log.episodes:
            episodes.add_row(
                str(record.seed),
                record.method,
                str(len(record.steps)),
                f"{100 * record.initial_coverage:.2f}",
                f"{metrics.get('coverage', float('nan')):.2f}",
                f"{metrics.get('reward', float('nan')):.3f}",
            )
        for table in (meta, channels, episodes):
            console.print(table)

    guarded(body)


@app.command("replay")
def replay(
    file: FileArgument,
    table: Annotated[
        Path | None,
        typer.Option(
            "--table",
            dir_okay=False,
            help="The eval table to compare with.",
            show_default="<artifacts>/eval/<study>/episodes.parquet of the log's study",
        ),
    ] = None,
    tol: Annotated[
        float, typer.Option("--tol", help="The tolerance, relative to 1 + |value|.")
    ] = 1e-6,
    artifacts: ArtifactsOption = ARTIFACTS,
) -> None:
    """Recompute every episode's metrics from the log alone and compare with the eval table;
    exit 1 on any difference."""

    def body() -> None:
        from ..evaluation.replay import check_replay, replay_metrics
        from ..logs import read_log

        log = read_log(file)
        path = table or default_table(artifacts, log.run)
        if not path.is_file():
            raise ArtifactError(
                f"no eval table at {str(path)!r}; run the eval stage or pass --table."
            )
        frame = read_table(path, f"run '{eval_command(log.run['study'])}' again, or pass --table")
        replayed = replay_metrics(log)
        mismatches = check_replay(replayed, frame, tol)
        run = log.run
        console.print(
            f"{file.name}: {len(replayed)} episodes of {run['method']} in "
            f"{run['city']} ({run['variant']}), replayed against {path}",
            soft_wrap=True,
            markup=False,
        )
        if mismatches.empty:
            console.print(f"[green]all {len(replayed)} episodes match[/] (tol {tol:g})")
            return
        out = Table(title=f"{len(mismatches)} mismatches")
        for column in ("seed", "metric", "replayed", "table"):
            out.add_column(column, justify="right")
        for row in mismatches.itertuples():
            out.add_row(str(row.seed), row.metric, f"{row.replayed:.6g}", f"{row.table:.6g}")
        console.print(out)
        for row in mismatches.itertuples():
            what = (
                "is missing from the table"
                if row.metric == "<row>"
                else f"{row.metric} differs: log {row.replayed:.9g}, table {row.table:.9g}"
            )
            print_error(
                f"seed {row.seed} ({row.method}, {row.city}, {row.variant}) {what}", "mismatch:"
            )
        raise typer.Exit(code=1)

    guarded(body)


@app.command("layout")
def layout(
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            dir_okay=False,
            help="Write a copy of the layout here.",
            show_default="print the packaged file's path",
        ),
    ] = None,
) -> None:
    """The Foxglove layout of the episode logs (scene, belief map, coverage and reports per
    step): import it in Foxglove with Layouts > Import from file, then open a log."""

    def body() -> None:
        from ..logs import layout_path

        source = layout_path()
        if out is None:
            console.print(str(source), soft_wrap=True, markup=False)
            return
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_bytes(source.read_bytes())
        except OSError as exc:
            raise ArtifactError(
                f"cannot write the layout to {str(out)!r}: {exc.strerror or exc}."
            ) from None
        console.print(
            f"wrote {out}: in Foxglove, Layouts > Import from file, then open a log",
            soft_wrap=True,
            markup=False,
        )

    guarded(body)
