"""``sparsepilot radiomap``: build the cached BS maps, show any transmitter's map."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.markup import escape
from rich.progress import Progress, TimeElapsedColumn
from rich.table import Table

from ..artifacts import ArtifactLayout
from ..errors import RadioMapError
from ..propagation.lattice import build_uav_lattice
from ..propagation.stage import build_bs_maps
from .common import (
    ARTIFACTS_OPTION,
    JOBS_OPTION,
    PARAMS_OPTION,
    PROFILE_OPTION,
    RAY_ADDRESS_OPTION,
    RAY_OPTION,
    SET_OPTION,
    console,
    executor_from_options,
    guarded,
    params_from_options,
    parse_floats,
)

app = typer.Typer(no_args_is_help=True, help="Ray-traced radio maps of a scene, cached.")

CITY = typer.Option(..., "--city", help="Scene name (built or imported first).")
FIDELITY = typer.Option(None, "--fidelity",
                        help="paper | converged | both [default: radio.fidelity]")
ENGINE = typer.Option("embree", "--engine",
                      help="embree (ours) | sionna (needs the sionna extra)")


def _fidelities(value: str | None, default: str) -> list[str]:
    value = value or default
    if value == "both":
        return ["paper", "converged"]
    if value not in ("paper", "converged"):
        raise RadioMapError(f"--fidelity {value!r} is not one of paper, converged, both.")
    return [value]


@app.command("build")
def build(city: str = CITY, fidelity: str | None = FIDELITY, engine: str = ENGINE,
          seed: int = typer.Option(0, "--seed", help="Seed of the paper-mode estimator."),
          uav_lattice: bool = typer.Option(False, "--uav-lattice",
                                           help="Also precompute every UAV lattice map."),
          params: Path | None = PARAMS_OPTION, profile: str | None = PROFILE_OPTION,
          set_: list[str] = SET_OPTION, jobs: int | None = JOBS_OPTION,
          ray: bool = RAY_OPTION, ray_address: str | None = RAY_ADDRESS_OPTION,
          artifacts: Path = ARTIFACTS_OPTION) -> None:
    """Compute the city's BS maps (and the UAV lattice) into artifacts/radiomaps/<city>/."""
    def body() -> None:
        p = params_from_options(params, set_, profile)
        fidelities = _fidelities(fidelity, p.radio.fidelity)  # refused before the scene is read
        layout = ArtifactLayout(artifacts)
        scene_dir = layout.require_scene(city)
        with console.status(f"radio maps of {city}"):
            summary = build_bs_maps(scene_dir, layout.radiomaps(city), p.radio, p.coverage,
                                    fidelities, seed,
                                    report=lambda m: console.print(f"[dim]·[/] {escape(m)}"),
                                    engine=engine)
        table = Table(title=f"BS radio maps of {city}, {engine} engine (coverage at "
                            f"{p.coverage.threshold_dbm:g} dBm, outdoor cells)")
        for column in ("fidelity", "transmitter", "coverage", "cells reached", "time [s]",
                       "cached"):
            table.add_column(escape(column))  # "[s]" is no rich markup
        for mode in fidelities:
            for name, row in summary[mode].items():
                table.add_row(mode, name, f"{row['coverage_share']:.1%}",
                              f"{row.get('reached_share', float('nan')):.1%}"
                              if "reached_share" in row else "",
                              f"{row['seconds']:.2f}" if row.get("seconds") is not None else "",
                              "yes" if row.get("cached") else "")
        console.print(table)
        if uav_lattice:
            for mode in fidelities:
                with Progress(*Progress.get_default_columns(), TimeElapsedColumn(),
                              console=console) as progress:
                    task = progress.add_task(f"UAV lattice, {mode}", total=None)

                    def advance(done: int, total: int, task=task, progress=progress) -> None:
                        progress.update(task, completed=done, total=total)

                    lattice = build_uav_lattice(
                        scene_dir, layout.uav_maps(city), p.radio, p.episode.uav_z_range_m,
                        mode, seed, progress=advance, engine=engine,
                        executor=executor_from_options(p, jobs, ray, ray_address))
                console.print(f"UAV lattice ({mode}): {lattice['points']} maps at "
                              f"{lattice['quantum_m'][0]:g} m x {lattice['quantum_m'][1]:g} m "
                              f"in {lattice['seconds']:.0f} s")
        if summary["recomputed_corrupt_entries"]:
            console.print(f"[yellow]recomputed {summary['recomputed_corrupt_entries']} "
                          f"corrupted cache entries[/]")
    guarded(body)


