"""``sparsepilot scenes``: list, fetch, build, import and show city scenes."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.markup import escape
from rich.progress import Progress, TimeElapsedColumn
from rich.table import Table

from ..artifacts import ArtifactLayout
from ..cities import Place, load_registry, snap_region
from ..errors import CityError, ConfigError, SceneImportError
from ..propagation.grid import grid_misfit
from ..scene.export import read_scene
from ..scene.footprints import REPAIR_PREFIXES
from ..scene.osm import OSM_DIR_ENV
from ..scene.stage import (
    SOURCES,
    build_scene,
    fetch_osm,
    import_scene,
    record_scene_source,
)
from .common import (
    ARTIFACTS_OPTION,
    PARAMS_OPTION,
    PROFILE_OPTION,
    SET_OPTION,
    console,
    env_path,
    guarded,
    params_from_options,
    place_from_options,
    print_error,
)

app = typer.Typer(no_args_is_help=True, help="City scenes: OSM buildings or existing "
                                             "Sionna scenes to versioned scene artifacts.")

SCENE_DIR_ENV = "SPARSEPILOT_SCENE_DIR"

CITY = typer.Option(None, "--city", help="A city of the registry (see 'scenes list').")
NAME = typer.Option(None, "--name", help="Name of a place outside the registry.")
CENTER = typer.Option(None, "--center", help="LAT,LON of a new place's centre [deg].")
BBOX = typer.Option(None, "--bbox", help="SOUTH,WEST,NORTH,EAST of a new place [deg].")
DEFAULT_HEIGHT = typer.Option(12.0, "--default-height",
                              help="Default building height of a new place [m].")
OSM_FILE = typer.Option(None, "--osm-file", exists=True, dir_okay=False,
                        help="Local OSM extract (.osm, .osm.bz2, .osm.pbf) instead of a "
                             f"download; else ${OSM_DIR_ENV}/<city>.<ext> if set.")
SCENE_DIR = typer.Option(None, "--scene-dir", file_okay=False, exists=True,
                         help=f"Folder of scenes laid out as in the registry "
                              f"[default: ${SCENE_DIR_ENV}].")
OSM_DIR = typer.Option(None, "--osm-dir", file_okay=False, exists=True,
                       help=f"Folder of local OSM files named <city>.osm[.pbf|.bz2] "
                            f"(default: ${OSM_DIR_ENV}).")
SOURCE = typer.Option(None, "--source", help="osm (download with osmnx), local (--osm-file or "
                      "--osm-dir) or scene (an existing scene under --scene-dir); default: "
                      "--osm-file, else $" + OSM_DIR_ENV + ", else download.")


def _progress(message: str) -> None:
    console.print(f"[dim]·[/] {escape(message)}")


@app.command("list")
def list_cities() -> None:
    """Print the city registry."""
    def body() -> None:
        table = Table(title="SparsePilot cities", show_lines=False)
        for column in ("city", "area", "centre (lat, lon)", "default h [m]",
                       "base stations (x, y) [m]", "shared scene"):
            table.add_column(escape(column))
        for name, place in load_registry().items():
            sites = "; ".join(f"{s.name} ({s.x_m:.0f}, {s.y_m:.0f})" for s in place.base_stations)
            table.add_row(name, place.area, f"{place.center[0]:.4f}, {place.center[1]:.4f}",
                          f"{place.default_building_height_m:g}", sites,
                          place.scene.folder if place.scene else "-")
        console.print(table)
    guarded(body)


@app.command("fetch")
def fetch(city: str | None = CITY, name: str | None = NAME,
          center: str | None = CENTER, bbox: str | None = BBOX,
          default_height: float = DEFAULT_HEIGHT, source: str | None = SOURCE,
          osm_file: Path | None = OSM_FILE, osm_dir: Path | None = OSM_DIR,
          scene_dir: Path | None = SCENE_DIR,
          params: Path | None = PARAMS_OPTION, profile: str | None = PROFILE_OPTION,
          set_: list[str] = SET_OPTION,
          artifacts: Path = ARTIFACTS_OPTION) -> None:
    """Get a place's buildings (OSM download, local OSM files, or an existing scene)."""
    def body() -> None:
        if source is not None and source not in SOURCES:
            raise ConfigError(f"--source {source!r} is not one of {', '.join(SOURCES)}.")
        p = params_from_options(params, set_, profile)
        place = snap_region(place_from_options(city, name, center, bbox, default_height),
                            p.radio.cell_size_m)
        layout = ArtifactLayout(artifacts)
        if source == "scene":
            xml = _registry_scene_xml(place, scene_dir or env_path(SCENE_DIR_ENV))
            record_scene_source(place, xml, layout)
            console.print(f"[green]recorded[/] scene {xml} for {place.name} in "
                          f"{layout.osm(place.name)}", soft_wrap=True)
            return
        local = osm_dir or env_path(OSM_DIR_ENV)
        if source == "local" and osm_file is None and local is None:
            raise ConfigError(f"--source local needs --osm-file FILE or --osm-dir DIR "
                              f"(or ${OSM_DIR_ENV}).")
        manifest = fetch_osm(place, p.scene, layout, osm_file=osm_file,
                             osm_dir=None if source == "osm" else local, report=_progress)
        console.print(f"[green]fetched[/] {manifest['summary']['elements']} OSM elements "
                      f"into {layout.osm(place.name)}")
    guarded(body)


