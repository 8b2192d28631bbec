"""JSON Schemas of the episode-log channels, as python dicts.

Our own channels (``/run``, ``/episode``, ``/step``) declare JSON Schema draft 2020-12.
The Foxglove views reproduce Foxglove's published JSON Schemas for ``foxglove.SceneUpdate``
and ``foxglove.Grid`` (``schemas/jsonschema/`` of github.com/foxglove/foxglove-sdk, as
generated there: titles, descriptions, ``required`` lists), so that Foxglove recognises the
channels by schema name and a validator checks what it would read. Those files carry no
``$schema`` keyword; left out are the SDK's optional ``message_id`` and ``lineage`` fields,
the latter being a ``$ref`` to a sibling file that a self-contained channel schema cannot
resolve.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "RUN_SCHEMA",
    "EPISODE_SCHEMA",
    "STEP_SCHEMA",
    "SCENE_UPDATE_SCHEMA",
    "GRID_SCHEMA",
    "SCHEMAS",
    "TOPIC_SCHEMAS",
    "RUN_KEYS",
]

Schema = dict[str, Any]
DRAFT = "https://json-schema.org/draft/2020-12/schema"

# --- our channels ---------------------------------------------------------------------------

#: ``/run`` keys and their JSON types.
RUN_KEYS = {
    "study": "string",
    "city": "string",
    "method": "string",
    "variant": "string",
    "train_seed": "integer",
    "params_hash": "string",
    "code_version": "string",
    "threshold_dbm": "number",
    "percentile": "number",
    "rss_floor_dbm": "number",
    "load_users": "string",
    "half_size_m": "number",
    "grid_size": "integer",
}


def _numbers(description: str) -> Schema:
    return {"type": "array", "items": {"type": "number"}, "description": description}


def _indices(description: str) -> Schema:
    return {"type": "array", "items": {"type": "integer", "minimum": 0}, "description": description}


def _points(dim: int, description: str) -> Schema:
    return {
        "type": "array",
        "description": description,
        "items": {"type": "array", "items": {"type": "number"}, "minItems": dim, "maxItems": dim},
    }


RUN_SCHEMA: Schema = {
    "$schema": DRAFT,
    "title": "sparsepilot.Run",
    "description": "One evaluation run: a city, a method and a variant of a study.",
    "type": "object",
    "properties": {
        **{key: {"type": kind} for key, kind in RUN_KEYS.items()},
        "grid_size": {"type": "integer", "minimum": 1},
        "half_size_m": {
            "type": "number",
            "exclusiveMinimum": 0,
            "description": "The region is [-h, h]^2, local ENU [m].",
        },
        "threshold_dbm": {"type": "number", "description": "Coverage threshold tau [dBm]."},
        "train_seed": {
            "type": "integer",
            "minimum": -1,
            "description": "Seed of the trained model; -1 for a baseline.",
        },
        "rss_floor_dbm": {
            "type": "number",
            "description": "The RSS clip's lower end [dBm]: a user there hears no transmitter.",
        },
        "load_users": {
            "enum": ["all", "covered"],
            "description": "Which users a transmitter's load counts.",
        },
    },
    "required": list(RUN_KEYS),
}

EPISODE_SCHEMA: Schema = {
    "$schema": DRAFT,
    "title": "sparsepilot.Episode",
    "description": "An episode's start (t = 0) and its metrics. Positions local ENU [m].",
    "type": "object",
    "properties": {
        "episode": {"type": "integer", "minimum": 0, "description": "Index in the file."},
        "seed": {"type": "integer"},
        "method": {"type": "string"},
        "city": {"type": "string"},
        "horizon": {"type": "integer", "minimum": 1, "description": "Steps T that follow."},
        "users": _points(2, "[N_u][x, y] [m]"),
        "initial_uavs": _points(3, "[M][x, y, z] [m]"),
        "initial_best_rss_dbm": _numbers("[N_u] best RSS over transmitters [dBm]"),
        "initial_serving": _indices("[N_u] serving transmitter (UAVs, then BSs)"),
        "initial_coverage": {"type": "number", "minimum": 0, "maximum": 1},
        "n_transmitters": {"type": "integer", "minimum": 1},
        "probing_measurements": {"type": "integer", "minimum": 0},
        "metrics": {
            "type": "object",
            "additionalProperties": {"type": ["number", "null"]},
            "description": "episode_metrics(); null where not finite.",
        },
    },
    "required": [
        "episode",
        "seed",
        "method",
        "city",
        "horizon",
        "users",
        "initial_uavs",
        "initial_best_rss_dbm",
        "initial_serving",
        "initial_coverage",
        "n_transmitters",
        "probing_measurements",
        "metrics",
    ],
    "additionalProperties": False,
}

STEP_SCHEMA: Schema = {
    "$schema": DRAFT,
    "title": "sparsepilot.Step",
    "description": "Decision t (1..T) of an episode, in Algorithm 1's order: the probe before "
    "it, the belief it saw, its action and the state after the move. "
    "Positions local ENU [m].",
    "type": "object",
    "properties": {
        "episode": {"type": "integer", "minimum": 0},
        "seed": {"type": "integer"},
        "t": {"type": "integer", "minimum": 1},
        "action": {
            **_numbers("[3M] in [-1, 1]"),
            "items": {"type": "number", "minimum": -1, "maximum": 1},
        },
        "uavs": _points(3, "[M][x, y, z] [m]"),
        "probed_cells": _indices(
            "probing-grid cells probed before the action, row-major (iy * N_g + ix)"
        ),
        "probed_users": _indices("user indices that reported"),
        "reported_rss_dbm": _numbers("what they reported [dBm]"),
        "reports": {
            "type": "integer",
            "minimum": 0,
            "description": "reports taken in this probe (the users that reported)",
        },
        "distinct_cells": {
            "type": "integer",
            "minimum": 0,
            "description": "cells probed at least once so far",
        },
        "belief": {
            "type": "array",
            "description": "[N_g][N_g][outage, deficiency, "
            "uncertainty], rows along y: the belief "
            "the action saw",
            "items": {
                "type": "array",
                "items": {
                    "type": "array",
                    "items": {"type": "number"},
                    "minItems": 3,
                    "maxItems": 3,
                },
            },
        },
        "best_rss_dbm": _numbers("[N_u] hidden best RSS [dBm]"),
        "serving": _indices("[N_u] serving transmitter (UAVs, then BSs)"),
        "coverage": {
            "type": "number",
            "minimum": 0,
            "maximum": 1,
            "description": "share of the users covered after the move",
        },
        "reward": {"type": "number"},
        "reward_terms": {"type": "object", "additionalProperties": {"type": "number"}},
        "invalid": {"type": "integer", "minimum": 0},
    },
    "required": [
        "episode",
        "seed",
        "t",
        "action",
        "uavs",
        "probed_cells",
        "probed_users",
        "reported_rss_dbm",
        "reports",
        "distinct_cells",
        "belief",
        "best_rss_dbm",
        "serving",
        "coverage",
        "reward",
        "reward_terms",
        "invalid",
    ],
    "additionalProperties": False,
}

# --- Foxglove's schemas, built from their shared parts as Foxglove generates them -------------


def _object(
    title: str | None,
    description: str | None,
    properties: Schema,
    required: list[str] | None = None,
) -> Schema:
    out: Schema = {}
    if title:
        out["title"] = title
    if description:
        out["description"] = description
    out["type"] = "object"
    out["properties"] = properties
    if required is not None:
        out["required"] = required
    return out


def _time(description: str) -> Schema:
    return {
        "type": "object",
        "title": "time",
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
        },
        "description": description,
    }


def _duration(description: str) -> Schema:
    return {
        "type": "object",
        "title": "duration",
        "properties": {
            "sec": {"type": "integer"},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
        },
        "description": description,
    }


def _xyz(title: str, description: str, what: str, axes: str = "xyz") -> Schema:
    return _object(
        title,
        description,
        {a: {"type": "number", "description": f"{a} {what}"} for a in axes},
        list(axes),
    )


def _vector3(description: str) -> Schema:
    return _xyz("foxglove.Vector3", description, "coordinate length")


def _point3() -> Schema:
    return _xyz(
        "foxglove.Point3", "A point representing a position in 3D space", "coordinate position"
    )


def _pose(description: str) -> Schema:
    quaternion = _object(
        "foxglove.Quaternion",
        "Quaternion denoting orientation in 3D space",
        {a: {"type": "number", "description": f"{a} value"} for a in "xyzw"},
        list("xyzw"),
    )
    return _object(
        "foxglove.Pose",
        description,
        {"position": _vector3("Point denoting position in 3D space"), "orientation": quaternion},
        ["position", "orientation"],
    )


def _color(description: str) -> Schema:
    names = {"r": "Red", "g": "Green", "b": "Blue", "a": "Alpha"}
    return _object(
        "foxglove.Color",
        description,
        {
            k: {"type": "number", "description": f"{v} value between 0 and 1"}
            for k, v in names.items()
        },
        list(names),
    )


def _array(items: Schema, description: str) -> Schema:
    return {"type": "array", "items": items, "description": description}


def _enum(title: str, description: str, values: list[tuple[str, int, str]]) -> Schema:
    return {
        "title": title,
        "description": description,
        "oneOf": [
            {"title": name, "const": value, "description": text} for name, value, text in values
        ],
    }


_INDICES = _array(
    {"type": "integer", "minimum": 0},
    "Indices into the `points` and `colors` attribute arrays, which can be used to "
    "avoid duplicating attribute data.\n\nIf omitted or empty, indexing will not "
    "be used. This default behavior is equivalent to specifying [0, 1, ..., N-1] "
    "for the indices (where N is the number of `points` provided).",
)


def _primitives() -> dict[str, tuple[str, Schema]]:
    """SceneEntity's primitive arrays: field -> (description, item schema)."""

    def primitive(name: str, description: str, properties: Schema) -> Schema:
        return _object(f"foxglove.{name}", description, properties, list(properties))

    arrow = primitive(
        "ArrowPrimitive",
        "A primitive representing an arrow",
        {
            "pose": _pose(
                "Position of the arrow's tail and orientation of the arrow. Identity "
                "orientation means the arrow points in the +x direction."
            ),
            "shaft_length": {"type": "number", "description": "Length of the arrow shaft"},
            "shaft_diameter": {"type": "number", "description": "Diameter of the arrow shaft"},
            "head_length": {"type": "number", "description": "Length of the arrow head"},
            "head_diameter": {"type": "number", "description": "Diameter of the arrow head"},
            "color": _color("Color of the arrow"),
        },
    )
    cube = primitive(
        "CubePrimitive",
        "A primitive representing a cube or rectangular prism",
        {
            "pose": _pose("Position of the center of the cube and orientation of the cube"),
            "size": _vector3("Size of the cube along each axis"),
            "color": _color("Color of the cube"),
        },
    )
    sphere = primitive(
        "SpherePrimitive",
        "A primitive representing a sphere or ellipsoid",
        {
            "pose": _pose("Position of the center of the sphere and orientation of the sphere"),
            "size": _vector3("Size (diameter) of the sphere along each axis"),
            "color": _color("Color of the sphere"),
        },
    )
    cylinder = primitive(
        "CylinderPrimitive",
        "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
        {
            "pose": _pose(
                "Position of the center of the cylinder and orientation of the "
                "cylinder. The flat face(s) are perpendicular to the z-axis."
            ),
            "size": _vector3("Size of the cylinder's bounding box"),
            "bottom_scale": {
                "type": "number",
                "description": "0-1, ratio of the diameter of "
                "the cylinder's bottom face (min z) to the bottom of the bounding "
                "box",
            },
            "top_scale": {
                "type": "number",
                "description": "0-1, ratio of the diameter of the "
                "cylinder's top face (max z) to the top of the bounding box",
            },
            "color": _color("Color of the cylinder"),
        },
    )
    line = primitive(
        "LinePrimitive",
        "A primitive representing a series of points connected by lines",
        {
            "type": _enum(
                "foxglove.LineType",
                "Drawing primitive to use for lines",
                [
                    ("LINE_STRIP", 0, "Connected line segments: 0-1, 1-2, ..., (n-1)-n"),
                    ("LINE_LOOP", 1, "Closed polygon: 0-1, 1-2, ..., (n-1)-n, n-0"),
                    ("LINE_LIST", 2, "Individual line segments: 0-1, 2-3, 4-5, ..."),
                ],
            ),
            "pose": _pose("Origin of lines relative to reference frame"),
            "thickness": {"type": "number", "description": "Line thickness"},
            "scale_invariant": {
                "type": "boolean",
                "description": (
                    "Indicates whether `thickness` is a fixed size in screen pixels "
                    "(true), or specified in world coordinates and scales with "
                    "distance from the camera (false)"
                ),
            },
            "points": _array(_point3(), "Points along the line"),
            "color": _color(
                "Solid color to use for the whole line. Ignored if `colors` is non-empty."
            ),
            "colors": _array(
                _color("A color in RGBA format"),
                "Per-point colors (if non-empty, must have the same length as `points`).",
            ),
            "indices": _INDICES,
        },
    )
    triangles = primitive(
        "TriangleListPrimitive",
        "A primitive representing a set of triangles or a surface tiled by triangles",
        {
            "pose": _pose("Origin of triangles relative to reference frame"),
            "points": _array(
                _point3(),
                "Vertices to use for triangles, interpreted as a list "
                "of triples (0-1-2, 3-4-5, ...)",
            ),
            "color": _color(
                "Solid color to use for the whole shape. Ignored if `colors` is non-empty."
            ),
            "colors": _array(
                _color("A color in RGBA format"),
                "Per-vertex colors (if specified, must have the same length as `points`).",
            ),
            "indices": _INDICES,
        },
    )
    text = primitive(
        "TextPrimitive",
        "A primitive representing a text label",
        {
            "pose": _pose(
                "Position of the center of the text box and orientation of the text. "
                "Identity orientation means the text is oriented in the xy-plane and "
                "flows from -x to +x."
            ),
            "billboard": {
                "type": "boolean",
                "description": "Whether the text should respect "
                "`pose.orientation` (false) or always face the camera (true)",
            },
            "font_size": {
                "type": "number",
                "description": "Font size (height of one line of text)",
            },
            "scale_invariant": {
                "type": "boolean",
                "description": (
                    "Indicates whether `font_size` is a fixed size in screen pixels (true), or "
                    "specified in world coordinates and scales with distance from the "
                    "camera (false)"
                ),
            },
            "color": _color("Color of the text"),
            "text": {"type": "string", "description": "Text"},
        },
    )
    model = primitive(
        "ModelPrimitive",
        "A primitive representing a 3D model file loaded from an external URL or embedded data",
        {
            "pose": _pose("Origin of model relative to reference frame"),
            "scale": _vector3("Scale factor to apply to the model along each axis"),
            "color": _color("Solid color to use for the whole model if `override_color` is true."),
            "override_color": {
                "type": "boolean",
                "description": "Whether to use the color "
                "specified in `color` instead of any materials embedded in the "
                "original model.",
            },
            "url": {
                "type": "string",
                "description": "URL pointing to model file. One of `url` "
                "or `data` should be non-empty.",
            },
            "media_type": {
                "type": "string",
                "description": (
                    "[Media type](https://developer.mozilla.org/en-US/docs/Web/HTTP/Basics_of_HTTP/"
                    "MIME_types) of embedded model (e.g. `model/gltf-binary`). Required if "
                    "`data` is "
                    "provided instead of `url`. Overrides the inferred media type if `url` is "
                    "provided."
                ),
            },
            "data": {
                "type": "string",
                "contentEncoding": "base64",
                "description": (
                    "Embedded model. One of `url` or `data` should be non-empty. If `data` is "
                    "non-empty, `media_type` must be set to indicate the type of the data."
                ),
            },
        },
    )
    return {
        "arrows": ("Arrow primitives", arrow),
        "cubes": ("Cube primitives", cube),
        "spheres": ("Sphere primitives", sphere),
        "cylinders": ("Cylinder primitives", cylinder),
        "lines": ("Line primitives", line),
        "triangles": ("Triangle list primitives", triangles),
        "texts": ("Text primitives", text),
        "models": ("Model primitives", model),
    }


