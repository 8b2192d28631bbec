"""Building heights from OSM tags: unit strings, levels, and where each height came from."""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["parse_length_m", "parse_levels", "HeightResult", "height_from_tags"]

_FEET_M = 0.3048
_INCH_M = 0.0254
_NUMBER = r"[-+]?\d+(?:[.,]\d+)?"
_FEET_INCHES = re.compile(
    rf"^({_NUMBER})\s*(?:'|ft|feet|foot)\s*(?:({_NUMBER})\s*(?:\"|in|inch|inches))?$"
)
_WITH_UNIT = re.compile(rf"^({_NUMBER})\s*(m|meters?|metres?|km|cm|ft|feet|foot|'|\"|in)?$")
_UNIT_M = {
    None: 1.0,
    "m": 1.0,
    "meter": 1.0,
    "meters": 1.0,
    "metre": 1.0,
    "metres": 1.0,
    "km": 1000.0,
    "cm": 0.01,
    "ft": _FEET_M,
    "feet": _FEET_M,
    "foot": _FEET_M,
    "'": _FEET_M,
    '"': _INCH_M,
    "in": _INCH_M,
}


def _number(text: str) -> float:
    return float(text.replace(",", "."))


def _parse_one(text: str) -> float | None:
    text = text.strip().lower()
    if not text:
        return None
    match = _FEET_INCHES.match(text)
    if match:
        feet, inches = match.groups()
        return _number(feet) * _FEET_M + (_number(inches) * _INCH_M if inches else 0.0)
    match = _WITH_UNIT.match(text)
    if match:
        value, unit = match.groups()
        return _number(value) * _UNIT_M[unit]
    return None


def parse_length_m(text: str | None) -> float | None:
    """A length from an OSM tag value [m], or None if the value is not a length.

    Accepts plain metres (``"12"``, ``"12.5"``, ``"12,5"``), units (``"12 m"``,
    ``"40 ft"``, ``"40'"``, ``"40'6\\""``), and multiple values separated by ``;``
    (``"12;15"``), of which the largest is taken: OSM uses ``;`` for a building with
    several heights, and the tallest part decides what it blocks.
    """
    if text is None:
        return None
    parsed = (_parse_one(part) for part in str(text).split(";"))
    values = [v for v in parsed if v is not None]
    return max(values) if values else None


def parse_levels(text: str | None) -> float | None:
    """A number of levels (``"3"``, ``"3.5"``, ``"3;4"`` -> 4), or None."""
    if text is None:
        return None
    values = []
    for part in str(text).split(";"):
        try:
            values.append(float(part.strip().replace(",", ".")))
        except ValueError:
            continue
    return max(values) if values else None


@dataclass(frozen=True)
class HeightResult:
    """A building's vertical extent and its provenance.

    Attributes
    ----------
    height_m
        Top above ground [m].
    base_m
        Bottom above ground [m] (``min_height`` of a part, else 0).
    source
        ``"height"``, ``"building:height"``, ``"levels"``, ``"parent"`` or ``"default"``.
    repaired
        Tags whose values were present but unusable (``height=abc``, negative, absurd).
    """

    height_m: float
    base_m: float
    source: str
    repaired: tuple[str, ...] = ()


def height_from_tags(
    tags: dict[str, str],
    *,
    level_height_m: float,
    default_height_m: float,
    max_height_m: float,
    parent_height_m: float | None = None,
) -> HeightResult:
    """The height of one OSM building or part, by the first rule that gives a sane value.

    Rules, in order: ``height``; ``building:height``; ``building:levels`` (+
    ``roof:levels``) x ``level_height_m``; the parent outline's height (parts only); the
    city's default. A present but unusable value (not a length, <= 0, above
    ``max_height_m``) is skipped and listed in ``repaired``.
    """
    repaired: list[str] = []

    def usable(key: str, value: float | None) -> bool:
        ok = value is not None and 0 < value <= max_height_m
        if not ok:
            repaired.append(key)
        return ok

    base = 0.0
    if "min_height" in tags:
        min_height = parse_length_m(tags["min_height"])
        if min_height is not None and 0 <= min_height < max_height_m:
            base = min_height
        else:
            repaired.append("min_height")
    elif "building:min_level" in tags:
        min_level = parse_levels(tags["building:min_level"])
        if min_level is not None and min_level >= 0:
            base = min_level * level_height_m
        else:
            repaired.append("building:min_level")

    height: float | None = None
    source = "default"
    for key in ("height", "building:height"):
        if key in tags and usable(key, value := parse_length_m(tags[key])):
            height, source = value, key
            break
    if height is None and "building:levels" in tags:
        levels = parse_levels(tags["building:levels"])
        roof = max(parse_levels(tags.get("roof:levels")) or 0.0, 0.0)
        value = None if levels is None else (levels + roof) * level_height_m
        if usable("building:levels", value):
            height, source = value, "levels"
    if height is None and parent_height_m is not None:
        height, source = parent_height_m, "parent"
    if height is None:
        height, source = default_height_m, "default"
    if height <= base:
        # A part whose base is at or above its top: keep the tag that is more likely right.
        repaired.append("min_height")
        base = 0.0
    return HeightResult(float(height), float(base), source, tuple(repaired))
