"""The sections of ``params.yaml`` as frozen, validated dataclasses, and their rules.

Each section is a frozen pydantic dataclass that forbids unknown keys, declares its ranges
with ``Field`` and its rules between fields in validators. The dataclasses carry no
defaults of their own, so a parameter cannot silently differ between the file and the
code. Being standard dataclasses as well, ``dataclasses.asdict`` and
``dataclasses.replace`` (which validates again) work on them. Every failure, constructing
a section directly included, is a one-line :class:`ConfigError` (:mod:`.messages`).
"""

from __future__ import annotations

import dataclasses
import datetime
import functools
import math
import typing
from collections.abc import Callable, Mapping
from typing import Annotated, Any, Literal, TypeVar

import annotated_types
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
from pydantic_core import PydanticCustomError

from ..errors import ConfigError
from ..itu import ITU_PARAMETERS
from .messages import config_error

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
    "TwinParityParams",
    "ExecutorParams",
    "Params",
    "AntennaPattern",
    "Polarization",
    "SECTIONS",
    "validate_params",
]

_T = TypeVar("_T")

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
        if (
            datetime.datetime.strptime(value, "%Y-%m-%dT%H:%M:%SZ").strftime("%Y-%m-%dT%H:%M:%SZ")
            == value
        ):
            return value
    except (TypeError, ValueError):
        pass
    raise ValueError("null or an ISO 8601 UTC time such as '2025-05-28T00:00:00Z'")


def _target_entropy(value: Any) -> str | float:
    """Stable-Baselines3's ``target_entropy``: ``auto`` or a number."""
    if value == "auto":
        return value
    if not isinstance(value, bool):
        try:
            return float(value)
        except (TypeError, ValueError):
            pass
    raise ValueError("'auto' or a number")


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
        raise PydanticCustomError(
            "invalid_parameter",
            "it must be {requirement}",
            {"name": name, "value": value, "requirement": requirement},
        )


_CONFIG = ConfigDict(extra="forbid", allow_inf_nan=False)  # frozen: by the decorator


@typing.dataclass_transform(frozen_default=True)
def _section(name: str | None) -> Callable[[type[_T]], type[_T]]:
    """A frozen pydantic dataclass whose construction (also ``dataclasses.replace``) raises
    a :class:`ConfigError` naming ``name.field`` (``None``: :class:`Params`, whose fields
    are the sections)."""

    def make(cls: type[_T]) -> type[_T]:
        made = dataclass(cls, frozen=True, config=_CONFIG)
        validate, fields = made.__init__, [f.name for f in dataclasses.fields(made)]

        @functools.wraps(validate)
        def __init__(self: Any, *args: Any, **kwargs: Any) -> None:
            try:
                validate(self, *args, **kwargs)
            except ValidationError as exc:
                given = {**dict(zip(fields, args)), **kwargs}
                raise config_error(
                    exc, {name: given} if name else given, SECTIONS, prefix=(name,) if name else ()
                ) from None

        # setattr: a deliberate replacement of a method, which type checkers refuse to assign
        setattr(made, "__init__", __init__)  # noqa: B010
        return typing.cast("type[_T]", made)

    return make


# --- the sections -----------------------------------------------------------------------


