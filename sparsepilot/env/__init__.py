"""The sensing-control loop's environment: ``SparsePilot-v0`` and its parts.

``gymnasium.make(ENV_ID, scene=..., params=..., ...)`` takes the keyword arguments of
:class:`~sparsepilot.env.sparsepilot_env.SparsePilotEnv` and returns it under Gymnasium's
default wrappers (the passive API checker and order enforcing), which change no
observation, reward or random draw. An episode ends itself (``terminated``) after
``episode.horizon`` decisions, so no time limit is registered. The privileged state that
evaluation reads (``hidden_state``, ``network_view()``, ``belief_map``, ``users``) is
reached through ``env.unwrapped``.
"""

import gymnasium

from .imperfections import Imperfections

ENV_ID = "SparsePilot-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point="sparsepilot.env.sparsepilot_env:SparsePilotEnv")

__all__ = ["ENV_ID", "Imperfections"]
