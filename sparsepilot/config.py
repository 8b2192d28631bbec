"""Configuration: ``pipeline/params.yaml`` loaded once into frozen, validated dataclasses.

The YAML file is the single source of truth; the dataclasses carry no defaults of their
own, so a parameter cannot silently differ between the file and the code. Library code
receives the section it needs as an argument and never reads the file itself.

Validation is pydantic's: each section is a frozen pydantic dataclass that forbids unknown
keys, declares its ranges with ``Field`` and its rules between fields in validators. Being
standard dataclasses as well, ``dataclasses.asdict`` and ``dataclasses.replace`` (which
validates again) work on them. Every failure is a one-line :class:`ConfigError` naming the
key, the bad value and what it must be.
"""

from __future__ import annotations

import dataclasses
import datetime
import functools
import math
import re
import typing
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import annotated_types
import yaml
from pydantic import (
    AfterValidator,
    BeforeValidator,
    ConfigDict,
    Field,
    StrictBool,
    TypeAdapter,
    ValidationError,
    model_validator,
)
from pydantic.dataclasses import dataclass
from pydantic.fields import FieldInfo
from pydantic_core import PydanticCustomError

from .errors import ConfigError
from .itu import ITU_PARAMETERS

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
    "StudiesParams",
    "TheoryParams",
    "PerfectInformationParams",
    "BeliefValueParams",
    "ExecutorParams",
    "Params",
    "AntennaPattern",
    "Polarization",
    "default_params_path",
    "profile_path",
    "with_profile",
    "load_params",
    "params_from_dict",
    "apply_overrides",
]

# --- value types ------------------------------------------------------------------------


def _number(value: Any) -> Any:
    if isinstance(value, bool):  # pydantic would read true as 1.0
        raise ValueError("a number")
    return value  # a string such as "3.5e9" (YAML 1.1 reads it so) is parsed by pydantic


def _integer(value: Any) -> Any:
    if isinstance(value, (bool, str)):
        raise ValueError("an integer")
    return value  # 3.0 is 3; 2.5 is refused by pydantic


def _increasing(pair: tuple[float, float]) -> tuple[float, float]:
    if not pair[0] < pair[1]:
        raise ValueError("[low, high] with low < high")
    return pair


def _distinct(values: tuple) -> tuple:
    if len(set(values)) != len(values):
        raise ValueError("a list of distinct entries")
    return values


def _material(name: str) -> str:
    if not name.startswith("itu_"):
        raise ValueError("an ITU-R P.2040 material name such as 'itu_concrete'")
    if name.removeprefix("itu_") not in ITU_PARAMETERS:
        raise ValueError(f"one of itu_{', itu_'.join(ITU_PARAMETERS)}")
    return name


def _overpass_date(value: Any) -> Any:
    """Overpass's ``[date:...]`` form; YAML reads an unquoted date or timestamp as one."""
    if isinstance(value, datetime.datetime):
        if value.tzinfo is not None:
            value = value.astimezone(datetime.UTC).replace(tzinfo=None)
        return value.strftime("%Y-%m-%dT%H:%M:%SZ")
    if isinstance(value, datetime.date):
        return f"{value.isoformat()}T00:00:00Z"
    if value is None:
        return None
    try:
        if datetime.datetime.strptime(value, "%Y-%m-%dT%H:%M:%SZ").strftime(
                "%Y-%m-%dT%H:%M:%SZ") == value:
            return value
    except (TypeError, ValueError):
        pass
    raise ValueError("null or an ISO 8601 UTC time such as '2025-05-28T00:00:00Z'")


def _ent_coef(value: Any) -> str | float:
    """Stable-Baselines3's ``ent_coef``: ``auto``, ``auto_<initial value>`` or a number."""
    if isinstance(value, str) and (value == "auto" or value.startswith("auto_")):
        try:
            initial = 1.0 if value == "auto" else float(value.removeprefix("auto_"))
        except ValueError:
            initial = math.nan
        if math.isfinite(initial) and initial > 0:
            return value
    elif not isinstance(value, bool):
        try:
            number = float(value)  # YAML 1.1 reads 1e-3 as a string
        except (TypeError, ValueError):
            number = math.nan
        if math.isfinite(number) and number > 0:
            return number
    raise ValueError("'auto', 'auto_<initial value>' (e.g. auto_0.1) or a positive number")