@_section("scene")
class SceneParams:
    """Scene stage: OSM fetch, footprint cleaning, extrusion and import."""

    region_half_size_m: Positive  # [m] the service region is [-h, h]^2 in the local ENU frame
    fetch_margin_m: NonNegative  # [m] extra fetch radius beyond the region
    overpass_date: Annotated[str | None, BeforeValidator(_overpass_date)]
    # ISO 8601 UTC time the Overpass queries are pinned to; None: today
    level_height_m: Positive  # [m] per building level
    min_footprint_area_m2: Positive  # [m^2] smaller footprints are slivers and dropped
    min_footprint_width_m: Positive  # [m] thinner footprints are slivers and dropped
    min_building_height_m: Positive  # [m] flatter parts are not buildings
    max_building_height_m: Positive  # [m] a taller height tag or mesh is an error
    min_osm_coverage: Rate  # [1] share of the region an OSM file must cover, (0, 1]
    building_material: Material  # ITU-R P.2040 material name of every building
    ground_material: Material  # ITU-R P.2040 material name of the ground
    building_thickness_m: Positive  # [m] slab thickness of walls and roofs
    ground_thickness_m: Positive  # [m] slab thickness of the ground
    bs_mast_height_m: Positive  # [m] BS antenna above the roof a BS site stands on
    bs_ground_mast_height_m: Positive  # [m] BS antenna above ground where a site has no building
    surfaces: Literal["original", "extruded"]
    # what an imported scene's radio engines trace: the XML's own surfaces, or the extrusion
    original_max_ground_m: NonNegative
    # [m] original surfaces only where 90 % of the XML's buildings stand at most this above z = 0

    @model_validator(mode="after")
    def _between_fields(self) -> SceneParams:
        _require(
            self.max_building_height_m > self.min_building_height_m,
            "max_building_height_m",
            self.max_building_height_m,
            f"greater than scene.min_building_height_m = {self.min_building_height_m}",
        )
        _require(
            self.ground_material != self.building_material,
            "ground_material",
            self.ground_material,
            "another material than scene.building_material (each has its own slab thickness)",
        )
        return self

    @property
    def region_bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the service region [m], local ENU."""
        h = self.region_half_size_m
        return (-h, -h, h, h)


@_section("radio")
class RadioParams:
    """Radio twin: carrier, power, antenna, propagation mechanisms and the radio-map grid."""

    carrier_frequency_hz: Annotated[Float, Field(ge=1e8, le=1e11)]  # [Hz] in [1e8, 1e11]
    tx_power_dbm: Float  # [dBm] of every transmitter, BS and UAV alike
    antenna_pattern: AntennaPattern  # every transmitter's antenna element
    polarization: Polarization  # of every antenna, vertical or horizontal
    cell_size_m: Positive  # [m] side of a radio-map cell
    rx_height_m: Positive  # [m] above ground, of the ground users
    rss_clip_dbm: Range  # [dBm] [low, high] every RSS is clipped to
    max_depth: Annotated[Int, Field(ge=0, le=2)]  # [interactions] per path: a ground, a wall
    samples_per_tx: Count  # [rays] Monte-Carlo samples per transmitter (fidelity paper)
    los: StrictBool  # line-of-sight paths computed
    specular_reflection: StrictBool  # specular reflections computed
    refraction: StrictBool  # refraction through walls computed
    fidelity: Literal["paper", "converged"]  # the paper's Monte-Carlo estimator or converged
    converged_subsamples: Annotated[Int, Field(ge=1, le=8)]  # [points] per side of a cell
    uav_lattice_xy_m: Positive  # [m] UAV maps are computed at positions quantised to this
    uav_lattice_z_m: Positive  # [m] ... and in altitude to this


@_section("coverage")
class CoverageParams:
    """Coverage: when a user is covered, and the RSS aimed at."""

    threshold_dbm: Float  # [dBm] tau: a user is covered at this RSS or above
    target_rss_dbm: Float  # [dBm] r_tar: the RSS the percentile reward aims at

    @model_validator(mode="after")
    def _between_fields(self) -> CoverageParams:
        _require(
            self.target_rss_dbm > self.threshold_dbm,
            "target_rss_dbm",
            self.target_rss_dbm,
            f"greater than coverage.threshold_dbm = {self.threshold_dbm}",
        )
        return self


@_section("episode")
class EpisodeParams:
    """An episode: its users and UAVs, their moves, and where both start."""

    n_users: Count  # [users] on the ground
    n_uavs: Count  # [UAVs] flying base stations
    horizon: Count  # [steps] T
    max_dxy_m: Positive  # [m] a UAV's move per step along each horizontal axis
    max_dz_m: Positive  # [m] a UAV's move per step in altitude
    uav_z_range_m: Annotated[tuple[Positive, Positive], AfterValidator(_increasing)]
    # [m] [low, high] altitude of a UAV
    safety_margin_m: NonNegative  # [m] a UAV lower than this above a roof is invalid
    hotspot_share: Share  # [1] share of users in hotspots, the rest uniform
    n_hotspots: Int  # >= 1, also with no hotspot users (centres are always drawn)
    hotspot_std_m: NonNegative  # [m] standard deviation of a hotspot's users about its centre
    hotspot_extent_m: NonNegative  # [m] hotspot centres lie within |x|, |y| <= this
    initial_depot_radius_m: NonNegative  # [m] the UAVs start around a depot this far out
    initial_spread_m: NonNegative  # [m] ... within this radius of it
    initial_z_m: tuple[Float, Float]  # [m] [low, high] starting altitude, in uav_z_range_m
    layout_seeds: Annotated[tuple[Index, ...], NonEmpty] | None
    # an episode's users and start are those of one of these seeds (the pool, drawn from
    # by the episode's generator); None: a fresh layout every episode

    @model_validator(mode="after")
    def _between_fields(self) -> EpisodeParams:
        _require(
            self.n_hotspots >= 1,
            "n_hotspots",
            self.n_hotspots,
            ">= 1 (episode.hotspot_share: 0 places every user uniformly)",
        )
        (lo, hi), (z0, z1) = self.uav_z_range_m, self.initial_z_m
        _require(
            lo <= z0 <= z1 <= hi,
            "initial_z_m",
            self.initial_z_m,
            f"[low, high] with low <= high inside episode.uav_z_range_m = [{lo}, {hi}]",
        )
        return self


@_section("probing")
class ProbingParams:
    """Probing: the grid of cells, the budget per step and the choice of cells."""

    grid_size: Count  # [cells] N_g per side of the region
    cells_per_step: Count  # [cells] K_c probed per step
    users_per_cell: Count  # [users] K_u measured per probed cell
    ucb_beta: NonNegative  # [1] exploration weight beta of a cell's UCB score
    alpha: Share  # [1] weight of outage against deficiency in a cell's badness
    deficiency_max_db: Positive  # [dB] D_max: a shortfall below tau this deep counts fully
    epsilon: Share  # [1] probability of a random cell (epsilon-greedy) at test time


@_section("belief")
class BeliefParams:
    """The belief map: its initial value and its update."""

    init: tuple[Share, Share, Rate]  # [1] initial outage, deficiency, uncertainty of a cell
    eta: Rate  # [1] update rate of a probed cell (1: replacement)


@_section("reward")
class RewardParams:
    """The reward's percentile and the weights of its terms (:mod:`sparsepilot.env.reward`)."""

    percentile: Annotated[Int, Field(gt=0, lt=100)]  # [%] k of the k-th RSS percentile
    w_coverage_gain: NonNegative  # [1] w_c, on the coverage ratio's change
    w_percentile_gain: NonNegative  # [1/dB] w_p, on the percentile's change
    w_mean_gain: NonNegative  # [1/dB] w_mu, on the mean RSS's change
    w_coverage: NonNegative  # [1] w_C, on the coverage ratio
    w_percentile: NonNegative  # [1/dB] w_P, on the percentile above target_rss_dbm
    w_load: NonNegative  # [1] w_L, on the load variance over serving transmitters
    w_movement: NonNegative  # [1] w_M, on the movement cost
    w_invalid: NonNegative  # [1] w_I, per invalid placement
    load_users: Literal["all", "covered"]  # users a load counts (env.network.LOAD_USERS)
    load_unit: Literal["users", "share"]
    # a load l_j as a count of users, or as a share of the N_u users (L_t then in 1, not users^2)


