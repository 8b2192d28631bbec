"""Configuration: ``pipeline/params.yaml`` loaded once into frozen, validated dataclasses.

The YAML file is the single source of truth; the dataclasses carry no defaults of their
own, so a parameter cannot silently differ between the file and the code. Library code
receives the section it needs as an argument and never reads the file itself.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import yaml

from .errors import ConfigError

__all__ = [
    "SceneParams",
    "RadioParams",
    "CoverageParams",
    "EpisodeParams",
    "ProbingParams",
    "BeliefParams",
    "RewardParams",
    "SACParams",
    "EvalParams",
    "Params",
    "default_params_path",
    "load_params",
    "params_from_dict",
    "apply_overrides",
]


def _check(condition: bool, section: str, name: str, value: Any, requirement: str) -> None:
    if not condition:
        raise ConfigError(
            f"{section}.{name} = {value!r} is invalid: it must be {requirement}. "
            f"Fix it in params.yaml or on the command line."
        )


@dataclass(frozen=True)
class SceneParams:
    """Scene stage: OSM fetch, footprint cleaning, extrusion and import."""

    region_half_size_m: float  # [m], the region is [-h, h]^2 in the local ENU frame
    fetch_margin_m: float  # [m], extra fetch radius beyond the region
    overpass_date: str | None  # ISO 8601 date pinning Overpass queries, or None
    level_height_m: float  # [m] per building level
    min_footprint_area_m2: float  # [m^2]
    min_footprint_width_m: float  # [m]
    min_building_height_m: float  # [m]
    max_building_height_m: float  # [m]
    min_osm_coverage: float  # share of the region an OSM file must cover, (0, 1]
    building_material: str  # ITU-R P.2040 material name
    ground_material: str  # ITU-R P.2040 material name
    building_thickness_m: float  # [m], slab thickness of walls and roofs
    ground_thickness_m: float  # [m], slab thickness of the ground
    bs_mast_height_m: float  # [m] above the roof a BS site stands on
    bs_ground_mast_height_m: float  # [m] above ground where a BS site has no building

    def __post_init__(self) -> None:
        s = "scene"
        for name in ("region_half_size_m", "level_height_m", "min_footprint_area_m2",
                     "min_footprint_width_m", "min_building_height_m", "max_building_height_m",
                     "building_thickness_m", "ground_thickness_m", "bs_mast_height_m",
                     "bs_ground_mast_height_m"):
            value = getattr(self, name)
            _check(math.isfinite(value) and value > 0, s, name, value, "a positive number")
        _check(self.fetch_margin_m >= 0, s, "fetch_margin_m", self.fetch_margin_m, ">= 0")
        _check(self.max_building_height_m > self.min_building_height_m, s,
               "max_building_height_m", self.max_building_height_m,
               "greater than min_building_height_m")
        _check(0 < self.min_osm_coverage <= 1, s, "min_osm_coverage", self.min_osm_coverage,
               "in (0, 1]")
        for name in ("building_material", "ground_material"):
            value = getattr(self, name)
            _check(value.startswith("itu_"), s, name, value,
                   "an ITU-R P.2040 material name such as 'itu_concrete'")
        from .propagation.materials import ITU_PARAMETERS

        for name in ("building_material", "ground_material"):
            value = getattr(self, name)
            _check(value.removeprefix("itu_") in ITU_PARAMETERS, s, name, value,
                   f"one of itu_{', itu_'.join(ITU_PARAMETERS)}")
        _check(self.ground_material != self.building_material, s, "ground_material",
               self.ground_material, "another material than scene.building_material (each "
               "has its own slab thickness)")

    @property
    def region_bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the service region [m], local ENU."""
        h = self.region_half_size_m
        return (-h, -h, h, h)