@app.command("show")
def show(city: str = CITY,
         tx: str = typer.Option(..., "--tx", help="X,Y,Z of the transmitter [m], local frame."),
         kind: str = typer.Option("uav", "--kind", help="uav | bs (antenna orientation)"),
         fidelity: str | None = FIDELITY, engine: str = ENGINE,
         seed: int = typer.Option(0, "--seed"),
         out: Path | None = typer.Option(None, "--out", help="PNG to write."),
         params: Path | None = PARAMS_OPTION, profile: str | None = PROFILE_OPTION,
          set_: list[str] = SET_OPTION,
         artifacts: Path = ARTIFACTS_OPTION) -> None:
    """Write a heat map of one transmitter's RSS (buildings drawn) and print its coverage."""
    def body() -> None:
        from ..propagation.lookup import radio_map_for
        from ..propagation.plot import write_radio_map_png

        p = params_from_options(params, set_, profile)
        position = parse_floats(tx, 3, "--tx", "0,0,120")
        if kind not in ("uav", "bs"):
            raise RadioMapError(f"--kind {kind!r} is not one of uav, bs.")
        modes = _fidelities(fidelity, p.radio.fidelity)
        if len(modes) != 1:
            raise RadioMapError("radiomap show draws one fidelity: --fidelity paper|converged.")
        radio_map, scene = radio_map_for(artifacts, city, position, kind, p.radio, modes[0],
                                         seed, engine)
        path = out or ArtifactLayout(artifacts).views(city) / (
            f"show-{engine}-{modes[0]}-{kind}-" + "_".join(f"{v:g}" for v in position) + ".png")
        write_radio_map_png(radio_map, scene, path, p.coverage.threshold_dbm)
        share = radio_map.coverage_share(p.coverage.threshold_dbm)
        console.print(f"coverage at {p.coverage.threshold_dbm:g} dBm: {share:.1%} of outdoor "
                      f"cells; reached: {radio_map.reached.mean():.1%}; "
                      f"{radio_map.metadata['seconds']:.2f} s")
        console.print(f"map: {path}", soft_wrap=True)
    guarded(body)


@app.command("compare")
def compare(city: str = CITY,
            tx: str = typer.Option("0,0,120", "--tx", help="X,Y,Z of the UAV [m]."),
            reference_samples: int = typer.Option(10_000_000, "--reference-samples"),
            reference_seeds: int = typer.Option(10, "--reference-seeds"),
            seed: int = typer.Option(0, "--seed"),
            params: Path | None = PARAMS_OPTION, profile: str | None = PROFILE_OPTION,
          set_: list[str] = SET_OPTION,
            artifacts: Path = ARTIFACTS_OPTION) -> None:
    """Both engines, both fidelities, against a many-seed Sionna reference: PNG and table."""
    def body() -> None:
        import csv
        import io

        from ..artifacts import atomic_write_bytes
        from ..propagation.compare import compare_engines
        from ..propagation.plot import write_comparison_png
        from ..scene.export import read_scene

        p = params_from_options(params, set_, profile)
        position = parse_floats(tx, 3, "--tx", "0,0,120")
        layout = ArtifactLayout(artifacts)
        scene_dir = layout.require_scene(city)
        with console.status(f"comparing engines on {city}"):
            result = compare_engines(scene_dir, p.radio, p.coverage, position,
                                     reference_samples, reference_seeds, seed)
        out = layout.views(city) / "compare"
        stem = "uav_" + "_".join(f"{v:g}" for v in position)
        write_comparison_png(result.maps, read_scene(scene_dir), out / f"{stem}.png",
                             p.coverage.threshold_dbm)
        table = io.StringIO(newline="")
        writer = csv.DictWriter(table, fieldnames=list(result.rows[0]))
        writer.writeheader()
        writer.writerows(result.rows)
        atomic_write_bytes(out / f"{stem}.csv", table.getvalue().encode("utf-8"))
        table = Table(title=f"{city}: engines against Sionna at {reference_seeds} x "
                            f"{reference_samples:,} samples (the 10M row: one seed against "
                            f"the mean of the others)")
        for column in ("run", "s / map", "median |dRSS|", "p90 |dRSS|", "reached by one",
                       "coverage agree", "reached", "coverage"):
            table.add_column(column)
        for row in result.rows:
            table.add_row(row["run"], f"{row['seconds_per_map']:.3f}",
                          f"{row['median_abs_drss_db']:.2f} dB", f"{row['p90_abs_drss_db']:.2f} dB",
                          f"{row['reached_by_one_only']:.1%}",
                          f"{row['coverage_decision_agreement']:.1%}",
                          f"{row['reached_share']:.1%}", f"{row['coverage_share']:.1%}")
        console.print(table)
        console.print(f"figure: {out / (stem + '.png')}\ntable: {out / (stem + '.csv')}",
                      soft_wrap=True)
    guarded(body)