@_section("sac")
class SACParams:
    """SAC training (Stable-Baselines3) and the models trained."""

    total_steps: Count  # [steps] of training per model
    net_arch: Annotated[tuple[Count, ...], NonEmpty]  # [units] per hidden layer
    learning_rate: Positive  # [1] of the Adam optimisers
    batch_size: Count  # [transitions] per gradient step
    buffer_size: Count  # [transitions] the replay buffer holds
    gamma: Rate  # [1] discount factor
    tau: Rate  # [1] target networks' soft-update rate
    ent_coef: Annotated[str | float, BeforeValidator(_ent_coef)]  # 'auto[_x]' or a number
    target_entropy: Annotated[str | float, BeforeValidator(_target_entropy)]
    # the entropy ent_coef auto tunes towards: 'auto' (-dim of the action) or a number
    action: Literal["displacement", "target", "residual"]
    # what a learned policy's action is: a displacement (the paper's), a target position, or
    # a target's offset from the fixed deployment, flown towards at up to the limits
    # (agents/actions.py)
    action_gain: Annotated[Float, Field(ge=1.0)]
    # [1] a learned policy's action is multiplied by this, then clipped to [-1, 1]
    features: Literal["flat", "cnn"]
    # how the policy reads its observation: an MLP on the whole vector (the paper's) or the
    # belief map through a small CNN first (agents/features.py)
    residual_reach_m: tuple[Positive, Positive, NonNegative]
    # [m] (x, y, z) a residual action of 1 moves the target this far from the fixed
    # deployment; a vertical reach of 0 holds each UAV at the deployment's altitude
    warm_start: Literal["none", "fixed"]
    # behaviour cloning from the best fixed deployment before SAC (agents/warm_start.py)
    warm_start_episodes: Count  # [episodes] the fixed deployment is flown for its demonstrations
    warm_start_steps: Count  # [gradient steps] of the actor's cloning
    train_city: Name  # the city the models are trained in
    seeds: Annotated[tuple[Index, ...], NonEmpty, AfterValidator(_distinct)]
    # one trained model per seed, every one evaluated
    checkpoint_every: Count  # [steps] training state saved this often (agents/sac.py)

    @model_validator(mode="after")
    def _between_fields(self) -> SACParams:
        _require(
            self.buffer_size >= self.batch_size,
            "buffer_size",
            self.buffer_size,
            f">= sac.batch_size = {self.batch_size}",
        )
        return self