Float = Annotated[float, BeforeValidator(_number)]
Int = Annotated[int, BeforeValidator(_integer)]
Positive = Annotated[Float, Field(gt=0)]
NonNegative = Annotated[Float, Field(ge=0)]
PositiveOrNone = Annotated[Float | None, Field(gt=0)]  # None: a default named by its field
Share = Annotated[Float, Field(ge=0, le=1)]
Rate = Annotated[Float, Field(gt=0, le=1)]
Count = Annotated[Int, Field(ge=1)]
Index = Annotated[Int, Field(ge=0)]
Name = Annotated[str, Field(min_length=1)]
Range = Annotated[tuple[Float, Float], AfterValidator(_increasing)]
Material = Annotated[str, AfterValidator(_material)]
AntennaPattern = Literal["tr38901", "iso"]  # the keys of propagation.antenna.PATTERNS
Polarization = Literal["V", "H"]
NonEmpty = annotated_types.MinLen(1)
Names = Annotated[tuple[Name, ...], NonEmpty, AfterValidator(_distinct)]


def _require(condition: bool, name: str, value: Any, requirement: str) -> None:
    """A rule between fields: ``name`` (``section.name`` across sections) must be so."""
    if not condition:
        raise PydanticCustomError("invalid_parameter", "it must be {requirement}",
                                  {"name": name, "value": value, "requirement": requirement})


_CONFIG = ConfigDict(extra="forbid", allow_inf_nan=False)  # frozen: by the decorator


def _section(name: str | None):
    """A frozen pydantic dataclass whose construction (also ``dataclasses.replace``) raises
    a :class:`ConfigError` naming ``name.field``."""

    def make(cls: type) -> type:
        cls = dataclass(cls, frozen=True, config=_CONFIG)
        validate, fields = cls.__init__, [f.name for f in dataclasses.fields(cls)]

        @functools.wraps(validate)
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            try:
                validate(self, *args, **kwargs)
            except ValidationError as exc:
                given = {**dict(zip(fields, args)), **kwargs}
                raise _config_error(exc, {name: given} if name else given,
                                    prefix=(name,) if name else ()) from None

        cls.__init__ = __init__
        return cls

    return make


# --- the sections -----------------------------------------------------------------------


