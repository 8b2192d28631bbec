"""``sparsepilot scenes``: list, fetch, build, import and show city scenes."""

from __future__ import annotations

import json
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from ..artifacts import ArtifactLayout
from ..cities import Place, load_registry, snap_region
from ..errors import CityError, ConfigError, SceneImportError
from ..propagation.grid import grid_misfit
from ..scene.osm import OSM_DIR_ENV
from ..scene.stage import (
    SOURCES,
    SceneSummary,
    build_scene,
    fetch_osm,
    fetched_elements,
    import_scene,
    record_scene_source,
    scene_summary,
)
from .common import (
    ARTIFACTS,
    App,
    ArtifactsOption,
    ParamsOption,
    ProfileOption,
    SetOption,
    choice_option,
    console,
    env_path,
    guarded,
    make_context,
    place_from_options,
    print_warning,
    progress_bar,
)

app = App(help="City scenes: OSM buildings or existing Sionna scenes to versioned scene artifacts.")

SCENE_DIR_ENV = "SPARSEPILOT_SCENE_DIR"

# Where buildings come from (members known at run time only, hence mypy's ignore).
Source = StrEnum("Source", [(n, n) for n in SOURCES])  # type: ignore[misc]

CityOption = Annotated[
    str | None, typer.Option("--city", help="A city of the registry (see 'scenes list').")
]
NameOption = Annotated[
    str | None, typer.Option("--name", help="The name of a place outside the registry.")
]
CenterOption = Annotated[
    str | None, typer.Option("--center", help="LAT,LON of a new place's centre [deg].")
]
BboxOption = Annotated[
    str | None, typer.Option("--bbox", help="SOUTH,WEST,NORTH,EAST of a new place [deg].")
]
DefaultHeightOption = Annotated[
    float, typer.Option("--default-height", help="The default building height of a new place [m].")
]
OsmFileOption = Annotated[
    Path | None,
    typer.Option(
        "--osm-file",
        exists=True,
        dir_okay=False,
        help="A local OSM extract (.osm, .osm.bz2, .osm.pbf) instead of a download.",
        show_default=f"${OSM_DIR_ENV}/<city>.<ext> if set",
    ),
]
SceneDirOption = Annotated[
    Path | None,
    typer.Option(
        "--scene-dir",
        file_okay=False,
        exists=True,
        help="A folder of scenes laid out as in the registry.",
        show_default=f"${SCENE_DIR_ENV}",
    ),
]


def _progress(message: str) -> None:
    console.print(f"[dim]·[/] {escape(message)}")


@app.command("list")
def list_cities() -> None:
    """Print the city registry."""

    def body() -> None:
        table = Table(title="SparsePilot cities", title_justify="left")
        for column in (
            "city",
            "area",
            "centre (lat, lon)",
            "default h [m]",
            "base stations (x, y) [m]",
            "shared scene",
        ):
            table.add_column(escape(column))
        for name, place in load_registry().items():
            sites = "; ".join(f"{s.name} ({s.x_m:.0f}, {s.y_m:.0f})" for s in place.base_stations)
            table.add_row(
                name,
                place.area,
                f"{place.center[0]:.4f}, {place.center[1]:.4f}",
                f"{place.default_building_height_m:g}",
                sites,
                place.scene.folder if place.scene else "-",
            )
        console.print(table)

    guarded(body)