@_section("tuned")
class TunedParams:
    """The ``sparsepilot-tuned`` method: SparsePilot trained and flown with these SAC settings
    in place of ``sac``'s, the rest of ``sac`` unchanged (docs/experiments.md: the
    experiment that chose them)."""

    action: Literal["displacement", "target", "residual"]  # its sac.action
    warm_start: Literal["none", "fixed"]  # its sac.warm_start
    ent_coef: Annotated[str | float, BeforeValidator(_ent_coef)]  # its sac.ent_coef
    residual_reach_m: tuple[Positive, Positive, NonNegative]  # [m] its sac.residual_reach_m


@_section("eval")
class EvalParams:
    """Evaluation: its episodes and cities."""

    episodes: Count  # [episodes] per city and method
    seed: Index  # episode e uses seed + e
    cities: Names  # evaluated by default (studies with cities of their own aside)


@_section("studies")
class StudiesParams:
    """The points of the evaluation studies (the paper's Sec. V) and the twin-fidelity
    study."""

    horizons: Annotated[tuple[Count, ...], NonEmpty]  # [steps] horizons T evaluated
    budgets: Annotated[tuple[tuple[Count, Count], ...], NonEmpty]  # [cells, users] (K_c, K_u)
    budget_city: Name  # the city of the budget study
    rss_noise_db: Annotated[tuple[NonNegative, ...], NonEmpty]  # [dB] std. dev. of probe noise
    delay_steps: Annotated[tuple[Index, ...], NonEmpty]  # [steps] probe report delays
    localisation_error: Annotated[tuple[Share, ...], NonEmpty]
    # [1] shares of probes reported in a neighbouring cell
    robustness_city: Name  # the city of the robustness studies (noise, delay, localisation)
    motivation_cities: Names  # the cities of the motivation study
    fidelity_samples: Annotated[tuple[Count, ...], NonEmpty]  # [rays] paper-mode samples_per_tx
    fidelity_cities: Names  # the cities of the twin-fidelity study


