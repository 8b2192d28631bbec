"""The belief-value study's configurations: each a profile over the parameters, with its
own models and tables.

A configuration ``<name>`` is ``pipeline/profiles/belief-value-<name>.yaml`` (also usable
alone as ``--profile belief-value-<name>``); ``default`` has no overrides. It trains
SparsePilot and its no-information twin (:data:`TRAINED`) for the first
``belief_value.train_seeds`` seeds of ``sac.seeds``, into the artifact root of its own,
``experiments/belief-value-<name>/``, which shares the main root's scenes, BS maps and
UAV-map memo (all content-addressed).
"""

from __future__ import annotations

from ..artifacts import ArtifactLayout, belief_train_command
from ..config import Params
from .profiles import DEFAULT, Family

__all__ = [
    "DEFAULT",
    "TRAINED",
    "configurations",
    "check_configuration",
    "configuration_params",
    "configuration_layout",
    "require_models",
]

#: The models each configuration trains: SparsePilot and its twin trained without reports.
TRAINED = ("sparsepilot", "sparsepilot-noinfo")
BELIEF_VALUE = Family("belief-value-", "belief-value configuration")


def configurations() -> tuple[str, ...]:
    """``default``, then every ``belief-value-<name>`` profile's name, sorted."""
    return BELIEF_VALUE.names()


def check_configuration(config: str) -> str:
    """``config``, or a :class:`ConfigError` naming the configurations there are."""
    return BELIEF_VALUE.check(config)


def configuration_params(params: Params, config: str) -> Params:
    """``params`` with the configuration's profile laid over them, key by key, and
    ``sac.seeds`` cut to its first ``belief_value.train_seeds``."""
    params = BELIEF_VALUE.params(params, config)
    return params.replace("sac", seeds=params.sac.seeds[: params.belief_value.train_seeds])


def configuration_layout(main: ArtifactLayout, config: str) -> ArtifactLayout:
    """The configuration's artifact root, created with links to the main root's scenes,
    BS maps and UAV-map memo where it lacks them."""
    return BELIEF_VALUE.layout(main, config)


def require_models(main: ArtifactLayout, config: str, params: Params) -> None:
    """Check that the configuration holds every model it trains (``params``: its own,
    :func:`configuration_params`), else an :class:`~sparsepilot.errors.ArtifactError`
    naming the command that trains them; nothing is created."""
    BELIEF_VALUE.require_models(
        main, config, TRAINED, params.sac.seeds, belief_train_command(config)
    )
