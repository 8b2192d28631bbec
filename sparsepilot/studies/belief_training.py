"""The belief-value study's trainings: one configuration's SparsePilot and its twin trained
without reports (``sparsepilot train --belief-config NAME``).

A model already trained on the same inputs, in the configuration's root or in the main
one's ``models/``, is kept or linked rather than trained again; the others are trained on
the executor, each with its manifest (its training's seconds among them). The evaluation
is a study of its own (:mod:`.belief_value`), so that a change to it retrains nothing.
"""

from __future__ import annotations

import pandas as pd

from ..artifacts import ArtifactLayout
from ..config import Params
from ..executor import Executor
from .belief_configs import TRAINED, configuration_layout, configuration_params
from .profile_training import train_missing
from .result import StudyResult

__all__ = ["train_configuration"]


def train_configuration(
    params: Params, main: ArtifactLayout, executor: Executor, config: str
) -> StudyResult:
    """Train what the configuration ``config`` lacks of :data:`~.belief_configs.TRAINED`,
    in ``sac.train_city`` for ``sac.total_steps``, into its
    ``experiments/belief-value-<config>/models/``.

    Parameters
    ----------
    params
        The parameters the configuration's profile is laid over
        (:func:`~.belief_configs.configuration_params`).
    main
        The main artifact root (its scenes, BS maps, and models to reuse).

    Returns
    -------
    StudyResult
        The models folder and one table: per method and seed, whether it was trained
        (and in how many minutes), linked from the main root, or already there.
    """
    params = configuration_params(params, config)
    layout = configuration_layout(main, config)
    rows = train_missing(params, main, layout, TRAINED, executor)
    table = pd.DataFrame(rows, columns=["method", "seed", "model"])
    caption = (
        f"Belief value ({config}): the models, {params.sac.total_steps} steps in "
        f"{params.sac.train_city} ({executor.kind})"
    )
    return StudyResult(f"belief-value-{config}", layout.root / "models", ((caption, table),))