@_section("theory")
class TheoryParams:
    """The theory study (:mod:`sparsepilot.studies.theory`): Lemma 1, Lemma 2 and Theorem 1
    measured on rollouts of the training city."""

    delta: Annotated[Float, Field(gt=0, lt=1)]  # [1] the bounds' confidence parameter delta


@_section("perfect_information")
class PerfectInformationParams:
    """The perfect-information study (:mod:`sparsepilot.studies.perfect_information`): the
    best blind deployments and the per-episode oracles."""

    train_episodes: Count  # [episodes] the fixed deployments are optimised on
    train_seed: Index  # their seeds: train_seed + e (never an evaluation episode's)
    lattice_xy_m: PositiveOrNone  # [m] candidates' spacing across; None: radio.uav_lattice_xy_m
    lattice_z_m: PositiveOrNone  # [m] candidates' spacing in altitude; None: radio.uav_lattice_z_m
    exact: StrictBool  # also solve both oracles exactly (an integer program per episode)
    time_limit_s: Positive  # [s] per episode and exact oracle


@_section("planning")
class PlanningParams:
    """The non-learned planners (:mod:`sparsepilot.planning`): the fitted blind deployments
    and the belief-guided planner."""

    ring_radii_m: Annotated[tuple[Positive, ...], NonEmpty]  # [m] the ring's radii tried
    ring_z_m: Annotated[tuple[Positive, ...], NonEmpty]  # [m] the ring's altitudes tried
    ring_fit_episodes: Count  # [episodes] the first this many training episodes fit the ring
    support_m: Positive  # [m] spacing of the outdoor points the planner's coverage is counted at
    particles: Count  # [1] particles of the planner's posterior over the hotspot centres


@_section("belief_value")
class BeliefValueParams:
    """The belief-value study (:mod:`sparsepilot.studies.belief_value`), per configuration."""

    train_seeds: Count  # [models] the first this many of sac.seeds: each configuration's models


@_section("experiment")
class ExperimentParams:
    """An experiment (:mod:`sparsepilot.studies.experiments`): what it trains and evaluates."""

    seeds: Annotated[tuple[Index, ...], NonEmpty, AfterValidator(_distinct)]
    # training seeds of every model it trains (its sac.seeds)
    trained: Annotated[tuple[Name, ...], AfterValidator(_distinct)]
    # the methods it trains (``sparsepilot train --method`` names)
    methods: Names  # the methods it evaluates, trained or baselines
    cities: Names | None  # where it evaluates; None: eval.cities
    versus: Name | None
    # the experiment this one changes, paired with it in experiments-summary; None: default only


@_section("twin_parity")
class TwinParityParams:
    """The twin-parity study (:mod:`sparsepilot.studies.twin_parity`): our engine's UAV maps
    against Sionna RT's on the original scene XML."""

    cities: Names  # each imported from an original Sionna scene (pipeline/cities.yaml)
    positions_per_city: Count  # [positions] UAV transmitters drawn per city
    seed: Index  # the positions' random seed (with the city's name)
    z_range_m: Annotated[tuple[Positive, Positive], AfterValidator(_increasing)]
    # [m] [low, high] altitude the positions are drawn in
    roof_clearance_m: NonNegative  # [m] a position over a footprint is at least this above it
    paper_samples: Annotated[tuple[Count, ...], NonEmpty, AfterValidator(_distinct)]
    # [rays] per transmitter, paper mode: ours and Sionna's at each
    paper_seeds: Annotated[Int, Field(ge=2)]  # [maps] Sionna's seeds per paper sample count
    reference_samples: Count  # [rays] per Sionna map of the converged-mode reference
    reference_seeds: Annotated[Int, Field(ge=2)]  # [maps] the reference is their mean
    coverage_target_pp: Positive  # [pp] converged coverage within this of the reference's
    reach_target_pp: Positive  # [pp] paper-mode reach within this of Sionna's seed mean
    agreement_margin_pp: NonNegative
    # [pp] converged decision agreement at least Sionna's self-agreement minus this