def _scene_update() -> Schema:
    deletion = _object(
        "foxglove.SceneEntityDeletion",
        "Command to remove previously published entities",
        {
            "timestamp": _time(
                "Timestamp of the deletion. Only matching entities "
                "earlier than this timestamp will be deleted."
            ),
            "type": _enum(
                "foxglove.SceneEntityDeletionType",
                "Type of deletion action to perform",
                [
                    (
                        "MATCHING_ID",
                        0,
                        "Delete the existing entity on the same topic that has the provided `id`",
                    ),
                    ("ALL", 1, "Delete all existing entities on the same topic"),
                ],
            ),
            "id": {
                "type": "string",
                "description": "Identifier which must match if `type` is `MATCHING_ID`.",
            },
        },
        ["timestamp", "type", "id"],
    )
    pair = _object(
        "foxglove.KeyValuePair",
        "A key with its associated value",
        {
            "key": {"type": "string", "description": "Key"},
            "value": {"type": "string", "description": "Value"},
        },
        ["key", "value"],
    )
    entity_props: Schema = {
        "timestamp": _time("Timestamp of the entity"),
        "frame_id": {"type": "string", "description": "Frame of reference"},
        "id": {
            "type": "string",
            "description": "Identifier for the entity. A entity will "
            "replace any prior entity on the same topic with the same `id`.",
        },
        "lifetime": _duration(
            "Length of time (relative to `timestamp`) after which the entity "
            "should be automatically removed. Zero value indicates the entity "
            "should remain visible until it is replaced or deleted."
        ),
        "frame_locked": {
            "type": "boolean",
            "description": (
                "Whether the entity should keep its location in the fixed frame (false) or follow "
                "the frame specified in `frame_id` as it moves relative to the fixed frame (true)"
            ),
        },
        "metadata": _array(
            pair,
            "Additional user-provided metadata associated with the entity. Keys must be unique.",
        ),
        **{
            field: _array(item, description) for field, (description, item) in _primitives().items()
        },
    }
    entity = _object(
        "foxglove.SceneEntity",
        "A visual element in a 3D scene. An entity may be "
        "composed of multiple primitives which all share the same frame of "
        "reference.",
        entity_props,
        list(entity_props),
    )
    return {
        "title": "foxglove.SceneUpdate",
        "description": "An update to the entities displayed in a 3D scene",
        "$comment": "Generated by https://github.com/foxglove/foxglove-sdk",
        "type": "object",
        "properties": {
            "deletions": _array(deletion, "Scene entities to delete"),
            "entities": _array(entity, "Scene entities to add or replace"),
        },
        "required": ["deletions", "entities"],
    }