@_section("scene")
class SceneParams:
    """Scene stage: OSM fetch, footprint cleaning, extrusion and import."""

    region_half_size_m: Positive  # [m], the region is [-h, h]^2 in the local ENU frame
    fetch_margin_m: NonNegative  # [m], extra fetch radius beyond the region
    overpass_date: Annotated[str | None, BeforeValidator(_overpass_date)]  # ISO 8601 or None
    level_height_m: Positive  # [m] per building level
    min_footprint_area_m2: Positive  # [m^2]
    min_footprint_width_m: Positive  # [m]
    min_building_height_m: Positive  # [m]
    max_building_height_m: Positive  # [m]
    min_osm_coverage: Rate  # share of the region an OSM file must cover, (0, 1]
    building_material: Material  # ITU-R P.2040 material name
    ground_material: Material  # ITU-R P.2040 material name
    building_thickness_m: Positive  # [m], slab thickness of walls and roofs
    ground_thickness_m: Positive  # [m], slab thickness of the ground
    bs_mast_height_m: Positive  # [m] above the roof a BS site stands on
    bs_ground_mast_height_m: Positive  # [m] above ground where a BS site has no building

    @model_validator(mode="after")
    def _between_fields(self) -> SceneParams:
        _require(self.max_building_height_m > self.min_building_height_m,
                 "max_building_height_m", self.max_building_height_m,
                 f"greater than scene.min_building_height_m = {self.min_building_height_m}")
        _require(self.ground_material != self.building_material, "ground_material",
                 self.ground_material, "another material than scene.building_material (each "
                 "has its own slab thickness)")
        return self

    @property
    def region_bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the service region [m], local ENU."""
        h = self.region_half_size_m
        return (-h, -h, h, h)


@_section("radio")
class RadioParams:
    """Radio twin: carrier, power, antenna, propagation mechanisms and the radio-map grid."""

    carrier_frequency_hz: Annotated[Float, Field(ge=1e8, le=1e11)]  # [Hz]
    tx_power_dbm: Float  # [dBm]
    antenna_pattern: AntennaPattern
    polarization: Polarization
    cell_size_m: Positive  # [m]
    rx_height_m: Positive  # [m] above ground
    rss_clip_dbm: Range  # [dBm]
    max_depth: Annotated[Int, Field(ge=0, le=2)]  # up to a ground and a wall bounce
    samples_per_tx: Count
    los: StrictBool
    specular_reflection: StrictBool
    refraction: StrictBool
    fidelity: Literal["paper", "converged"]
    converged_subsamples: Annotated[Int, Field(ge=1, le=8)]  # per side of a cell
    uav_lattice_xy_m: Positive  # [m]
    uav_lattice_z_m: Positive  # [m]


@_section("coverage")
class CoverageParams:
    threshold_dbm: Float  # [dBm], tau
    target_rss_dbm: Float  # [dBm], r_tar

    @model_validator(mode="after")
    def _between_fields(self) -> CoverageParams:
        _require(self.target_rss_dbm > self.threshold_dbm, "target_rss_dbm",
                 self.target_rss_dbm,
                 f"greater than coverage.threshold_dbm = {self.threshold_dbm}")
        return self


@_section("episode")
class EpisodeParams:
    n_users: Count
    n_uavs: Count
    horizon: Count
    max_dxy_m: Positive  # [m] per step
    max_dz_m: Positive  # [m] per step
    uav_z_range_m: Annotated[tuple[Positive, Positive], AfterValidator(_increasing)]  # [m]
    safety_margin_m: NonNegative  # [m]
    hotspot_share: Share
    n_hotspots: Int  # >= 1, also with no hotspot users (centres are always drawn)
    hotspot_std_m: NonNegative  # [m]
    hotspot_extent_m: NonNegative  # [m]
    initial_depot_radius_m: NonNegative  # [m]
    initial_spread_m: NonNegative  # [m]
    initial_z_m: tuple[Float, Float]  # [m]

    @model_validator(mode="after")
    def _between_fields(self) -> EpisodeParams:
        _require(self.n_hotspots >= 1, "n_hotspots", self.n_hotspots,
                 ">= 1 (episode.hotspot_share: 0 places every user uniformly)")
        (lo, hi), (z0, z1) = self.uav_z_range_m, self.initial_z_m
        _require(lo <= z0 <= z1 <= hi, "initial_z_m", self.initial_z_m,
                 f"[low, high] with low <= high inside episode.uav_z_range_m = [{lo}, {hi}]")
        return self


@_section("probing")
class ProbingParams:
    grid_size: Count
    cells_per_step: Count
    users_per_cell: Count
    ucb_beta: NonNegative
    alpha: Share
    deficiency_max_db: Positive  # [dB]
    epsilon: Share


@_section("belief")
class BeliefParams:
    init: tuple[Share, Share, Rate]  # outage, deficiency, uncertainty
    eta: Rate


@_section("reward")
class RewardParams:
    percentile: Annotated[Int, Field(gt=0, lt=100)]
    w_coverage_gain: NonNegative
    w_percentile_gain: NonNegative
    w_mean_gain: NonNegative
    w_coverage: NonNegative
    w_percentile: NonNegative
    w_load: NonNegative
    w_movement: NonNegative
    w_invalid: NonNegative
    load_users: Literal["all", "covered"]  # env.network.LOAD_USERS


@_section("sac")
class SACParams:
    total_steps: Count
    net_arch: Annotated[tuple[Count, ...], NonEmpty]
    learning_rate: Positive
    batch_size: Count
    buffer_size: Count
    gamma: Rate
    tau: Rate
    ent_coef: Annotated[str | float, BeforeValidator(_ent_coef)]
    train_city: Name
    seeds: Annotated[tuple[Index, ...], NonEmpty, AfterValidator(_distinct)]
    # one trained model per seed, every one evaluated
    checkpoint_every: Count  # [steps] training state saved this often (agents/sac.py)

    @model_validator(mode="after")
    def _between_fields(self) -> SACParams:
        _require(self.buffer_size >= self.batch_size, "buffer_size", self.buffer_size,
                 f">= sac.batch_size = {self.batch_size}")
        return self


@_section("eval")
class EvalParams:
    episodes: Count
    seed: Index
    cities: Names  # evaluated by default (studies with cities of their own aside)


@_section("studies")
class StudiesParams:
    """The points of the studies of SPEC section 7 (and the twin-fidelity study)."""

    horizons: Annotated[tuple[Count, ...], NonEmpty]
    budgets: Annotated[tuple[tuple[Count, Count], ...], NonEmpty]  # (K_c, K_u)
    budget_city: Name
    rss_noise_db: Annotated[tuple[NonNegative, ...], NonEmpty]  # [dB]
    delay_steps: Annotated[tuple[Index, ...], NonEmpty]
    localisation_error: Annotated[tuple[Share, ...], NonEmpty]
    robustness_city: Name
    motivation_cities: Names
    fidelity_samples: Annotated[tuple[Count, ...], NonEmpty]
    fidelity_cities: Names


@_section("theory")
class TheoryParams:
    """The theory study (:mod:`sparsepilot.studies.theory`): Lemma 1, Lemma 2 and Theorem 1
    measured on rollouts of the training city."""

    delta: Annotated[Float, Field(gt=0, lt=1)]  # the bounds' confidence parameter delta


@_section("perfect_information")
class PerfectInformationParams:
    """The perfect-information study (:mod:`sparsepilot.studies.perfect_information`): the
    best blind deployments and the per-episode oracles."""

    train_episodes: Count  # episodes the fixed deployments are optimised on
    train_seed: Index  # their seeds: train_seed + e (never an evaluation episode's)
    lattice_xy_m: PositiveOrNone  # [m] candidates' spacing across; None: radio.uav_lattice_xy_m
    lattice_z_m: PositiveOrNone  # [m] candidates' spacing in altitude; None: radio.uav_lattice_z_m
    exact: StrictBool  # also solve both oracles exactly (an integer program per episode)
    time_limit_s: Positive  # [s] per episode and exact oracle


@_section("belief_value")
class BeliefValueParams:
    """The belief-value study (:mod:`sparsepilot.studies.belief_value`), per configuration."""

    train_seeds: Count  # the first this many of sac.seeds: each configuration's models


@_section("executor")
class ExecutorParams:
    """How the stages run their tasks (:mod:`sparsepilot.executor`); no result depends on
    it, so no stage's DVC parameters, manifest hash or run name includes it."""

    kind: Literal["serial", "processes", "ray"]  # executor.EXECUTORS
    jobs: Count  # local worker processes (kind processes); CPUs of a local Ray cluster
    address: str  # a Ray cluster ("" : $RAY_ADDRESS, else a local one)
    max_retries: Index  # reruns of a task whose worker died


