"""SparsePilot: an open reproduction toolkit for belief-guided UAV network planning."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("sparsepilot")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
