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

import os
from pathlib import Path

import yaml

from ..artifacts import MANIFEST, ArtifactLayout, belief_train_command, run_first
from ..config import Params, default_params_path, params_from_dict, with_profile
from ..errors import ConfigError

__all__ = [
    "DEFAULT",
    "TRAINED",
    "configurations",
    "check_configuration",
    "configuration_params",
    "configuration_layout",
    "require_models",
]

DEFAULT = "default"
#: The models each configuration trains: SparsePilot and its twin trained without reports.
TRAINED = ("sparsepilot", "sparsepilot-noinfo")
_PREFIX = "belief-value-"


def _profiles() -> Path:
    """The profiles' folder, beside the parameters' file."""
    return default_params_path().parent / "profiles"


def _profile(config: str) -> Path:
    return _profiles() / f"{_PREFIX}{config}.yaml"


def configurations() -> tuple[str, ...]:
    """``default``, then every ``belief-value-<name>`` profile's name, sorted."""
    return (
        DEFAULT,
        *sorted(p.stem.removeprefix(_PREFIX) for p in _profiles().glob(f"{_PREFIX}*.yaml")),
    )


def check_configuration(config: str) -> str:
    """``config``, or a :class:`ConfigError` naming the configurations there are."""
    known = configurations()
    if config not in known:
        raise ConfigError(
            f"no belief-value configuration is named {config!r}; the "
            f"configurations: {', '.join(known)} (a new one is a profile "
            f"{_profile(config)})."
        )
    return config


def configuration_params(params: Params, config: str) -> Params:
    """``params`` with the configuration's profile laid over them, key by key, and
    ``sac.seeds`` cut to its first ``belief_value.train_seeds``."""
    check_configuration(config)
    if config != DEFAULT:
        path = _profile(config)
        try:
            overlay = yaml.safe_load(path.read_text(encoding="utf-8"))
        except yaml.YAMLError as exc:
            raise ConfigError(
                f"the belief-value configuration {str(path)!r} is not valid "
                f"YAML: {' '.join(str(exc).split())}"
            ) from None
        params = params_from_dict(with_profile(params.to_dict(), overlay, str(path)))
    return params.replace("sac", seeds=params.sac.seeds[: params.belief_value.train_seeds])


def configuration_layout(main: ArtifactLayout, config: str) -> ArtifactLayout:
    """The configuration's artifact root, created with links to the main root's scenes,
    BS maps and UAV-map memo where it lacks them."""
    layout = main.experiments(f"{_PREFIX}{config}")
    layout.root.mkdir(parents=True, exist_ok=True)
    for name in ("scenes", "radiomaps", "uav-maps"):
        link = layout.root / name
        if not link.exists():
            os.symlink(os.path.relpath(main.root / name, layout.root), link)
    return layout


def require_models(main: ArtifactLayout, config: str, params: Params) -> None:
    """Check that the configuration holds every model it trains (``params``: its own,
    :func:`configuration_params`), else an :class:`~sparsepilot.errors.ArtifactError`
    naming the command that trains them; nothing is created."""
    layout = main.experiments(f"{_PREFIX}{config}")
    for method in TRAINED:
        for seed in params.sac.seeds:
            if not (layout.model(method, seed) / MANIFEST).is_file():
                raise run_first(
                    f"the {config!r} belief-value configuration has no {method} "
                    f"model for seed {seed}",
                    belief_train_command(config),
                )