@app.command("build")
def build(city: str | None = CITY, name: str | None = NAME,
          center: str | None = CENTER, bbox: str | None = BBOX,
          default_height: float = DEFAULT_HEIGHT, osm_file: Path | None = OSM_FILE,
          refetch: bool = typer.Option(False, "--refetch", help="Fetch again even if cached."),
          params: Path | None = PARAMS_OPTION, profile: str | None = PROFILE_OPTION,
          set_: list[str] = SET_OPTION,
          artifacts: Path = ARTIFACTS_OPTION) -> None:
    """Build a scene from OSM buildings: footprints, heights, mesh, XML, features, preview."""
    def body() -> None:
        p = params_from_options(params, set_, profile)
        # A --bbox region is rounded up to whole radio cells (sparsepilot.cities).
        place = snap_region(place_from_options(city, name, center, bbox, default_height),
                            p.radio.cell_size_m)
        layout = ArtifactLayout(artifacts)
        with console.status(f"building {place.name}"):
            scene, _ = build_scene(place, p.scene, layout, osm_file=osm_file,
                                   osm_dir=env_path(OSM_DIR_ENV), refetch=refetch,
                                   report=_progress)
        _print_summary(layout.scene(place.name))
        _warn_if_no_grid(scene.half_size_m, p.radio.cell_size_m)
    guarded(body)


def _warn_if_no_grid(half_size_m: float, cell_size_m: float) -> None:
    """A hand-set region (``scene.region_half_size_m``) that radio maps of these
    parameters cannot tile; a ``--bbox`` region always fits, being snapped."""
    problem = grid_misfit(half_size_m, cell_size_m)
    if problem is not None:
        print_error(f"the scene is built, but 'sparsepilot radiomap build' will refuse it: "
                    f"{problem}", "warning:", "yellow")


@app.command("import")
def import_(city: str | None = CITY, name: str | None = NAME,
            center: str | None = CENTER, default_height: float = DEFAULT_HEIGHT,
            all_cities: bool = typer.Option(False, "--all-cities",
                                            help="Import every registry city."),
            scene_xml: Path | None = typer.Option(
                None, "--scene-xml", exists=True, dir_okay=False,
                help="Scene XML; default: the registry's scene under --scene-dir."),
            scene_dir: Path | None = SCENE_DIR,
            params: Path | None = PARAMS_OPTION, profile: str | None = PROFILE_OPTION,
          set_: list[str] = SET_OPTION,
            artifacts: Path = ARTIFACTS_OPTION) -> None:
    """Import existing Sionna/Mitsuba scenes (XML + PLY) as scene artifacts."""
    def body() -> None:
        p = params_from_options(params, set_, profile)
        layout = ArtifactLayout(artifacts)
        directory = scene_dir or env_path(SCENE_DIR_ENV)
        if all_cities:
            if city or name or scene_xml:
                raise CityError("--all-cities imports the registry's scenes; drop --city, "
                                "--name and --scene-xml.")
            places = list(load_registry().values())
            jobs = [(place, _registry_scene_xml(place, directory)) for place in places]
            with Progress(*Progress.get_default_columns(), TimeElapsedColumn(),
                          console=console) as progress:
                task = progress.add_task("importing scenes", total=len(jobs))
                for place, xml in jobs:
                    progress.update(task, description=f"importing {place.name}")
                    import_scene(place, p.scene, layout, xml)
                    progress.advance(task)
            _print_overview([layout.scene(place.name) for place in places])
            return
        place = place_from_options(city, name, center, None, default_height)
        xml = scene_xml or _registry_scene_xml(place, directory)
        with console.status(f"importing {place.name}"):
            scene, _ = import_scene(place, p.scene, layout, xml, report=_progress)
        _print_summary(layout.scene(place.name))
        _warn_if_no_grid(scene.half_size_m, p.radio.cell_size_m)
    guarded(body)