@dataclass(frozen=True)
class RadioParams:
    """Radio twin: carrier, power, antenna, propagation mechanisms and the radio-map grid."""

    carrier_frequency_hz: float  # [Hz]
    tx_power_dbm: float  # [dBm]
    antenna_pattern: Literal["tr38901", "iso"]
    polarization: Literal["V", "H"]
    cell_size_m: float  # [m]
    rx_height_m: float  # [m] above ground
    rss_clip_dbm: tuple[float, float]  # [dBm]
    max_depth: int
    samples_per_tx: int
    los: bool
    specular_reflection: bool
    refraction: bool
    fidelity: Literal["paper", "converged"]
    converged_subsamples: int  # per side of a cell
    uav_lattice_xy_m: float  # [m]
    uav_lattice_z_m: float  # [m]

    def __post_init__(self) -> None:
        s = "radio"
        for name in ("uav_lattice_xy_m", "uav_lattice_z_m"):
            _check(getattr(self, name) > 0, s, name, getattr(self, name), "positive")
        _check(1 <= self.converged_subsamples <= 8, s, "converged_subsamples",
               self.converged_subsamples, "between 1 and 8")
        _check(1e8 <= self.carrier_frequency_hz <= 1e11, s, "carrier_frequency_hz",
               self.carrier_frequency_hz, "between 1e8 and 1e11 Hz")
        _check(self.cell_size_m > 0, s, "cell_size_m", self.cell_size_m, "positive")
        _check(self.rx_height_m > 0, s, "rx_height_m", self.rx_height_m, "positive")
        lo, hi = self.rss_clip_dbm
        _check(lo < hi, s, "rss_clip_dbm", self.rss_clip_dbm, "[low, high] with low < high")
        _check(0 <= self.max_depth <= 5, s, "max_depth", self.max_depth, "between 0 and 5")
        _check(self.samples_per_tx >= 1, s, "samples_per_tx", self.samples_per_tx, ">= 1")


@dataclass(frozen=True)
class CoverageParams:
    threshold_dbm: float  # [dBm], tau
    target_rss_dbm: float  # [dBm], r_tar


@dataclass(frozen=True)
class EpisodeParams:
    n_users: int
    n_uavs: int
    horizon: int
    max_dxy_m: float  # [m] per step
    max_dz_m: float  # [m] per step
    uav_z_range_m: tuple[float, float]  # [m]
    safety_margin_m: float  # [m]
    hotspot_share: float
    n_hotspots: int
    hotspot_std_m: float  # [m]
    hotspot_extent_m: float  # [m]
    initial_depot_radius_m: float  # [m]
    initial_spread_m: float  # [m]
    initial_z_m: tuple[float, float]  # [m]

    def __post_init__(self) -> None:
        s = "episode"
        for name in ("n_users", "n_uavs", "horizon"):
            _check(getattr(self, name) >= 1, s, name, getattr(self, name), ">= 1")
        lo, hi = self.uav_z_range_m
        _check(0 < lo < hi, s, "uav_z_range_m", self.uav_z_range_m, "[low, high], 0 < low < high")
        _check(0 <= self.hotspot_share <= 1, s, "hotspot_share", self.hotspot_share, "in [0, 1]")
        z0, z1 = self.initial_z_m
        _check(lo <= z0 <= z1 <= hi, s, "initial_z_m", self.initial_z_m,
               "[low, high] inside uav_z_range_m")


@dataclass(frozen=True)
class ProbingParams:
    grid_size: int
    cells_per_step: int
    users_per_cell: int
    ucb_beta: float
    alpha: float
    deficiency_max_db: float  # [dB]
    epsilon: float

    def __post_init__(self) -> None:
        s = "probing"
        for name in ("grid_size", "cells_per_step", "users_per_cell"):
            _check(getattr(self, name) >= 1, s, name, getattr(self, name), ">= 1")
        _check(0 <= self.alpha <= 1, s, "alpha", self.alpha, "in [0, 1]")
        _check(0 <= self.epsilon <= 1, s, "epsilon", self.epsilon, "in [0, 1]")
        _check(self.deficiency_max_db > 0, s, "deficiency_max_db", self.deficiency_max_db,
               "positive")


@dataclass(frozen=True)
class BeliefParams:
    init: tuple[float, float, float]  # outage, deficiency, uncertainty
    eta: float

    def __post_init__(self) -> None:
        _check(0 < self.eta <= 1, "belief", "eta", self.eta, "in (0, 1]")


@dataclass(frozen=True)
class RewardParams:
    percentile: int
    w_coverage_gain: float
    w_percentile_gain: float
    w_mean_gain: float
    w_coverage: float
    w_percentile: float
    w_load: float
    w_movement: float
    w_invalid: float
    load_users: str

    def __post_init__(self) -> None:
        _check(0 < self.percentile < 100, "reward", "percentile", self.percentile, "in (0, 100)")
        _check(self.load_users in ("all", "covered"), "reward", "load_users", self.load_users,
               "one of all, covered")


