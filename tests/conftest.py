"""Shared fixtures. Tests are offline; the shared scenes and OSM extracts are optional."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from sparsepilot.config import Params, load_params

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("SPARSEPILOT_SHARED", REPO.parent / "shared"))


@pytest.fixture(scope="session")
def params() -> Params:
    return load_params()


def shared_path(*parts: str) -> Path:
    """A path under ../shared/, or skip the test when it is absent."""
    path = SHARED.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"shared data not present: {path}")
    return path
