"""The sensing-control loop's environment: ``SparsePilot-v0`` and its parts."""

import gymnasium

from .imperfections import Imperfections

ENV_ID = "SparsePilot-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point="sparsepilot.env.sparsepilot_env:SparsePilotEnv")

__all__ = ["ENV_ID", "Imperfections"]
