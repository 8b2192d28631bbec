"""Pydantic's :class:`~pydantic.ValidationError` as one line of :class:`ConfigError`.

A message names the key (``section.name``), the bad value, what it must be and where to fix
it: ``params.yaml`` unless ``origin`` names the override or profile the value came from.
Unknown and missing keys come first, listed together with the keys that are known.
"""

from __future__ import annotations

import dataclasses
import re
import typing
from collections.abc import Mapping
from typing import Annotated, Any

import annotated_types
from pydantic import ValidationError
from pydantic.dataclasses import is_pydantic_dataclass
from pydantic.fields import FieldInfo
from pydantic_core import ErrorDetails

from ..errors import ConfigError

__all__ = ["config_error", "section_fields"]

_UNKNOWN = {"unexpected_keyword_argument", "extra_forbidden", "invalid_key"}
_KINDS = {
    "int_type": "an integer",
    "int_parsing": "an integer",
    "int_from_float": "an integer",
    "float_type": "a number",
    "float_parsing": "a number",
    "finite_number": "a finite number",
    "bool_type": "true or false",
    "bool_parsing": "true or false",
    "string_type": "a string",
    "string_too_short": "a non-empty string",
}
_BOUNDS = {"greater_than", "greater_than_equal", "less_than", "less_than_equal"}
_LISTS = {"tuple_type", "list_type", "too_short", "too_long", "missing"}
_SYMBOLS = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}


def section_fields(section: type) -> dict[str, FieldInfo]:
    """The fields of a section (a pydantic dataclass) by name, in declaration order."""
    if not is_pydantic_dataclass(section):
        raise TypeError(f"{section!r} is not a pydantic dataclass")
    return section.__pydantic_fields__


def _number_text(x: float) -> str:
    return re.sub(r"e\+?0*", "e", f"{x:g}")


def _interval(metadata: list) -> str:
    """``in [0, 1]``, ``> 0``... from a type's ``Field`` bounds."""
    bounds: dict[str, float] = {}
    for item in metadata:
        for m in item.metadata if isinstance(item, FieldInfo) else [item]:
            for kind in (
                annotated_types.Gt,
                annotated_types.Ge,
                annotated_types.Lt,
                annotated_types.Le,
            ):
                if isinstance(m, kind):
                    bounds[kind.__name__.lower()] = getattr(m, kind.__name__.lower())
    low_op, low = ("gt", bounds["gt"]) if "gt" in bounds else ("ge", bounds.get("ge"))
    high_op, high = ("lt", bounds["lt"]) if "lt" in bounds else ("le", bounds.get("le"))
    if low is not None and high is not None:
        return (
            f"in {'(' if low_op == 'gt' else '['}{_number_text(low)}, "
            f"{_number_text(high)}{')' if high_op == 'lt' else ']'}"
        )
    op, bound = (low_op, low) if low is not None else (high_op, high)
    assert bound is not None, "a bound's error on a type without bounds"
    return f"{_SYMBOLS[op]} {_number_text(bound)}"


def _type_at(sections: Mapping[str, type], loc: tuple, path: tuple) -> tuple[Any, list]:
    """The annotation and its metadata of the field at ``loc`` (``(section, name, ...)``)
    and, down ``path``, an entry."""
    field = section_fields(sections[loc[0]])[loc[1]]
    annotation, metadata = field.annotation, list(field.metadata)
    for index in path:
        annotation = _without_none(annotation)
        args = typing.get_args(annotation)
        item = args[0] if len(args) == 2 and args[1] is Ellipsis else args[index]
        annotation, metadata = (
            (item.__origin__, list(item.__metadata__))
            if typing.get_origin(item) is Annotated
            else (item, [])
        )
    return annotation, metadata


def _without_none(annotation: Any) -> Any:
    """``X`` of ``X | None`` (its metadata dropped), else ``annotation``."""
    args = typing.get_args(annotation)
    if type(None) not in args:
        return annotation
    (annotation,) = (a for a in args if a is not type(None))
    return annotation.__origin__ if typing.get_origin(annotation) is Annotated else annotation


def _list_text(annotation: Any) -> str:
    args = typing.get_args(_without_none(annotation))
    if args and args[-1] is not Ellipsis:
        return f"a list of {len(args)} entries"
    return "a non-empty list"


