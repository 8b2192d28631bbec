"""Configuration: ``pipeline/params.yaml`` loaded once into frozen, validated dataclasses.

- :mod:`.schema`: the sections (:class:`Params` and one dataclass per section), their
  ranges and their rules between fields;
- :mod:`.messages`: pydantic's validation errors as one-line :class:`ConfigError` messages
  naming the key, the bad value, what it must be and where to fix it;
- :mod:`.loading`: reading ``params.yaml``, profiles and ``section.name=value`` overrides.
"""

from __future__ import annotations

from .loading import (
    apply_overrides,
    default_params_path,
    load_params,
    params_from_dict,
    pipeline_file,
    profile_path,
    with_profile,
)
from .schema import (
    AntennaPattern,
    BeliefParams,
    BeliefValueParams,
    CoverageParams,
    EpisodeParams,
    EvalParams,
    ExecutorParams,
    Params,
    PerfectInformationParams,
    Polarization,
    ProbingParams,
    RadioParams,
    RewardParams,
    SACParams,
    SceneParams,
    StudiesParams,
    TheoryParams,
    TwinParityParams,
)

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
    "default_params_path",
    "pipeline_file",
    "profile_path",
    "with_profile",
    "load_params",
    "params_from_dict",
    "apply_overrides",
]