@_section(None)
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
    theory: TheoryParams
    perfect_information: PerfectInformationParams
    belief_value: BeliefValueParams
    executor: ExecutorParams

    @model_validator(mode="after")
    def _between_sections(self) -> Params:
        lo, hi = self.radio.rss_clip_dbm
        for name in ("threshold_dbm", "target_rss_dbm"):
            value = getattr(self.coverage, name)
            _require(lo < value < hi, f"coverage.{name}", value,
                     f"strictly inside radio.rss_clip_dbm = [{lo}, {hi}]")
        return self

    def replace(self, section: str, **changes: Any) -> Params:
        """A copy with some fields of one section changed (validated again)."""
        if section not in _SECTIONS:
            raise ConfigError(f"unknown section {section!r}; known: {', '.join(_SECTIONS)}.")
        data = self.to_dict()
        data[section].update(changes)
        return _validate(data, {f"{section}.{k}": f"replace({section!r}, {k}={v!r})"
                                for k, v in changes.items()})

    def to_dict(self) -> dict[str, Any]:
        """Plain values (tuples, numbers, strings), as the run names hash them."""
        return dataclasses.asdict(self)


_SECTIONS: dict[str, type] = {f: Params.__pydantic_fields__[f].annotation
                              for f in Params.__pydantic_fields__}
