"""The experiments' configurations: ``pipeline/profiles/experiment-<name>.yaml`` over the
parameters (:mod:`.profiles`), what each trains and evaluates (its ``experiment`` section),
checked (:mod:`.experiments`).
"""

from __future__ import annotations

from ..config import Params
from ..errors import ConfigError
from ..methods import METHODS as ALL_METHODS
from ..methods import TRAINED
from .profiles import DEFAULT, Family

__all__ = ["DEFAULT", "EXPERIMENTS", "experiment_params", "experiments", "train_command"]

EXPERIMENTS = Family("experiment-", "experiment")


def experiments() -> tuple[str, ...]:
    """``default``, then every ``experiment-<name>`` profile's name, sorted."""
    return EXPERIMENTS.names()


def train_command(name: str) -> str:
    """The command that trains the experiment ``name``'s models."""
    return f"sparsepilot train --experiment {name}"


def experiment_params(params: Params, name: str) -> Params:
    """``params`` with the experiment's profile laid over them and ``sac.seeds`` set to
    ``experiment.seeds``.

    Raises
    ------
    ConfigError
        If no experiment has that name, or it trains a method that trains no model of its
        own, or evaluates an unknown method or a learned one whose model it does not train,
        or is paired (``experiment.versus``) with itself or with no experiment.
    """
    params = EXPERIMENTS.params(params, name)
    x = params.experiment
    wrong = [m for m in x.trained if m not in TRAINED]
    if wrong:
        raise ConfigError(
            f"experiment {name!r}: experiment.trained names {', '.join(map(repr, wrong))}, which "
            f"train no model of their own; the methods that do: {', '.join(TRAINED)}."
        )
    for method in x.methods:
        known = ALL_METHODS.get(method)
        if known is None:
            raise ConfigError(
                f"experiment {name!r}: experiment.methods names {method!r}, no method; "
                f"known: {', '.join(ALL_METHODS)}."
            )
        if known.learned and known.trained_model not in x.trained:
            raise ConfigError(
                f"experiment {name!r}: experiment.methods names {method!r}, which runs "
                f"the {known.trained_model!r} model; add {known.trained_model!r} to "
                f"experiment.trained or leave {method!r} out."
            )
    if x.versus is not None and (x.versus == name or x.versus not in experiments()):
        raise ConfigError(
            f"experiment {name!r}: experiment.versus is {x.versus!r}, which "
            + ("is the experiment itself" if x.versus == name else "names no experiment")
            + f"; name another of {', '.join(e for e in experiments() if e != name)}, or null."
        )
    return params.replace("sac", seeds=x.seeds)
