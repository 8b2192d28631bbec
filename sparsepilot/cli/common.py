"""What every command shares: the app and command classes, the console, the options of the
parameters, the artifacts and the executor, and the :class:`Context` they make.

A command parses its options, builds its :class:`Context` with :func:`make_context`, calls
the library, prints, and exits; a user error ends it with one line (:func:`guarded`).

Conventions of every command:

- a list is a repeatable option (``--city a --city b``); comma-separated numbers are one
  value, a point (``--tx 0,0,120``, ``--center LAT,LON``);
- a choice is an :class:`~enum.Enum` made from its registry (:func:`choices`), which
  ``--help`` lists; an unknown one is a bad input like any other (:class:`Command`);
- a default is typer's ``[default: ...]`` (``show_default`` where it is computed);
- help texts are plain text: brackets (``sparsepilot[ray]``, ``[m]``) are printed as written.
"""

from __future__ import annotations

import inspect
import os
import typing
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console, ConsoleDimensions
from rich.markup import escape
from rich.progress import (
    BarColumn,
    Progress,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text
from typer.core import TyperArgument, TyperCommand, TyperGroup, TyperOption
from typer.models import CommandFunctionType

from ..artifacts import ArtifactLayout
from ..cities import Place, custom_place, load_registry, place_from_registry
from ..config import Params, apply_overrides, load_params
from ..errors import CityError, SparsePilotError

if TYPE_CHECKING:
    from ..executor import Executor

# --- output ---------------------------------------------------------------------------

#: The width of output that is not a terminal: no table is cut to fit.
PIPED_WIDTH = 10_000


class _Console(Console):
    """A rich console that cuts nothing when its output is not a terminal.

    Rich sizes its output to a terminal on any standard stream, else to 80 columns, and cuts
    table cells to fit (``wes…``). Output piped into a file or a program is read whole:
    there a table takes its natural width, however wide.
    """

    @property
    def size(self) -> ConsoleDimensions:
        size = super().size
        return size if self.is_terminal else ConsoleDimensions(PIPED_WIDTH, size.height)

    @size.setter
    def size(self, new_size: tuple[int, int]) -> None:
        self._width, self._height = new_size


console = _Console(highlight=False)
err_console = _Console(stderr=True, highlight=False)


def one_line(text: object) -> str:
    """``text`` on one line: a message quoting a multi-line parser error stays one line."""
    return " ".join(str(text).split())


def print_error(message: object, label: str = "error:", style: str = "bold red") -> None:
    """``label message`` on stderr, one line; the message as plain text, not rich markup
    (which would swallow ``[low, high]`` or ``[dBm]``)."""
    err_console.print(Text.assemble((label, style), " ", one_line(message)), soft_wrap=True)


def print_warning(message: object) -> None:
    print_error(message, "warning:", "yellow")


def guarded(fn: Callable[[], Any]) -> Any:
    """Run a command body; a user error prints one line and exits 1."""
    try:
        return fn()
    except SparsePilotError as exc:
        print_error(exc)
        raise typer.Exit(code=1) from None


class _Count(ProgressColumn):
    """``done/total unit`` of a task (its ``unit`` field); nothing while the total is
    unknown, where rich would print ``0/None``."""

    def render(self, task: Task) -> Text:
        if task.total is None:
            return Text("")
        unit = task.fields.get("unit", "")
        return Text(f"{task.completed:.0f}/{task.total:.0f} {unit}".rstrip())


def progress_bar() -> Progress:
    """The progress display of every command: a task's description (plain text), bar,
    count (``add_task(..., unit="episodes")``), time elapsed and left."""
    return Progress(
        TextColumn("{task.description}", style="bold", markup=False),
        BarColumn(),
        _Count(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
    )


# --- choices --------------------------------------------------------------------------


def choices(enum: type[Enum]) -> list[str]:
    """The values of a choice, in order."""
    return [str(member.value) for member in enum]


def choice_option(*names: str, enum: type[Enum], help: str, **kwargs: Any) -> Any:
    """``typer.Option`` of a choice: ``help`` followed by the choices of ``enum`` (a
    registry's, however long: a help text wraps them where a type column would not)."""
    return typer.Option(
        *names, help=f"{help} One of: {', '.join(choices(enum))}.", show_choices=False, **kwargs
    )


def unknown_choice(
    option: str, bad: list[str], known: list[str], repeatable: bool = False, noun: str | None = None
) -> str:
    """The message for values of ``option`` outside ``known``: ``--study 'x': no such
    study; choose from a, b.`` (a repeatable option lists every unknown value given; the
    noun is the option's name unless given)."""
    given = ", ".join(bad) if repeatable else repr(bad[0])
    noun = noun or option.lstrip("-").replace("-", " ")
    return f"{option} {given}: no such {noun}; choose from {', '.join(known)}."


def _enum_in(hint: Any) -> type[Enum] | None:
    """The Enum inside an annotation (``Study``, ``Study | None``, ``list[Method]``...)."""
    if isinstance(hint, type) and issubclass(hint, Enum):
        return hint
    for arg in typing.get_args(hint):
        if (found := _enum_in(arg)) is not None:
            return found
    return None


def _plain(text: str | None) -> str | None:
    """``text`` with rich markup escaped: printed as written."""
    return escape(text) if text else text


class Command(TyperCommand):
    """A command whose help is printed as written and whose unknown choice is a bad input.

    - Help texts (the docstring's and every option's) are escaped for rich, which would
      take ``[ray]`` or ``[m]`` for markup and drop them; the rich layout stays.
    - A value outside a choice (an Enum option) ends the command like any other bad input,
      with one line ``error: --study 'x': no such study; choose from ...`` and exit 1
      (typer's own is a usage error).
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if self.rich_markup_mode == "rich":
            self.help = _plain(self.help)
            for param in self.params:
                if isinstance(param, TyperOption | TyperArgument):
                    param.help = _plain(param.help)

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
        given = list(args)  # the parser consumes its list
        try:
            return super().parse_args(ctx, args)
        except typer.BadParameter as exc:
            message = self._unknown_choice(ctx, given, exc)
            if message is None:
                raise
            print_error(message)
            raise typer.Exit(code=1) from None

    def _unknown_choice(self, ctx: Any, args: list[str], exc: typer.BadParameter) -> str | None:
        param = exc.param
        if param is None or param.name is None or self.callback is None:
            return None
        hints = typing.get_type_hints(inspect.unwrap(self.callback), include_extras=True)
        enum = _enum_in(hints.get(param.name))
        if enum is None:
            return None
        opts, _, _ = self.make_parser(ctx).parse_args(args=args)
        value = opts.get(param.name)
        values = [str(v) for v in (value if isinstance(value, list | tuple) else [value])]
        known = choices(enum)
        bad = [v for v in values if v not in known]
        if not bad:
            return None
        return unknown_choice(
            param.opts[0] if param.opts else param.name,
            bad,
            known,
            repeatable=bool(getattr(param, "multiple", False)),
        )


class Group(TyperGroup):
    """A command group whose help is printed as written (see :class:`Command`)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if self.rich_markup_mode == "rich":
            self.help = _plain(self.help)


class App(typer.Typer):
    """A typer app of :class:`Command` commands in a :class:`Group`, no arguments: help."""

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("cls", Group)
        kwargs.setdefault("no_args_is_help", True)
        kwargs.setdefault("add_completion", False)
        super().__init__(**kwargs)

    def command(
        self, name: str | None = None, **kwargs: Any
    ) -> Callable[[CommandFunctionType], CommandFunctionType]:
        kwargs.setdefault("cls", Command)
        return super().command(name, **kwargs)


# --- the options every command shares -------------------------------------------------


def at_least(minimum: int) -> Callable[[int | None], int | None]:
    """A typer callback refusing a count below ``minimum`` with a message that names the
    value (typer's own ``min=`` names only the bound)."""

    def check(value: int | None) -> int | None:
        if value is not None and value < minimum:
            raise typer.BadParameter(f"{value}; it must be at least {minimum}.")
        return value

    return check


_PARAMETERS = "Parameters and artifacts"
_EXECUTION = "Execution"

ParamsOption = Annotated[
    Path | None,
    typer.Option(
        "--params",
        dir_okay=False,
        show_default="pipeline/params.yaml",
        help="The parameter file.",
        rich_help_panel=_PARAMETERS,
    ),
]
ProfileOption = Annotated[
    str | None,
    typer.Option(
        "--profile",
        help="A profile over the parameters: quick, full "
        "(pipeline/profiles/<name>.yaml) or a YAML file.",
        rich_help_panel=_PARAMETERS,
    ),
]
SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        help="Override a parameter: section.name=value (repeatable), e.g. --set "
        "scene.fetch_margin_m=200.",
        rich_help_panel=_PARAMETERS,
    ),
]
ArtifactsOption = Annotated[
    Path,
    typer.Option(
        "--artifacts",
        file_okay=False,
        help="The root folder of the artifacts.",
        rich_help_panel=_PARAMETERS,
    ),
]
JobsOption = Annotated[
    int | None,
    typer.Option(
        "--jobs",
        callback=at_least(1),
        show_default="executor.kind and executor.jobs",
        help="Local worker processes, one task each (1: in this process).",
        rich_help_panel=_EXECUTION,
    ),
]
RayOption = Annotated[
    bool,
    typer.Option(
        "--ray",
        help="Run the tasks on the Ray cluster $RAY_ADDRESS names (none: a local one); "
        "needs sparsepilot[ray].",
        rich_help_panel=_EXECUTION,
    ),
]
RayAddressOption = Annotated[
    str | None,
    typer.Option(
        "--ray-address",
        help="Run the tasks on the Ray cluster at this address, e.g. 10.0.0.1:6379.",
        rich_help_panel=_EXECUTION,
    ),
]
ThreadsOption = Annotated[
    int,
    typer.Option(
        "--threads",
        callback=at_least(1),
        help="Torch threads per process: the paper's small "
        "networks run fastest on one, and more oversubscribe a machine shared with the radio "
        "engine.",
        rich_help_panel=_EXECUTION,
    ),
]