_PARAMS = TypeAdapter(Params)

# --- errors -----------------------------------------------------------------------------

_UNKNOWN = {"unexpected_keyword_argument", "extra_forbidden", "invalid_key"}
_KINDS = {"int_type": "an integer", "int_parsing": "an integer", "int_from_float": "an integer",
          "float_type": "a number", "float_parsing": "a number",
          "finite_number": "a finite number", "bool_type": "true or false",
          "bool_parsing": "true or false", "string_type": "a string",
          "string_too_short": "a non-empty string"}
_BOUNDS = {"greater_than", "greater_than_equal", "less_than", "less_than_equal"}
_LISTS = {"tuple_type", "list_type", "too_short", "too_long", "missing"}


def _number_text(x: float) -> str:
    return re.sub(r"e\+?0*", "e", f"{x:g}")


def _interval(metadata: list) -> str:
    """``in [0, 1]``, ``> 0``... from a type's ``Field`` bounds."""
    bounds: dict[str, float] = {}
    for item in metadata:
        for m in item.metadata if isinstance(item, FieldInfo) else [item]:
            for kind in (annotated_types.Gt, annotated_types.Ge, annotated_types.Lt,
                         annotated_types.Le):
                if isinstance(m, kind):
                    bounds[kind.__name__.lower()] = getattr(m, kind.__name__.lower())
    low = ("gt", bounds["gt"]) if "gt" in bounds else ("ge", bounds.get("ge"))
    high = ("lt", bounds["lt"]) if "lt" in bounds else ("le", bounds.get("le"))
    if low[1] is not None and high[1] is not None:
        return (f"in {'(' if low[0] == 'gt' else '['}{_number_text(low[1])}, "
                f"{_number_text(high[1])}{')' if high[0] == 'lt' else ']'}")
    op, bound = low if low[1] is not None else high
    return f"{ {'gt': '>', 'ge': '>=', 'lt': '<', 'le': '<='}[op]} {_number_text(bound)}"


def _type_at(section: str, name: str, path: tuple) -> tuple[Any, list]:
    """The annotation and its metadata of ``section.name`` and, down ``path``, an entry."""
    field = _SECTIONS[section].__pydantic_fields__[name]
    annotation, metadata = field.annotation, list(field.metadata)
    for index in path:
        args = typing.get_args(annotation)
        item = args[0] if len(args) == 2 and args[1] is Ellipsis else args[index]
        annotation, metadata = (item.__origin__, list(item.__metadata__)) \
            if typing.get_origin(item) is Annotated else (item, [])
    return annotation, metadata


def _list_text(annotation: Any) -> str:
    args = typing.get_args(annotation)
    if args and args[-1] is not Ellipsis:
        return f"a list of {len(args)} entries"
    return "a non-empty list"


def _lookup(data: Any, keys: list[str]) -> Any:
    for key in keys:
        if not isinstance(data, Mapping) or key not in data:
            return dataclasses.MISSING
        data = data[key]
    return data


