"""``sparsepilot radiomap``: build the cached BS maps, show any transmitter's map, compare the
engines."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.progress import Progress, TaskID
from rich.table import Table

from ..executor import Executor
from ..propagation.engines import engine_names
from ..propagation.lattice import build_uav_lattice
from ..propagation.lookup import FIDELITIES, TRANSMITTER_KINDS
from ..propagation.stage import build_bs_maps
from .common import (
    ARTIFACTS,
    App,
    ArtifactsOption,
    Context,
    JobsOption,
    ParamsOption,
    ProfileOption,
    RayAddressOption,
    RayOption,
    SetOption,
    at_least,
    choice_option,
    console,
    guarded,
    make_context,
    parse_point,
    progress_bar,
)

app = App(help="Ray-traced radio maps of a scene, cached.")

# The choices, from the engine registry and the parameters' fidelities (members known at
# run time only, hence mypy's ignore).
Engine = StrEnum("Engine", [(n, n) for n in engine_names()])  # type: ignore[misc]
Fidelity = StrEnum("Fidelity", [(n, n) for n in FIDELITIES])  # type: ignore[misc]
#: A fidelity, or every one (``both``).
_OR_BOTH = [(n, n) for n in (*FIDELITIES, "both")]
FidelityOrBoth = StrEnum("FidelityOrBoth", _OR_BOTH)  # type: ignore[misc]
_KINDS = [(n, n) for n in TRANSMITTER_KINDS]
TransmitterKind = StrEnum("TransmitterKind", _KINDS)  # type: ignore[misc]

CityOption = Annotated[str, typer.Option("--city", help="Scene name (built or imported first).")]
EngineOption = Annotated[
    Engine,
    choice_option(
        "--engine",
        enum=Engine,
        help="The radio engine: embree is this package's, sionna needs sparsepilot[sionna].",
    ),
]
EstimatorSeedOption = Annotated[
    int, typer.Option("--estimator-seed", help="Seed of the paper-mode Monte-Carlo estimator.")
]


@app.command("build")
def build(
    city: CityOption,
    fidelity: Annotated[
        FidelityOrBoth | None,
        choice_option(
            "--fidelity",
            enum=FidelityOrBoth,
            help="The fidelity of the maps, or both.",
            show_default="radio.fidelity",
        ),
    ] = None,
    engine: EngineOption = Engine["embree"],
    estimator_seed: EstimatorSeedOption = 0,
    uav_lattice: Annotated[
        bool, typer.Option("--uav-lattice", help="Also precompute every UAV lattice map.")
    ] = False,
    params: ParamsOption = None,
    profile: ProfileOption = None,
    set_: SetOption = None,
    jobs: JobsOption = None,
    ray: RayOption = False,
    ray_address: RayAddressOption = None,
    artifacts: ArtifactsOption = ARTIFACTS,
) -> None:
    """Compute the city's BS maps (and the UAV lattice) into artifacts/radiomaps/<city>/."""

    def body() -> None:
        ctx = make_context(
            params, profile, set_, artifacts, jobs=jobs, ray=ray, ray_address=ray_address
        )
        chosen = fidelity.value if fidelity is not None else ctx.params.radio.fidelity
        fidelities = list(FIDELITIES) if chosen == "both" else [chosen]
        scene_dir = ctx.layout.require_scene(city)
        executor = ctx.executor if uav_lattice else None  # refused before any map is made
        with console.status(f"radio maps of {city}"):
            summary = build_bs_maps(
                scene_dir,
                ctx.layout.radiomaps(city),
                ctx.params.radio,
                ctx.params.coverage,
                fidelities,
                estimator_seed,
                report=lambda m: console.print(f"[dim]·[/] {escape(m)}"),
                engine=engine.value,
            )
        table = Table(
            title=f"BS radio maps of {city}, {engine.value} engine (coverage at "
            f"{ctx.params.coverage.threshold_dbm:g} dBm, outdoor cells)",
            title_justify="left",
        )
        for column in (
            "fidelity",
            "transmitter",
            "coverage",
            "cells reached",
            "time [s]",
            "cached",
        ):
            table.add_column(escape(column))  # "[s]" is no rich markup
        for mode in fidelities:
            for name, row in summary[mode].items():
                table.add_row(
                    mode,
                    name,
                    f"{row['coverage_share']:.1%}",
                    f"{row.get('reached_share', float('nan')):.1%}"
                    if "reached_share" in row
                    else "",
                    f"{row['seconds']:.2f}" if row.get("seconds") is not None else "",
                    "yes" if row.get("cached") else "",
                )
        console.print(table)
        if executor is not None:
            _lattice(ctx, city, scene_dir, fidelities, estimator_seed, engine.value, executor)
        if summary["recomputed_corrupt_entries"]:
            console.print(
                f"[yellow]recomputed {summary['recomputed_corrupt_entries']} "
                f"corrupted cache entries[/]"
            )

    guarded(body)


