"""The paper's figures (its Sec. V), each made from artifacts alone.

Every figure function has the signature ``make_<name>(artifacts, out_dir) -> list[Path]``:
it reads ``artifacts/`` (eval episodes, training curves, episode logs, the radio-map cache),
never trains or evaluates, writes ``<out_dir>/<name>.pdf`` and ``.png`` and returns their
paths; a missing input raises :class:`~sparsepilot.errors.ArtifactError` naming the command
that makes it. :data:`FIGURES` lists them in the paper's order, then ours (the twin's
parity with Sionna RT, the experiments).

Each plotted figure is drawn by its module's ``draw_<name>(artifacts, ...) -> Figure`` (the
same inputs, no file written), which ``make_<name>`` saves: what a figure shows can be read
back from its artists. The probing table is the eval stage's own Markdown and LaTeX, copied.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from .belief_value import make_belief_value
from .budget import make_budget
from .cross_city import make_cross_city
from .experiments import make_experiments
from .fairness import make_fairness
from .fidelity import make_fidelity
from .horizon import make_horizon
from .motivation import make_motivation
from .probing_table import make_probing_table
from .robustness import make_robustness
from .rss_maps import make_rss_maps
from .theory import make_theory
from .training import make_training
from .twin_parity import make_twin_parity

__all__ = [
    "FIGURES",
    "make_rss_maps",
    "make_motivation",
    "make_training",
    "make_cross_city",
    "make_horizon",
    "make_budget",
    "make_robustness",
    "make_fairness",
    "make_fidelity",
    "make_theory",
    "make_belief_value",
    "make_probing_table",
    "make_twin_parity",
    "make_experiments",
]

#: figure name -> function, in the paper's order.
FIGURES: dict[str, Callable[..., list[Path]]] = {
    "rss_maps": make_rss_maps,
    "motivation": make_motivation,
    "training": make_training,
    "cross_city": make_cross_city,
    "horizon": make_horizon,
    "budget": make_budget,
    "robustness": make_robustness,
    "fairness": make_fairness,
    "fidelity": make_fidelity,
    "theory": make_theory,
    "belief_value": make_belief_value,
    "probing_table": make_probing_table,
    "twin_parity": make_twin_parity,
    "experiments": make_experiments,
}