def _config_error(exc: ValidationError, data: Any, origin: Mapping[str, str] | None = None,
                  prefix: tuple = ()) -> ConfigError:
    """One line for the first of pydantic's errors: unknown and missing keys first."""
    origin = origin or {}
    errors = [{**e, "loc": prefix + tuple(e["loc"])} for e in exc.errors()]
    for depth, what in ((1, "section"), (2, "parameter")):
        for e in errors:
            if len(e["loc"]) == 1 == depth and e["type"] == "dataclass_type":
                return ConfigError(f"section {e['loc'][0]!r} must be a mapping, got "
                                   f"{e['input']!r}.")
        for kinds in (_UNKNOWN, {"missing"}):
            keys = [".".join(map(str, e["loc"])) for e in errors
                    if len(e["loc"]) == depth and e["type"] in kinds]
            keys = [k for k in keys if k.rpartition(".")[0] == keys[0].rpartition(".")[0]]
            if not keys:
                continue
            where = origin.get(keys[0], "params.yaml")
            if kinds is _UNKNOWN:
                known = list(_SECTIONS) if depth == 1 else [
                    f"{keys[0].partition('.')[0]}.{n}"
                    for n in _SECTIONS[keys[0].partition(".")[0]].__pydantic_fields__]
                return ConfigError(f"unknown {what}(s) {', '.join(keys)} in {where}; "
                                   f"known: {', '.join(known)}.")
            return ConfigError(f"missing {what}(s) {', '.join(keys)} in {where}.")
    e = errors[0]
    loc, kind, ctx = e["loc"], e["type"], e.get("ctx", {})
    if len(loc) < 2 and kind != "invalid_parameter":
        return ConfigError(f"{'.'.join(map(str, loc)) or 'params.yaml'}: {e['msg']}. "
                           f"Fix it in params.yaml.")
    path: tuple = ()
    if kind == "invalid_parameter":
        key = ctx["name"] if "." in ctx["name"] else f"{loc[0]}.{ctx['name']}"
        requirement = ctx["requirement"]
    else:
        key, path = f"{loc[0]}.{loc[1]}", loc[2:]
        if kind in _LISTS and (path or kind != "missing"):
            path = path[:-1] if kind == "missing" else path
            requirement = _list_text(_type_at(loc[0], loc[1], path)[0])
        elif kind in _BOUNDS:
            requirement = _interval(_type_at(loc[0], loc[1], path)[1])
        elif kind == "value_error":
            requirement = str(ctx["error"])
        elif kind == "literal_error":
            requirement = "one of " + ctx["expected"].replace(" or ", ", ")
        else:
            requirement = _KINDS.get(kind, e["msg"])
    value = _lookup(data, key.split("."))
    if value is dataclasses.MISSING:
        value = ctx.get("value", e["input"])
    fix = f"Fix it in {origin[key]}." if key in origin else \
        "Fix it in params.yaml or on the command line."
    if path:
        return ConfigError(f"{key} = {value!r} is invalid: entry "
                           f"{''.join(f'[{i}]' for i in path)} = {e['input']!r} must be "
                           f"{requirement}. {fix}")
    return ConfigError(f"{key} = {value!r} is invalid: it must be {requirement}. {fix}")


# --- loading ----------------------------------------------------------------------------


def _validate(data: Mapping[str, Any], origin: Mapping[str, str] | None = None) -> Params:
    """``data`` as :class:`Params`; ``origin`` says where a key's value came from when not
    from params.yaml (an override, a profile)."""
    try:
        return _PARAMS.validate_python(data)
    except ValidationError as exc:
        raise _config_error(exc, data, origin) from None


def params_from_dict(data: Mapping[str, Any]) -> Params:
    """Validate a parsed ``params.yaml`` mapping into :class:`Params`."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"params.yaml must hold a mapping of sections, "
                          f"got {type(data).__name__}.")
    return _validate(data)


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
            raise ConfigError(f"override {item!r} must look like section.name=value, "
                              f"e.g. scene.fetch_margin_m=200.")
        if section not in _SECTIONS:
            raise ConfigError(f"override {item!r}: unknown section {section!r}; known: "
                              f"{', '.join(_SECTIONS)}.")
        try:
            data[section][name] = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ConfigError(f"override {item!r}: the value is not valid YAML "
                              f"({str(exc).splitlines()[0]}).") from None
        origin[f"{section}.{name}"] = f"the override {item!r}"
    return _validate(data, origin)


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
    if profile is not None and not isinstance(profile, Mapping):
        raise ConfigError(f"profile {where}: must hold a mapping of sections, "
                          f"got {type(profile).__name__}.")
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
    if not isinstance(data, Mapping):
        raise ConfigError(f"params file {str(path)!r} must hold a mapping of sections, "
                          f"got {type(data).__name__}.")
    origin = {}
    if profile is not None:
        where = profile_path(profile)
        overlay = _read_yaml(where, "profile", "pass a name of pipeline/profiles/ (quick, "
                             "full) or a path.")
        data = with_profile(data, overlay, str(where))
        origin = {f"{s}.{k}": f"the profile {str(where)!r}"
                  for s, values in (overlay or {}).items() for k in values}
    return _validate(data, origin)