@_section("executor")
class ExecutorParams:
    """How the stages run their tasks (:mod:`sparsepilot.executor`); no result depends on
    it, so no stage's DVC parameters, manifest hash or run name includes it."""

    kind: Literal["serial", "processes", "ray"]  # executor.EXECUTORS
    jobs: Count  # [processes] local workers (kind processes); a local Ray cluster's CPUs
    address: str  # a Ray cluster ("" : $RAY_ADDRESS, else a local one)
    max_retries: Index  # [reruns] of a task whose worker died


@_section(None)
class Params:
    """All parameters of the pipeline, one attribute per ``params.yaml`` section."""

    scene: SceneParams  # the scene stage
    radio: RadioParams  # the radio twin
    coverage: CoverageParams  # coverage threshold and target
    episode: EpisodeParams  # users, UAVs and their moves
    probing: ProbingParams  # probing budget and strategy
    belief: BeliefParams  # the belief map
    reward: RewardParams  # the reward's terms
    sac: SACParams  # SAC training
    tuned: TunedParams  # the SAC settings of sparsepilot-tuned
    eval: EvalParams  # evaluation episodes and cities
    studies: StudiesParams  # the evaluation studies' points
    theory: TheoryParams  # the theory study
    perfect_information: PerfectInformationParams  # the perfect-information study
    planning: PlanningParams  # the non-learned planners
    belief_value: BeliefValueParams  # the belief-value study
    experiment: ExperimentParams  # an experiment's trainings and evaluation
    twin_parity: TwinParityParams  # the twin-parity study
    executor: ExecutorParams  # how stages run their tasks (no result depends on it)

    @model_validator(mode="after")
    def _between_sections(self) -> Params:
        lo, hi = self.radio.rss_clip_dbm
        for name in ("threshold_dbm", "target_rss_dbm"):
            value = getattr(self.coverage, name)
            _require(
                lo < value < hi,
                f"coverage.{name}",
                value,
                f"strictly inside radio.rss_clip_dbm = [{lo}, {hi}]",
            )
        return self

    def replace(self, section: str, **changes: Any) -> Params:
        """A copy with some fields of one section changed (validated again)."""
        if section not in SECTIONS:
            raise ConfigError(f"unknown section {section!r}; known: {', '.join(SECTIONS)}.")
        data = self.to_dict()
        data[section].update(changes)
        return validate_params(
            data, {f"{section}.{k}": f"replace({section!r}, {k}={v!r})" for k, v in changes.items()}
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain values (tuples, numbers, strings), as the run names hash them."""
        return dataclasses.asdict(self)


#: Every section's dataclass by its name, in ``params.yaml``'s order.
SECTIONS: dict[str, type] = typing.get_type_hints(Params)
_PARAMS = TypeAdapter(Params)


def validate_params(data: Mapping[str, Any], origin: Mapping[str, str] | None = None) -> Params:
    """``data`` (a mapping of sections) as :class:`Params`, or a :class:`ConfigError`;
    ``origin`` says where a ``section.name`` value came from when not from params.yaml (an
    override, a profile)."""
    try:
        return _PARAMS.validate_python(data)
    except ValidationError as exc:
        raise config_error(exc, data, SECTIONS, origin) from None
