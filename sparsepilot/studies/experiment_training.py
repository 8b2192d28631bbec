"""An experiment's trainings (``sparsepilot train --experiment NAME``): what it lacks of
``experiment.trained``, for each seed of ``experiment.seeds``, into its own root
(:mod:`.experiment_configs`); a model already trained on the same inputs is kept or linked.
The evaluation is a study of its own (:mod:`.experiments`), so that a change to it retrains
nothing.
"""

from __future__ import annotations

import pandas as pd

from ..artifacts import ArtifactLayout
from ..config import Params
from ..executor import Executor
from .experiment_configs import EXPERIMENTS, experiment_params
from .profile_training import train_missing
from .result import StudyResult

__all__ = ["train_experiment"]


def train_experiment(
    params: Params, main: ArtifactLayout, executor: Executor, name: str
) -> StudyResult:
    """Train what the experiment ``name`` lacks of ``experiment.trained``, into its root.

    Returns
    -------
    StudyResult
        The models folder and one table: per method and seed, whether it was trained (and
        in how many minutes), linked from the main root, or already there.
    """
    params = experiment_params(params, name)
    layout = EXPERIMENTS.layout(main, name)
    rows = train_missing(params, main, layout, params.experiment.trained, executor)
    table = pd.DataFrame(rows, columns=["method", "seed", "model"])
    caption = (
        f"Experiment {name}: the models, {params.sac.total_steps} steps in "
        f"{params.sac.train_city} ({executor.kind})"
    )
    return StudyResult(f"experiment-{name}", layout.root / "models", ((caption, table),))