def _registry_scene_xml(place: Place, directory: Path | None) -> Path:
    if place.scene is None or directory is None:
        raise SceneImportError(f"no scene XML for {place.name!r}: pass --scene-xml PATH, or "
                               f"--scene-dir DIR (or ${SCENE_DIR_ENV}) with the registry's "
                               f"scenes (<folder>/<xml>).")
    path = directory / place.scene.folder / place.scene.xml
    if not path.is_file():
        raise SceneImportError(f"{str(path)!r} does not exist (scene folder {directory}); "
                               f"pass --scene-xml PATH.")
    return path


@app.command("show")
def show(city: str = typer.Option(..., "--city", help="Scene name (a city or a --name)."),
         artifacts: Path = ARTIFACTS_OPTION,
         as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON.")
         ) -> None:
    """Print a built scene's summary and the path of its preview."""
    def body() -> None:
        directory = ArtifactLayout(artifacts).require_scene(city)
        if as_json:
            manifest = read_scene(directory).manifest
            console.print_json(json.dumps(manifest["summary"]))
        else:
            _print_summary(directory)
    guarded(body)


def _print_overview(directories: list[Path]) -> None:
    table = Table(title="scenes")
    for column in ("scene", "source", "buildings", "built-up", "h mean/max [m]",
                   "triangles", "BS z [m]"):
        table.add_column(escape(column),
                         justify="left" if column in ("scene", "source") else "right")
    for directory in directories:
        scene = read_scene(directory)
        summary = scene.manifest["summary"]
        table.add_row(scene.name, scene.manifest["inputs"]["source"]["kind"],
                      str(summary["buildings"]), f"{summary['built_up_ratio']:.1%}",
                      f"{scene.features['height_mean_m']:.1f} / "
                      f"{scene.features['height_max_m']:.0f}",
                      f"{summary['triangles']:,}",
                      ", ".join(f"{b.z_m:.0f}" for b in scene.base_stations))
    console.print(table)


def _print_summary(directory: Path) -> None:
    scene = read_scene(directory)
    summary = scene.manifest["summary"]
    source = scene.manifest["inputs"]["source"]
    table = Table(title=f"scene {scene.name}", show_header=False)
    table.add_column(style="bold")
    table.add_column()

    def row(label: str, value: str) -> None:
        table.add_row(escape(label), value)  # "[m]" in a label is no rich markup

    if source["kind"] == "import":
        origin = source["xml"]
    else:
        fetch = source["fetch"]
        origin = fetch.get("path") or f"Overpass, {fetch.get('downloaded')}"
    row("source", f"{source['kind']}: {origin}")
    h = scene.half_size_m
    lat, lon = scene.manifest["params"]["place"]["center"]
    row("region [m]", f"{2 * h:g} x {2 * h:g} around ({lat:.5f}, {lon:.5f}), half-size {h:g}")
    row("buildings / parts", f"{summary['buildings']} / {summary['parts']}")
    row("height sources", ", ".join(f"{k} {v}" for k, v in summary["height_sources"].items()))
    row("built-up ratio", f"{summary['built_up_ratio']:.1%}")
    row("height mean / p90 / max [m]",
        f"{scene.features['height_mean_m']:.1f} / {scene.features['height_p90_m']:.1f}"
        f" / {scene.features['height_max_m']:.1f}")
    row("triangles", f"{summary['triangles']:,}")
    row("base stations", "; ".join(f"{b.name} ({b.x_m:.0f}, {b.y_m:.0f}, {b.z_m:.0f})"
                                   for b in scene.base_stations))
    row("repairs and drops", ", ".join(
        f"{k} {v}" for k, v in summary["counts"].items()
        if v and k.startswith(REPAIR_PREFIXES)) or "none")
    console.print(table)
    console.print(f"preview: {directory / 'preview.png'}", soft_wrap=True)
