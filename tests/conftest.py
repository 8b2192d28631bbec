"""Shared fixtures. Tests are offline and write their own small inputs."""

from __future__ import annotations

import pytest

from sparsepilot.config import Params, load_params


@pytest.fixture(scope="session")
def params() -> Params:
    return load_params()