#: The default of ``--artifacts``.
ARTIFACTS = Path("artifacts")


@dataclass(frozen=True)
class Context:
    """What a command runs with: the parameters, the artifact layout, and the executor of
    its tasks.

    Attributes
    ----------
    params
        ``--params``, then ``--profile`` over it, then the ``--set`` overrides.
    layout
        The artifacts under ``--artifacts``.
    jobs, ray, ray_address
        The executor options (:attr:`executor`).
    """

    params: Params
    layout: ArtifactLayout
    jobs: int | None = None
    ray: bool = False
    ray_address: str | None = None

    @property
    def artifacts(self) -> Path:
        return self.layout.root

    @cached_property
    def executor(self) -> Executor:
        """The executor the options choose, else the one of ``params.executor``
        (:func:`sparsepilot.studies.executors.executor_for`); made on first use, so that a
        command that runs no task needs none."""
        from ..studies.executors import executor_for

        return executor_for(self.params, self.jobs, self.ray, self.ray_address)


def make_context(
    params: Path | None = None,
    profile: str | None = None,
    overrides: list[str] | None = None,
    artifacts: Path = ARTIFACTS,
    *,
    jobs: int | None = None,
    ray: bool = False,
    ray_address: str | None = None,
    threads: int | None = None,
) -> Context:
    """The :class:`Context` of the common options; ``threads``: set torch's threads.

    Raises
    ------
    ConfigError
        For a bad parameter file, profile or override.
    """
    context = Context(
        apply_overrides(load_params(params, profile), overrides or []),
        ArtifactLayout(artifacts),
        jobs,
        ray,
        ray_address,
    )
    if threads is not None:
        import torch

        torch.set_num_threads(threads)
    return context


