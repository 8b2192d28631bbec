"""What every command shares: parameters, the artifact root, errors, the console."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer
from rich.console import Console
from rich.text import Text

from ..cities import Place, custom_place, load_registry, place_from_registry
from ..config import Params, apply_overrides, load_params
from ..errors import CityError, SparsePilotError

if TYPE_CHECKING:
    from ..executor import Executor

console = Console(stderr=False, highlight=False)
err_console = Console(stderr=True, highlight=False)

PARAMS_OPTION = typer.Option(None, "--params", help="params.yaml to read "
                             "[default: pipeline/params.yaml]", dir_okay=False)
PROFILE_OPTION = typer.Option(None, "--profile", help="A profile over params.yaml: quick, "
                              "full (pipeline/profiles/<name>.yaml) or a YAML path.")
SET_OPTION = typer.Option([], "--set", help="Override a parameter: section.name=value "
                          "(repeatable), e.g. --set scene.fetch_margin_m=200.")
ARTIFACTS_OPTION = typer.Option(Path("artifacts"), "--artifacts",
                                help="Root folder of the artifacts.", file_okay=False)


def at_least(minimum: int) -> Callable[[int | None], int | None]:
    """A typer callback refusing a count below ``minimum`` with a message that names the
    value (typer's own ``min=`` names only the bound)."""
    def check(value: int | None) -> int | None:
        if value is not None and value < minimum:
            raise typer.BadParameter(f"{value}; it must be at least {minimum}.")
        return value
    return check


THREADS_OPTION = typer.Option(1, "--threads", callback=at_least(1), help="Torch threads: the "
                              "paper's small networks run fastest on one, and more "
                              "oversubscribe a machine shared with the radio engine.")


JOBS_OPTION = typer.Option(None, "--jobs", callback=at_least(1), help="Local worker "
                           "processes, one task each (1: in this process) [default: "
                           "executor.kind and executor.jobs of params.yaml].")
RAY_OPTION = typer.Option(False, "--ray", help="Run the tasks on the Ray cluster "
                          "$RAY_ADDRESS names (none: a local one); needs sparsepilot[ray].")
RAY_ADDRESS_OPTION = typer.Option(None, "--ray-address", help="Run the tasks on the Ray "
                                  "cluster at this address, e.g. 10.0.0.1:6379.")


def executor_from_options(params: Params, jobs: int | None, ray: bool,
                          ray_address: str | None) -> Executor:
    """The executor the options choose, else the one of ``params.executor``
    (:func:`sparsepilot.studies.executors.executor_for`)."""
    from ..studies.executors import executor_for

    return executor_for(params, jobs, ray, ray_address)


def set_torch_threads(threads: int) -> None:
    import torch

    torch.set_num_threads(threads)


def params_from_options(path: Path | None, overrides: list[str],
                        profile: str | None = None) -> Params:
    """params.yaml, then the profile over it, then the --set overrides."""
    return apply_overrides(load_params(path, profile), overrides)


def parse_floats(text: str, n: int, option: str, example: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != n:
        raise CityError(f"{option} {text!r} must be {n} comma-separated numbers, e.g. "
                        f"{option} {example}.")
    return values


def place_from_options(city: str | None, name: str | None, center: str | None,
                       bbox: str | None, default_height: float = 12.0) -> Place:
    """``--city`` picks a registry city; ``--name`` with ``--center``/``--bbox`` a new place."""
    if city and (name or center or bbox):
        raise CityError("give either --city NAME or --name NAME with --center/--bbox, "
                        "not both.")
    if city:
        return place_from_registry(city, load_registry())
    if not name:
        raise CityError(f"no place given: use --city NAME (one of "
                        f"{', '.join(load_registry())}) or --name NAME with --center "
                        f"LAT,LON or --bbox SOUTH,WEST,NORTH,EAST.")
    return custom_place(
        name,
        center=parse_floats(center, 2, "--center", "42.3543,-71.0525") if center else None,
        bbox=parse_floats(bbox, 4, "--bbox", "42.345,-71.06,42.36,-71.04") if bbox else None,
        default_building_height_m=default_height)


def env_path(variable: str) -> Path | None:
    value = os.environ.get(variable)
    return Path(value) if value else None


def one_line(text: object) -> str:
    """``text`` on one line: a message quoting a multi-line parser error stays one line."""
    return " ".join(str(text).split())


def print_error(message: object, label: str = "error:", style: str = "bold red") -> None:
    """``label message`` on stderr, one line; the message as plain text, not rich markup
    (which would swallow ``[low, high]`` or ``[dBm]``)."""
    err_console.print(Text.assemble((label, style), " ", one_line(message)), soft_wrap=True)


def yaml_problem(exc: Exception) -> str:
    """A YAML parser error in a few words: what and where (its text spans lines)."""
    problem = getattr(exc, "problem", None)
    mark = getattr(exc, "problem_mark", None)
    if problem and mark is not None:
        return f"{problem} at line {mark.line + 1}, column {mark.column + 1}"
    return one_line(exc)


def guarded(fn: Callable[[], Any]) -> Any:
    """Run a command body; a user error prints one line and exits 1."""
    try:
        return fn()
    except SparsePilotError as exc:
        print_error(exc)
        raise typer.Exit(code=1) from None

