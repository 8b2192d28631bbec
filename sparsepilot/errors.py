"""The toolkit's error hierarchy.

Every error a user can cause is a subclass of :class:`SparsePilotError`, itself a
:class:`ValueError`, and its message names the bad value and the way to fix it. The CLI
turns these into a one-line message and a non-zero exit; anything else is a bug.
"""


class SparsePilotError(ValueError):
    """Base class of every user-facing error of the toolkit."""


class ConfigError(SparsePilotError):
    """A parameter file or a parameter value is invalid."""


class CityError(SparsePilotError):
    """An unknown city, an unsafe city name, or an inconsistent place definition."""


class OSMError(SparsePilotError):
    """OpenStreetMap data cannot be obtained or read."""


class OSMUnavailableError(OSMError):
    """No network access to Overpass and no local OSM file for the requested place."""


class OSMFileError(OSMError):
    """A local OSM file is missing, empty, truncated, malformed, or does not cover the region."""


class NoBuildingsError(OSMError):
    """The requested area holds no usable building."""


class SceneError(SparsePilotError):
    """A scene cannot be built, imported or read."""


class SceneImportError(SceneError):
    """A Mitsuba/Sionna scene XML or one of its meshes cannot be imported."""


class RadioMapError(SparsePilotError):
    """A radio map cannot be computed: bad transmitter, grid, scene or parameters."""


class ArtifactError(SparsePilotError):
    """An artifact is missing, corrupted, or stale."""


class TaskFailedError(SparsePilotError):
    """A stage's task could not finish: its worker died more often than it is retried."""