def _grid() -> Schema:
    numeric = _enum(
        "foxglove.NumericType",
        "Type of data in the field. Integers are stored using little-endian byte order.",
        [
            ("UNKNOWN", 0, "Unknown numeric type"),
            ("UINT8", 1, "Unsigned 8-bit integer"),
            ("INT8", 2, "Signed 8-bit integer"),
            ("UINT16", 3, "Unsigned 16-bit integer"),
            ("INT16", 4, "Signed 16-bit integer"),
            ("UINT32", 5, "Unsigned 32-bit integer"),
            ("INT32", 6, "Signed 32-bit integer"),
            ("FLOAT32", 7, "32-bit floating-point number"),
            ("FLOAT64", 8, "64-bit floating-point number"),
        ],
    )
    field = _object(
        "foxglove.PackedElementField",
        "A field present within each element in a byte array of packed elements.",
        {
            "name": {"type": "string", "description": "Name of the field"},
            "offset": {
                "type": "integer",
                "minimum": 0,
                "description": "Byte offset from start of data buffer",
            },
            "type": numeric,
        },
        ["name", "offset", "type"],
    )
    properties: Schema = {
        "timestamp": _time("Timestamp of grid"),
        "frame_id": {"type": "string", "description": "Frame of reference"},
        "pose": _pose(
            "Origin of grid's corner relative to frame of reference; grid is "
            "positioned in the x-y plane relative to this origin"
        ),
        "column_count": {"type": "integer", "minimum": 0, "description": "Number of grid columns"},
        "cell_size": _xyz(
            "foxglove.Vector2",
            "Size of single grid cell along x and y axes, relative to `pose`",
            "coordinate length",
            axes="xy",
        ),
        "row_stride": {
            "type": "integer",
            "minimum": 0,
            "description": "Number of bytes between rows in `data`",
        },
        "cell_stride": {
            "type": "integer",
            "minimum": 0,
            "description": "Number of bytes between cells within a row in `data`",
        },
        "fields": _array(
            field,
            "Fields in `data`. `red`, `green`, `blue`, and `alpha` are "
            "optional for customizing the grid's color.",
        ),
        "data": {
            "type": "string",
            "contentEncoding": "base64",
            "description": (
                "Grid cell data, interpreted using `fields`, in row-major (y-major) "
                "order.\nFor the "
                "data element starting at byte offset i, the coordinates of its corner closest to "
                "the origin will be:\n\n- y = i / row_stride * cell_size.y\n- x = (i % row_stride) "
                "/ cell_stride * cell_size.x"
            ),
        },
    }
    return {
        "title": "foxglove.Grid",
        "description": "A 2D grid of data",
        "$comment": "Generated by https://github.com/foxglove/foxglove-sdk",
        "type": "object",
        "properties": properties,
        "required": list(properties),
    }


SCENE_UPDATE_SCHEMA: Schema = _scene_update()
GRID_SCHEMA: Schema = _grid()

#: schema name -> schema
SCHEMAS: dict[str, Schema] = {
    "sparsepilot.Run": RUN_SCHEMA,
    "sparsepilot.Episode": EPISODE_SCHEMA,
    "sparsepilot.Step": STEP_SCHEMA,
    "foxglove.SceneUpdate": SCENE_UPDATE_SCHEMA,
    "foxglove.Grid": GRID_SCHEMA,
}
#: channel -> schema name
TOPIC_SCHEMAS: dict[str, str] = {
    "/run": "sparsepilot.Run",
    "/episode": "sparsepilot.Episode",
    "/step": "sparsepilot.Step",
    "/scene/buildings": "foxglove.SceneUpdate",
    "/scene/network": "foxglove.SceneUpdate",
    "/belief": "foxglove.Grid",
}