def _lattice(
    ctx: Context,
    city: str,
    scene_dir: Path,
    fidelities: list[str],
    estimator_seed: int,
    engine: str,
    executor: Executor,
) -> None:
    """Every UAV lattice map of ``city`` at each of ``fidelities`` into its UAV-map cache,
    with a progress bar per fidelity and a line of what it did."""
    for mode in fidelities:
        with progress_bar() as bar:
            task = bar.add_task(f"UAV lattice, {mode}", total=None, unit="maps")

            def advance(done: int, total: int, task: TaskID = task, bar: Progress = bar) -> None:
                bar.update(task, completed=done, total=total)

            lattice = build_uav_lattice(
                scene_dir,
                ctx.layout.uav_maps(city),
                ctx.params.radio,
                ctx.params.episode.uav_z_range_m,
                mode,
                estimator_seed,
                progress=advance,
                engine=engine,
                executor=executor,
            )
        console.print(
            f"UAV lattice ({mode}): {lattice['points']} maps at "
            f"{lattice['quantum_m'][0]:g} m x {lattice['quantum_m'][1]:g} m "
            f"in {lattice['seconds']:.0f} s"
        )


@app.command("lattice")
def lattice(
    city: CityOption,
    engine: EngineOption = Engine["embree"],
    estimator_seed: EstimatorSeedOption = 0,
    params: ParamsOption = None,
    profile: ProfileOption = None,
    set_: SetOption = None,
    jobs: JobsOption = None,
    ray: RayOption = False,
    ray_address: RayAddressOption = None,
    artifacts: ArtifactsOption = ARTIFACTS,
) -> None:
    """Precompute every UAV lattice map of the city at radio.fidelity into
    artifacts/uav-maps/<city>/ (its BS maps untouched), so that no training or evaluation
    waits on maps; records the full lattice in lattice-<fidelity>.json."""

    def body() -> None:
        ctx = make_context(
            params, profile, set_, artifacts, jobs=jobs, ray=ray, ray_address=ray_address
        )
        scene_dir = ctx.layout.require_scene(city)
        _lattice(
            ctx,
            city,
            scene_dir,
            [ctx.params.radio.fidelity],
            estimator_seed,
            engine.value,
            ctx.executor,
        )

    guarded(body)


TxOption = Annotated[str, typer.Option("--tx", help="X,Y,Z of the transmitter [m], local frame.")]