@app.command("fetch")
def fetch(
    city: CityOption = None,
    name: NameOption = None,
    center: CenterOption = None,
    bbox: BboxOption = None,
    default_height: DefaultHeightOption = 12.0,
    source: Annotated[
        Source | None,
        choice_option(
            "--source",
            enum=Source,
            help="Where the buildings come from: osm is a "
            "download with osmnx, local the files of --osm-file or --osm-dir, scene an "
            "existing scene under --scene-dir.",
            show_default=f"--osm-file, else ${OSM_DIR_ENV}, else osm",
        ),
    ] = None,
    osm_file: OsmFileOption = None,
    osm_dir: Annotated[
        Path | None,
        typer.Option(
            "--osm-dir",
            file_okay=False,
            exists=True,
            help="A folder of local OSM files named <city>.osm[.pbf|.bz2].",
            show_default=f"${OSM_DIR_ENV}",
        ),
    ] = None,
    scene_dir: SceneDirOption = None,
    params: ParamsOption = None,
    profile: ProfileOption = None,
    set_: SetOption = None,
    artifacts: ArtifactsOption = ARTIFACTS,
) -> None:
    """Get a place's buildings (OSM download, local OSM files, or an existing scene)."""

    def body() -> None:
        ctx = make_context(params, profile, set_, artifacts)
        place = snap_region(
            place_from_options(city, name, center, bbox, default_height),
            ctx.params.radio.cell_size_m,
        )
        if source == Source("scene"):
            xml = _registry_scene_xml(place, scene_dir or env_path(SCENE_DIR_ENV))
            record_scene_source(place, xml, ctx.layout)
            console.print(
                f"[green]recorded[/] scene {escape(str(xml))} for {place.name} in "
                f"{escape(str(ctx.layout.osm(place.name)))}",
                soft_wrap=True,
            )
            return
        local = osm_dir or env_path(OSM_DIR_ENV)
        if source == Source("local") and osm_file is None and local is None:
            raise ConfigError(
                f"--source local needs --osm-file FILE or --osm-dir DIR (or ${OSM_DIR_ENV})."
            )
        manifest = fetch_osm(
            place,
            ctx.params.scene,
            ctx.layout,
            osm_file=osm_file,
            osm_dir=None if source == Source("osm") else local,
            report=_progress,
        )
        console.print(
            f"[green]fetched[/] {fetched_elements(manifest)} OSM elements into "
            f"{escape(str(ctx.layout.osm(place.name)))}",
            soft_wrap=True,
        )

    guarded(body)


@app.command("build")
def build(
    city: CityOption = None,
    name: NameOption = None,
    center: CenterOption = None,
    bbox: BboxOption = None,
    default_height: DefaultHeightOption = 12.0,
    osm_file: OsmFileOption = None,
    refetch: Annotated[bool, typer.Option("--refetch", help="Fetch again even if cached.")] = False,
    params: ParamsOption = None,
    profile: ProfileOption = None,
    set_: SetOption = None,
    artifacts: ArtifactsOption = ARTIFACTS,
) -> None:
    """Build a scene from OSM buildings: footprints, heights, mesh, XML, features, preview."""

    def body() -> None:
        ctx = make_context(params, profile, set_, artifacts)
        # A --bbox region is rounded up to whole radio cells (sparsepilot.cities).
        place = snap_region(
            place_from_options(city, name, center, bbox, default_height),
            ctx.params.radio.cell_size_m,
        )
        with console.status(f"building {place.name}"):
            scene, _ = build_scene(
                place,
                ctx.params.scene,
                ctx.layout,
                osm_file=osm_file,
                osm_dir=env_path(OSM_DIR_ENV),
                refetch=refetch,
                report=_progress,
            )
        _print_summary(scene_summary(ctx.layout.scene(place.name)))
        _warn_if_no_grid(scene.half_size_m, ctx.params.radio.cell_size_m)

    guarded(body)


def _warn_if_no_grid(half_size_m: float, cell_size_m: float) -> None:
    """A hand-set region (``scene.region_half_size_m``) that radio maps of these
    parameters cannot tile; a ``--bbox`` region always fits, being snapped."""
    problem = grid_misfit(half_size_m, cell_size_m)
    if problem is not None:
        print_warning(
            f"the scene is built, but 'sparsepilot radiomap build' will refuse it: {problem}"
        )


@app.command("import")
def import_(
    city: CityOption = None,
    name: NameOption = None,
    center: CenterOption = None,
    default_height: DefaultHeightOption = 12.0,
    all_cities: Annotated[
        bool, typer.Option("--all-cities", help="Import every registry city.")
    ] = False,
    scene_xml: Annotated[
        Path | None,
        typer.Option(
            "--scene-xml",
            exists=True,
            dir_okay=False,
            help="The scene XML.",
            show_default="the registry's scene under --scene-dir",
        ),
    ] = None,
    scene_dir: SceneDirOption = None,
    params: ParamsOption = None,
    profile: ProfileOption = None,
    set_: SetOption = None,
    artifacts: ArtifactsOption = ARTIFACTS,
) -> None:
    """Import existing Sionna/Mitsuba scenes (XML + PLY) as scene artifacts."""

    def body() -> None:
        ctx = make_context(params, profile, set_, artifacts)
        directory = scene_dir or env_path(SCENE_DIR_ENV)
        if all_cities:
            if city or name or scene_xml:
                raise CityError(
                    "--all-cities imports the registry's scenes; drop --city, "
                    "--name and --scene-xml."
                )
            places = list(load_registry().values())
            jobs = [(place, _registry_scene_xml(place, directory)) for place in places]
            with progress_bar() as bar:
                task = bar.add_task("importing scenes", total=len(jobs), unit="scenes")
                for place, xml in jobs:
                    bar.update(task, description=f"importing {place.name}")
                    import_scene(place, ctx.params.scene, ctx.layout, xml)
                    bar.advance(task)
            _print_overview([scene_summary(ctx.layout.scene(place.name)) for place in places])
            return
        place = place_from_options(city, name, center, None, default_height)
        xml = scene_xml or _registry_scene_xml(place, directory)
        with console.status(f"importing {place.name}"):
            scene, _ = import_scene(place, ctx.params.scene, ctx.layout, xml, report=_progress)
        _print_summary(scene_summary(ctx.layout.scene(place.name)))
        _warn_if_no_grid(scene.half_size_m, ctx.params.radio.cell_size_m)

    guarded(body)