@dataclass(frozen=True)
class SACParams:
    total_steps: int
    net_arch: tuple[int, ...]
    learning_rate: float
    batch_size: int
    buffer_size: int
    gamma: float
    tau: float
    ent_coef: str | float
    train_city: str
    seeds: tuple[int, ...]  # one trained model per seed, every one evaluated

    def __post_init__(self) -> None:
        s = "sac"
        _check(self.total_steps >= 1, s, "total_steps", self.total_steps, ">= 1")
        _check(len(self.seeds) >= 1 and len(set(self.seeds)) == len(self.seeds)
               and all(x >= 0 for x in self.seeds), s, "seeds", list(self.seeds),
               "at least one seed, distinct, each >= 0")
        _check(0 < self.gamma <= 1, s, "gamma", self.gamma, "in (0, 1]")
        _check(0 < self.tau <= 1, s, "tau", self.tau, "in (0, 1]")


@dataclass(frozen=True)
class EvalParams:
    episodes: int
    seed: int
    cities: tuple[str, ...]  # evaluated by default (studies with cities of their own aside)

    def __post_init__(self) -> None:
        _check(self.episodes >= 1, "eval", "episodes", self.episodes, ">= 1")
        _check(len(self.cities) >= 1, "eval", "cities", self.cities, "at least one city")


@dataclass(frozen=True)
class StudiesParams:
    """The points of the studies of SPEC section 7 (and the twin-fidelity study)."""

    horizons: tuple[int, ...]
    budgets: tuple[tuple[int, int], ...]  # (K_c, K_u)
    budget_city: str
    rss_noise_db: tuple[float, ...]  # [dB]
    delay_steps: tuple[int, ...]
    localisation_error: tuple[float, ...]
    robustness_city: str
    motivation_cities: tuple[str, ...]
    fidelity_samples: tuple[int, ...]
    fidelity_cities: tuple[str, ...]

    def __post_init__(self) -> None:
        s = "studies"
        _check(all(t >= 1 for t in self.horizons), s, "horizons", self.horizons, "all >= 1")
        _check(all(len(b) == 2 and min(b) >= 1 for b in self.budgets), s, "budgets",
               self.budgets, "[K_c, K_u] pairs, each >= 1")
        _check(all(x >= 0 for x in self.rss_noise_db), s, "rss_noise_db", self.rss_noise_db,
               "all >= 0")
        _check(all(x >= 0 for x in self.delay_steps), s, "delay_steps", self.delay_steps,
               "all >= 0")
        _check(all(0 <= x <= 1 for x in self.localisation_error), s, "localisation_error",
               self.localisation_error, "all in [0, 1]")
        _check(all(n >= 1 for n in self.fidelity_samples), s, "fidelity_samples",
               self.fidelity_samples, "all >= 1")


@dataclass(frozen=True)
class Params:
    """All parameters of the pipeline, one attribute per ``params.yaml`` section."""

    scene: SceneParams
    radio: RadioParams
    coverage: CoverageParams
    episode: EpisodeParams
    probing: ProbingParams
    belief: BeliefParams
    reward: RewardParams
    sac: SACParams
    eval: EvalParams
    studies: StudiesParams

    def replace(self, section: str, **changes: Any) -> Params:
        """A copy with some fields of one section changed (validated again)."""
        current = getattr(self, section)
        updated = _section_from_dict(type(current), {**dataclasses.asdict(current), **changes},
                                     section)
        return dataclasses.replace(self, **{section: updated})

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _coerce(value: Any, annotation: Any, where: str) -> Any:
    """Convert a YAML value to the annotated type, or raise a ConfigError naming it."""
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin is typing.Union or origin is types.UnionType:
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in (a for a in args if a is not type(None)):
            try:
                return _coerce(value, arg, where)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(errors[0])
    if origin is Literal:
        if value not in args:
            raise ConfigError(f"{where} = {value!r} is invalid: it must be one of "
                              f"{', '.join(map(repr, args))}. Fix it in params.yaml.")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where} = {value!r} is invalid: it must be a list. "
                              f"Fix it in params.yaml.")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], where) for v in value)
        if len(value) != len(args):
            raise ConfigError(f"{where} = {value!r} is invalid: it must have {len(args)} "
                              f"entries. Fix it in params.yaml.")
        return tuple(_coerce(v, a, where) for v, a in zip(value, args))
    if annotation is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} = {value!r} is invalid: it must be true or false.")
        return value
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or int(value) != value:
            raise ConfigError(f"{where} = {value!r} is invalid: it must be an integer.")
        return int(value)
    if annotation is float:
        if isinstance(value, str):
            try:
                value = float(value)  # YAML 1.1 reads "3.5e9" without a dot as a string
            except ValueError:
                pass
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} = {value!r} is invalid: it must be a number.")
        return float(value)
    if annotation is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} = {value!r} is invalid: it must be a string.")
        return value
    raise TypeError(f"unsupported annotation {annotation!r} for {where}")


