"""Reading ``params.yaml``, laying a profile over it and applying ``--set`` overrides.

The YAML file is the single source of truth; library code receives the section it needs
as an argument and never reads the file itself. Every failure is a one-line
:class:`ConfigError` that names where to fix it: the file, the profile or the override.
"""

from __future__ import annotations

from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from ..errors import ConfigError
from .schema import SECTIONS, Params, validate_params

__all__ = [
    "default_params_path",
    "pipeline_file",
    "profile_path",
    "with_profile",
    "load_params",
    "params_from_dict",
    "apply_overrides",
]


def params_from_dict(data: Mapping[str, Any]) -> Params:
    """Validate a parsed ``params.yaml`` mapping into :class:`Params`."""
    if not isinstance(data, Mapping):
        raise ConfigError(
            f"params.yaml must hold a mapping of sections, got {type(data).__name__}."
        )
    return validate_params(data)


def apply_overrides(params: Params, overrides: list[str]) -> Params:
    """Apply ``section.name=value`` overrides (values parsed as YAML) to ``params``, all at
    once: rules between fields see every override."""
    if not overrides:
        return params
    data, origin = params.to_dict(), {}
    for item in overrides:
        key, sep, text = item.partition("=")
        section, dot, name = key.strip().partition(".")
        if not sep or not dot or not name:
            raise ConfigError(
                f"override {item!r} must look like section.name=value, "
                f"e.g. scene.fetch_margin_m=200."
            )
        if section not in SECTIONS:
            raise ConfigError(
                f"override {item!r}: unknown section {section!r}; known: {', '.join(SECTIONS)}."
            )
        try:
            data[section][name] = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ConfigError(
                f"override {item!r}: the value is not valid YAML ({str(exc).splitlines()[0]})."
            ) from None
        origin[f"{section}.{name}"] = f"the override {item!r}"
    return validate_params(data, origin)


def default_params_path() -> Path:
    """The ``params.yaml`` an installed toolkit uses when none is given.

    In a source checkout this is the repository's ``pipeline/params.yaml``; a built wheel
    carries a copy of it.
    """
    return pipeline_file("params.yaml")


def pipeline_file(name: str) -> Path:
    """``pipeline/<name>`` of a source checkout, else the copy a built wheel carries
    (``sparsepilot/_pipeline/<name>``); ``name`` may hold a folder (``profiles/quick.yaml``)."""
    checkout = Path(__file__).resolve().parents[2] / "pipeline" / name
    if checkout.is_file():
        return checkout
    return Path(str(resources.files("sparsepilot") / "_pipeline" / name))


def _read_yaml(path: Path, what: str, hint: str) -> Any:
    if not path.is_file():
        raise ConfigError(f"{what} {str(path)!r} does not exist; {hint}")
    try:
        return yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ConfigError(f"{what} {str(path)!r} is not valid YAML: {exc}") from exc


def profile_path(profile: str | Path) -> Path:
    """A profile by name (``quick``: ``pipeline/profiles/quick.yaml``) or by path."""
    text = str(profile)
    if text.endswith((".yaml", ".yml")) or "/" in text:
        return Path(text)
    return pipeline_file(f"profiles/{text}.yaml")


def with_profile(
    data: Mapping[str, Any], profile: Mapping[str, Any] | None, where: str
) -> dict[str, Any]:
    """``params.yaml`` data with a profile's sections laid over it, key by key."""
    merged = {k: dict(v) if isinstance(v, Mapping) else v for k, v in data.items()}
    if profile is not None and not isinstance(profile, Mapping):
        raise ConfigError(
            f"profile {where}: must hold a mapping of sections, got {type(profile).__name__}."
        )
    for section, values in (profile or {}).items():
        if section not in merged:
            raise ConfigError(
                f"profile {where}: unknown section {section!r}; known: {', '.join(merged)}."
            )
        if not isinstance(values, Mapping):
            raise ConfigError(f"profile {where}: section {section!r} must be a mapping.")
        unknown = sorted(set(values) - set(merged[section]))
        if unknown:
            raise ConfigError(
                f"profile {where}: unknown parameter(s) "
                f"{', '.join(f'{section}.{u}' for u in unknown)}."
            )
        merged[section].update(values)
    return merged


def load_params(path: str | Path | None = None, profile: str | Path | None = None) -> Params:
    """Load and validate ``params.yaml``, optionally with a profile over it.

    Parameters
    ----------
    path
        The YAML file; ``None`` uses :func:`default_params_path`.
    profile
        A profile name or YAML file (:func:`profile_path`) whose sections override some
        parameters, e.g. the quick profile's short training; ``None``: the paper's settings.
    """
    path = Path(path) if path is not None else default_params_path()
    data = _read_yaml(
        path,
        "params file",
        "pass --params PATH or run from the repository root (pipeline/params.yaml).",
    )
    if not isinstance(data, Mapping):
        raise ConfigError(
            f"params file {str(path)!r} must hold a mapping of sections, got {type(data).__name__}."
        )
    origin = {}
    if profile is not None:
        where = profile_path(profile)
        overlay = _read_yaml(
            where, "profile", "pass a name of pipeline/profiles/ (quick, full) or a path."
        )
        data = with_profile(data, overlay, str(where))
        origin = {
            f"{s}.{k}": f"the profile {str(where)!r}"
            for s, values in (overlay or {}).items()
            for k in values
        }
    return validate_params(data, origin)