def _registry_scene_xml(place: Place, directory: Path | None) -> Path:
    if place.scene is None or directory is None:
        raise SceneImportError(
            f"no scene XML for {place.name!r}: pass --scene-xml PATH, or "
            f"--scene-dir DIR (or ${SCENE_DIR_ENV}) with the registry's "
            f"scenes (<folder>/<xml>)."
        )
    path = directory / place.scene.folder / place.scene.xml
    if not path.is_file():
        raise SceneImportError(
            f"{str(path)!r} does not exist (scene folder {directory}); pass --scene-xml PATH."
        )
    return path


@app.command("show")
def show(
    city: Annotated[
        str, typer.Option("--city", help="The scene's name (a city, or a --name of scenes build).")
    ],
    as_json: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
    artifacts: ArtifactsOption = ARTIFACTS,
) -> None:
    """Print a built scene's summary and the path of its preview."""

    def body() -> None:
        summary = scene_summary(ArtifactLayout(artifacts).require_scene(city))
        if as_json:
            console.print_json(json.dumps(summary.record))
        else:
            _print_summary(summary)

    guarded(body)


def _print_overview(summaries: list[SceneSummary]) -> None:
    table = Table(title="scenes", title_justify="left")
    for column in (
        "scene",
        "source",
        "buildings",
        "built-up",
        "h mean/max [m]",
        "triangles",
        "BS z [m]",
    ):
        table.add_column(
            escape(column), justify="left" if column in ("scene", "source") else "right"
        )
    for s in summaries:
        table.add_row(
            s.name,
            s.source,
            str(s.buildings),
            f"{s.built_up_ratio:.1%}",
            f"{s.height_mean_m:.1f} / {s.height_max_m:.0f}",
            f"{s.triangles:,}",
            ", ".join(f"{b.z_m:.0f}" for b in s.base_stations),
        )
    console.print(table)


def _print_summary(s: SceneSummary) -> None:
    table = Table(title=f"scene {s.name}", title_justify="left", show_header=False)
    table.add_column(style="bold")
    table.add_column()

    def row(label: str, value: str) -> None:
        table.add_row(escape(label), escape(value))  # "[m]" is no rich markup

    h = s.half_size_m
    lat, lon = s.center
    row("source", f"{s.source}: {s.origin}")
    row("region [m]", f"{2 * h:g} x {2 * h:g} around ({lat:.5f}, {lon:.5f}), half-size {h:g}")
    row("buildings / parts", f"{s.buildings} / {s.parts}")
    row("height sources", ", ".join(f"{k} {v}" for k, v in s.height_sources.items()))
    row("built-up ratio", f"{s.built_up_ratio:.1%}")
    row(
        "height mean / p90 / max [m]",
        f"{s.height_mean_m:.1f} / {s.height_p90_m:.1f} / {s.height_max_m:.1f}",
    )
    row("triangles", f"{s.triangles:,}")
    row("radio surfaces", s.surfaces)
    row(
        "base stations",
        "; ".join(f"{b.name} ({b.x_m:.0f}, {b.y_m:.0f}, {b.z_m:.0f})" for b in s.base_stations),
    )
    row("repairs and drops", ", ".join(f"{k} {v}" for k, v in s.repairs.items()) or "none")
    console.print(table)
    console.print(f"preview: {s.preview}", soft_wrap=True, markup=False)