@app.command("show")
def show(
    city: CityOption,
    tx: TxOption,
    kind: Annotated[
        TransmitterKind,
        choice_option(
            "--kind",
            enum=TransmitterKind,
            help="The transmitter's kind, which orients its antenna.",
        ),
    ] = TransmitterKind["uav"],
    fidelity: Annotated[
        Fidelity | None,
        choice_option(
            "--fidelity",
            enum=Fidelity,
            help="The fidelity of the map.",
            show_default="radio.fidelity",
        ),
    ] = None,
    engine: EngineOption = Engine["embree"],
    estimator_seed: EstimatorSeedOption = 0,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            dir_okay=False,
            help="The PNG to write.",
            show_default="a PNG in artifacts/views/<city>/",
        ),
    ] = None,
    params: ParamsOption = None,
    profile: ProfileOption = None,
    set_: SetOption = None,
    artifacts: ArtifactsOption = ARTIFACTS,
) -> None:
    """Write a heat map of one transmitter's RSS (buildings drawn) and print its coverage."""

    def body() -> None:
        from ..propagation.lookup import radio_map_for
        from ..propagation.plot import write_radio_map_png

        ctx = make_context(params, profile, set_, artifacts)
        position = parse_point(tx)
        mode = fidelity.value if fidelity is not None else ctx.params.radio.fidelity
        radio_map, scene = radio_map_for(
            ctx.artifacts,
            city,
            position,
            kind.value,
            ctx.params.radio,
            mode,
            estimator_seed,
            engine.value,
        )
        path = out or ctx.layout.views(city) / (
            f"show-{engine.value}-{mode}-{kind.value}-"
            + "_".join(f"{v:g}" for v in position)
            + ".png"
        )
        threshold = ctx.params.coverage.threshold_dbm
        write_radio_map_png(radio_map, scene, path, threshold)
        console.print(
            f"coverage at {threshold:g} dBm: {radio_map.coverage_share(threshold):.1%}"
            f" of outdoor cells; reached: {radio_map.reached.mean():.1%}; "
            f"{radio_map.metadata['seconds']:.2f} s"
        )
        console.print(f"map: {path}", soft_wrap=True)

    guarded(body)


@app.command("compare")
def compare(
    city: CityOption,
    tx: Annotated[str, typer.Option("--tx", help="X,Y,Z of the UAV [m], local frame.")] = "0,0,120",
    reference_samples: Annotated[
        int,
        typer.Option(
            "--reference-samples",
            callback=at_least(1),
            help="Samples per map of the Sionna reference.",
        ),
    ] = 10_000_000,
    reference_seeds: Annotated[
        int,
        typer.Option(
            "--reference-seeds", callback=at_least(2), help="Seeds the Sionna reference averages."
        ),
    ] = 10,
    estimator_seed: EstimatorSeedOption = 0,
    params: ParamsOption = None,
    profile: ProfileOption = None,
    set_: SetOption = None,
    artifacts: ArtifactsOption = ARTIFACTS,
) -> None:
    """Both engines, both fidelities, against a many-seed Sionna reference: a PNG and a CSV
    in artifacts/views/<city>/compare/, and a table."""

    def body() -> None:
        from ..propagation.compare import compare_engines, write_comparison

        ctx = make_context(params, profile, set_, artifacts)
        position = parse_point(tx)
        scene_dir = ctx.layout.require_scene(city)
        with console.status(f"comparing engines on {city}"):
            result = compare_engines(
                scene_dir,
                ctx.params.radio,
                ctx.params.coverage,
                position,
                reference_samples,
                reference_seeds,
                estimator_seed,
            )
        png, csv = write_comparison(
            result,
            scene_dir,
            ctx.layout.views(city) / "compare",
            "uav_" + "_".join(f"{v:g}" for v in position),
            ctx.params.coverage.threshold_dbm,
        )
        table = Table(
            title=f"{city}: engines against Sionna at {reference_seeds} x "
            f"{reference_samples:,} samples (the {reference_samples:,} row: "
            f"one seed against the mean of the others)",
            title_justify="left",
        )
        for column in (
            "run",
            "s / map",
            "median |dRSS|",
            "p90 |dRSS|",
            "reached by one",
            "coverage agree",
            "reached",
            "coverage",
        ):
            table.add_column(column)
        for row in result.rows:
            table.add_row(
                row["run"],
                f"{row['seconds_per_map']:.3f}",
                f"{row['median_abs_drss_db']:.2f} dB",
                f"{row['p90_abs_drss_db']:.2f} dB",
                f"{row['reached_by_one_only']:.1%}",
                f"{row['coverage_decision_agreement']:.1%}",
                f"{row['reached_share']:.1%}",
                f"{row['coverage_share']:.1%}",
            )
        console.print(table)
        console.print(f"figure: {png}\ntable: {csv}", soft_wrap=True)

    guarded(body)
