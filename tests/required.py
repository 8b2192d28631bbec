"""Skips that CI turns into failures.

A plain ``python -m pytest`` skips, saying why, the tests whose inputs a machine may lack
(Sionna RT's LLVM backend, the shared scenes and OSM extracts, DVC). ``.ci/run`` sets
``SPARSEPILOT_REQUIRE_ALL=1``: there a broken install step or a missing data set fails
the run instead of passing it by skipping.
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType

import pytest

REQUIRE_ALL = os.environ.get("SPARSEPILOT_REQUIRE_ALL", "") not in ("", "0")


def skip_or_fail(reason: str) -> None:
    """Skip the test with ``reason``, or fail it where everything is required."""
    if REQUIRE_ALL:
        pytest.fail(f"required under SPARSEPILOT_REQUIRE_ALL=1, but {reason}")
    pytest.skip(reason)


def require_module(name: str) -> ModuleType:
    """``import name``, or skip (fail where everything is required) if it is missing."""
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        skip_or_fail(f"{name} cannot be imported: {exc}")
        raise  # unreachable: skip_or_fail raises
