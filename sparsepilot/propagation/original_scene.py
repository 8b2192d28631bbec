"""Sionna RT on a scene's original XML, traced in our frame.

A scene imported from a Sionna/Mitsuba export (:mod:`sparsepilot.scene.importer`) is
rebuilt by our extrusion and re-centred on its extent: a point of the XML at ``p`` lies
at ``p + shift_m`` in our frame (``shift_m`` = (dx, dy) [m], in the scene artifact's
``inputs.source``). To compare Sionna on the unmodified XML with our maps cell for cell,
the XML is loaded as it is and Sionna is asked for the map of our grid where it lies in
the XML's frame: the transmitter at ``(x - dx, y - dy, z)`` and the measurement plane
centred at ``(-dx, -dy, rx_height_m)``. The maps then come back on our grid, in our
frame, with our scene's indoor mask (:class:`~.sionna_engine.SionnaSolver` computes it
from the geometry it is given, which is ours with the original's XML).

A shift that is not a whole number of cells (Boston's is (33.161, 13.447) m) cannot be
undone by moving the map's cells, hence the shifted plane.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from ..artifacts import json_bytes, sha256_bytes, sha256_file
from ..config import RadioParams
from ..errors import ArtifactError
from .geometry import SceneGeometry
from .sionna_engine import SionnaScenes, SionnaSolver

__all__ = [
    "OriginalScene",
    "ShiftedSionnaScenes",
    "original_geometry",
    "original_scene",
    "original_solver",
]


@dataclass(frozen=True)
class OriginalScene:
    """The original XML an imported scene was built from.

    Attributes
    ----------
    xml
        The scene XML's path, as the import recorded it.
    shift_m
        ``(dx, dy)`` [m] our frame is the XML's shifted by.
    files
        SHA-256 of the XML and of every mesh it references, by path relative to its folder.
    had_ground
        Whether the XML holds a ground mesh of its own (ours always has one).
    """

    xml: str
    shift_m: tuple[float, float]
    files: dict[str, str]
    had_ground: bool

    @property
    def content_hash(self) -> str:
        """One hash of the XML's files and the shift."""
        return sha256_bytes(json_bytes({"files": self.files, "shift_m": list(self.shift_m)}))

    def verify(self) -> None:
        """Check that the XML and its meshes are still the files the scene was imported
        from.

        Raises
        ------
        ArtifactError
            If one is missing or has changed.
        """
        folder = Path(self.xml).parent
        for name, digest in self.files.items():
            path = folder / name
            if not path.is_file():
                raise ArtifactError(
                    f"the original scene's file {str(path)!r} is missing; the scene was "
                    f"imported from {self.xml!r}: put the shared scenes back there, or import "
                    f"the scene again from where they are ('sparsepilot scenes fetch --source "
                    f"scene --scene-dir DIR', then 'sparsepilot scenes build')."
                )
            if sha256_file(path) != digest:
                raise ArtifactError(
                    f"the original scene's file {str(path)!r} has changed since the scene "
                    f"was imported from it; import the scene again ('sparsepilot scenes "
                    f"build')."
                )


def original_scene(source: dict[str, Any]) -> OriginalScene | None:
    """The original XML a scene artifact's ``inputs.source`` records, or None for a scene
    built from OSM (or made otherwise)."""
    if source.get("kind") != "import":
        return None
    dx, dy = (float(v) for v in source.get("shift_m", (0.0, 0.0)))
    return OriginalScene(
        str(source["xml"]),
        (dx, dy),
        dict(source.get("inputs_sha256", {})),
        bool(source.get("had_ground_plane", True)),
    )


def original_geometry(ours: SceneGeometry, original: OriginalScene) -> SceneGeometry:
    """The geometry Sionna is given for the original XML: ours (its indoor mask, its check
    of a transmitter's place) with the XML, and a content hash of both, so that a cached
    map of it changes with either."""
    return replace(
        ours,
        scene_xml=str(Path(original.xml).resolve()),
        content_hash=sha256_bytes(
            json_bytes({"ours": ours.content_hash, "original": original.content_hash})
        ),
    )


class ShiftedSionnaScenes(SionnaScenes):
    """:class:`~.sionna_engine.SionnaScenes` whose maps are of our grid in a scene whose
    frame is ours shifted by ``-shift_m``: see the module's docstring.

    Parameters
    ----------
    shift_m
        ``(dx, dy)`` [m]: a point of the scene's XML at ``p`` is at ``p + shift_m`` in ours.
    """

    xml_hint = "build the geometry with original_geometry from the scene and its original."

    def __init__(self, shift_m: tuple[float, float] = (0.0, 0.0)) -> None:
        super().__init__()
        self.shift_m = (float(shift_m[0]), float(shift_m[1]))

    def __getstate__(self) -> dict[str, Any]:
        return {"shift_m": self.shift_m}

    def __setstate__(self, state: dict[str, Any]) -> None:
        ShiftedSionnaScenes.__init__(self, state["shift_m"])


def original_solver(radio: RadioParams, samples: int, scenes: ShiftedSionnaScenes) -> SionnaSolver:
    """Sionna's paper-mode solver at ``samples`` per transmitter, tracing in ``scenes``
    (the original's, :class:`ShiftedSionnaScenes`); its maps are cached like any Sionna
    map, under the original geometry's hash (:func:`original_geometry`)."""
    return SionnaSolver(replace(radio, samples_per_tx=int(samples)), "paper", scenes=scenes)