# --- places ---------------------------------------------------------------------------


def parse_floats(text: str, n: int, option: str, example: str) -> tuple[float, ...]:
    """``n`` comma-separated numbers: one value, such as a point."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != n:
        raise CityError(
            f"{option} {text!r} must be {n} comma-separated numbers, e.g. {option} {example}."
        )
    return values


def parse_point(text: str, option: str = "--tx") -> tuple[float, float, float]:
    """``X,Y,Z`` [m] in the local frame."""
    x, y, z = parse_floats(text, 3, option, "0,0,120")
    return x, y, z


def _center(text: str) -> tuple[float, float]:
    lat, lon = parse_floats(text, 2, "--center", "42.3543,-71.0525")
    return lat, lon


def _bbox(text: str) -> tuple[float, float, float, float]:
    south, west, north, east = parse_floats(text, 4, "--bbox", "42.345,-71.06,42.36,-71.04")
    return south, west, north, east


def place_from_options(
    city: str | None,
    name: str | None,
    center: str | None,
    bbox: str | None,
    default_height: float = 12.0,
) -> Place:
    """``--city`` picks a registry city; ``--name`` with ``--center``/``--bbox`` a new place."""
    if city and (name or center or bbox):
        raise CityError("give either --city NAME or --name NAME with --center/--bbox, not both.")
    if city:
        return place_from_registry(city, load_registry())
    if not name:
        raise CityError(
            f"no place given: use --city NAME (one of "
            f"{', '.join(load_registry())}) or --name NAME with --center "
            f"LAT,LON or --bbox SOUTH,WEST,NORTH,EAST."
        )
    return custom_place(
        name,
        center=_center(center) if center else None,
        bbox=_bbox(bbox) if bbox else None,
        default_building_height_m=default_height,
    )


def env_path(variable: str) -> Path | None:
    value = os.environ.get(variable)
    return Path(value) if value else None


def yaml_problem(exc: Exception) -> str:
    """A YAML parser error in a few words: what and where (its text spans lines)."""
    problem = getattr(exc, "problem", None)
    mark = getattr(exc, "problem_mark", None)
    if problem and mark is not None:
        return f"{problem} at line {mark.line + 1}, column {mark.column + 1}"
    return one_line(exc)