def _check_keys(data: Mapping[str, Any], names: list[str], what: str, prefix: str) -> None:
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise ConfigError(f"unknown {what}(s) {', '.join(prefix + u for u in unknown)} in "
                          f"params.yaml; known: {', '.join(prefix + n for n in names)}.")
    missing = [n for n in names if n not in data]
    if missing:
        raise ConfigError(f"missing {what}(s) {', '.join(prefix + m for m in missing)} in "
                          f"params.yaml.")


def _section_from_dict(cls: type, data: Mapping[str, Any], section: str) -> Any:
    if not isinstance(data, Mapping):
        raise ConfigError(f"section '{section}' must be a mapping, got {data!r}.")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    _check_keys(data, names, "parameter", f"{section}.")
    values = {n: _coerce(data[n], hints[n], f"{section}.{n}") for n in names}
    return cls(**values)


def params_from_dict(data: Mapping[str, Any]) -> Params:
    """Validate a parsed ``params.yaml`` mapping into :class:`Params`."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"params.yaml must hold a mapping of sections, "
                          f"got {type(data).__name__}.")
    hints = typing.get_type_hints(Params)
    sections = [f.name for f in dataclasses.fields(Params)]
    _check_keys(data, sections, "section", "")
    return Params(**{s: _section_from_dict(hints[s], data[s], s) for s in sections})


def apply_overrides(params: Params, overrides: list[str]) -> Params:
    """Apply ``section.name=value`` overrides (values parsed as YAML) to ``params``."""
    for item in overrides:
        key, sep, text = item.partition("=")
        section, dot, name = key.strip().partition(".")
        if not sep or not dot or not name:
            raise ConfigError(f"override {item!r} must look like section.name=value, "
                              f"e.g. scene.fetch_margin_m=200.")
        if section not in {f.name for f in dataclasses.fields(Params)}:
            raise ConfigError(f"override {item!r}: unknown section {section!r}.")
        params = params.replace(section, **{name: yaml.safe_load(text)})
    return params


def default_params_path() -> Path:
    """The ``params.yaml`` an installed toolkit uses when none is given.

    In a source checkout this is the repository's ``pipeline/params.yaml``; a built wheel
    carries a copy of it.
    """
    return _pipeline_file("params.yaml")


def _pipeline_file(name: str) -> Path:
    checkout = Path(__file__).resolve().parents[1] / "pipeline" / name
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
    return _pipeline_file(f"profiles/{text}.yaml")


def with_profile(data: Mapping[str, Any], profile: Mapping[str, Any] | None,
                 where: str) -> dict[str, Any]:
    """``params.yaml`` data with a profile's sections laid over it, key by key."""
    merged = {k: dict(v) if isinstance(v, Mapping) else v for k, v in data.items()}
    for section, values in (profile or {}).items():
        if section not in merged:
            raise ConfigError(f"profile {where}: unknown section {section!r}; known: "
                              f"{', '.join(merged)}.")
        if not isinstance(values, Mapping):
            raise ConfigError(f"profile {where}: section {section!r} must be a mapping.")
        unknown = sorted(set(values) - set(merged[section]))
        if unknown:
            raise ConfigError(f"profile {where}: unknown parameter(s) "
                              f"{', '.join(f'{section}.{u}' for u in unknown)}.")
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
    data = _read_yaml(path, "params file", "pass --params PATH or run from the repository "
                      "root (pipeline/params.yaml).")
    if profile is not None:
        where = profile_path(profile)
        data = with_profile(data, _read_yaml(where, "profile", "pass a name of "
                                             "pipeline/profiles/ (quick, full) or a path."),
                            str(where))
    return params_from_dict(data)