def _lookup(data: Any, keys: list[str]) -> Any:
    for key in keys:
        if not isinstance(data, Mapping) or key not in data:
            return dataclasses.MISSING
        data = data[key]
    return data


def config_error(
    exc: ValidationError,
    data: Any,
    sections: Mapping[str, type],
    origin: Mapping[str, str] | None = None,
    prefix: tuple[str, ...] = (),
) -> ConfigError:
    """One line for the first of pydantic's errors: unknown and missing keys first.

    Parameters
    ----------
    exc
        What validating ``data`` raised.
    data
        The values validated, a mapping of sections (or of one section's fields, with
        ``prefix`` naming the section); bad values are quoted from it as given.
    sections
        Every section's pydantic dataclass by its name, in ``params.yaml``'s order.
    origin
        Where a ``section.name`` value came from when not from ``params.yaml`` ("the
        override 'radio.max_depth=9'", "the profile 'quick.yaml'").
    prefix
        Prepended to the location of each of pydantic's errors: ``(section,)`` where a
        section alone was validated.
    """
    origin = origin or {}
    errors: list[ErrorDetails] = exc.errors()
    for e in errors:
        e["loc"] = prefix + tuple(e["loc"])
    for depth, what in ((1, "section"), (2, "parameter")):
        for e in errors:
            if len(e["loc"]) == 1 == depth and e["type"] == "dataclass_type":
                return ConfigError(
                    f"section {e['loc'][0]!r} must be a mapping, got {e['input']!r}."
                )
        for kinds in (_UNKNOWN, {"missing"}):
            keys = [
                ".".join(map(str, e["loc"]))
                for e in errors
                if len(e["loc"]) == depth and e["type"] in kinds
            ]
            keys = [k for k in keys if k.rpartition(".")[0] == keys[0].rpartition(".")[0]]
            if not keys:
                continue
            where = origin.get(keys[0], "params.yaml")
            if kinds is _UNKNOWN:
                known = (
                    list(sections)
                    if depth == 1
                    else [
                        f"{keys[0].partition('.')[0]}.{n}"
                        for n in section_fields(sections[keys[0].partition(".")[0]])
                    ]
                )
                return ConfigError(
                    f"unknown {what}(s) {', '.join(keys)} in {where}; known: {', '.join(known)}."
                )
            return ConfigError(f"missing {what}(s) {', '.join(keys)} in {where}.")
    e = errors[0]
    loc, kind, ctx = e["loc"], e["type"], e.get("ctx", {})
    if len(loc) < 2 and kind != "invalid_parameter":
        return ConfigError(
            f"{'.'.join(map(str, loc)) or 'params.yaml'}: {e['msg']}. Fix it in params.yaml."
        )
    path: tuple = ()
    if kind == "invalid_parameter":
        key = ctx["name"] if "." in ctx["name"] else f"{loc[0]}.{ctx['name']}"
        requirement = ctx["requirement"]
    else:
        key, path = f"{loc[0]}.{loc[1]}", loc[2:]
        if kind in _LISTS and (path or kind != "missing"):
            path = path[:-1] if kind == "missing" else path
            requirement = _list_text(_type_at(sections, loc, path)[0])
        elif kind in _BOUNDS:
            requirement = _interval(_type_at(sections, loc, path)[1])
        elif kind == "value_error":
            requirement = str(ctx["error"])
        elif kind == "literal_error":
            requirement = "one of " + ctx["expected"].replace(" or ", ", ")
        else:
            requirement = _KINDS.get(kind, e["msg"])
    value = _lookup(data, key.split("."))
    if value is dataclasses.MISSING:
        value = ctx.get("value", e["input"])
    fix = (
        f"Fix it in {origin[key]}."
        if key in origin
        else "Fix it in params.yaml or on the command line."
    )
    if path:
        return ConfigError(
            f"{key} = {value!r} is invalid: entry "
            f"{''.join(f'[{i}]' for i in path)} = {e['input']!r} must be "
            f"{requirement}. {fix}"
        )
    return ConfigError(f"{key} = {value!r} is invalid: it must be {requirement}. {fix}")
