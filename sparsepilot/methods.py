"""The one registry of methods (the paper's, its Sec. II and V-A, and our diagnostics): what
each observes, how it probes, which model it runs, and what feedback it consumes.

A method is a policy (a baseline of :mod:`sparsepilot.agents.baselines`, named by its key,
or a trained SAC model) together with the environment it runs in (belief or full
observation, which probing) and the feedback it consumes, which is what its measurement
count charges:

- ``none``: nothing reported (Static, Random);
- ``probing``: the probed users only (the SparsePilot variants);
- ``initial``: every user once, at the start (Open-loop);
- ``full``: every user, every step (Greedy, Closed-loop, Raw SAC).

Training (:mod:`sparsepilot.agents`) and evaluation read it from here; it imports nothing
of the toolkit, so both can.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

__all__ = [
    "Method",
    "METHODS",
    "TRAINED",
    "PAPER_METHODS",
    "MAIN_METHODS",
    "MOTIVATION_METHODS",
    "PLANNED",
    "FEEDBACK",
    "check_methods",
    "trained_method",
]

FEEDBACK = ("none", "probing", "initial", "full")


@dataclass(frozen=True)
class Method:
    """One evaluated method.

    Attributes
    ----------
    name, label
        Key and the name printed in tables.
    observation, probing
        The environment it runs in.
    baseline
        Key of :data:`~sparsepilot.agents.baselines.BASELINES` or of
        :data:`~sparsepilot.planning.registry.PLANNERS` (fitted to the city it is evaluated
        in), or None for a learned one.
    model
        The trained method whose ``artifacts/models/<model>/seed-<s>/model.zip`` it runs,
        one evaluation per training seed.
    feedback
        What its measurement count charges (module docstring).
    tuned
        Whether it trains and flies with the ``tuned`` section's SAC settings in place of
        ``sac``'s (:func:`sparsepilot.agents.sac.method_params`).
    """

    name: str
    label: str
    observation: str = "belief"
    probing: str = "ucb"
    baseline: str | None = None
    model: str | None = None
    feedback: str = "probing"
    tuned: bool = False

    @property
    def learned(self) -> bool:
        return self.model is not None

    @property
    def trained_model(self) -> str:
        """:attr:`model`, for a learned method; a ValueError for a baseline, which runs none."""
        if self.model is None:
            raise ValueError(f"method {self.name!r} is a baseline: it runs no trained model")
        return self.model

    def measurements(self, probed: int, n_users: int, steps: int) -> int:
        """Reports this method consumed in an episode of ``steps`` steps."""
        return {"none": 0, "probing": probed, "initial": n_users, "full": n_users * steps}[
            self.feedback
        ]


_ALL = (
    Method("static", "Static", baseline="static", feedback="none"),
    Method("random", "Random", baseline="random", feedback="none"),
    Method("greedy", "Greedy", baseline="greedy", feedback="full"),
    Method("raw-sac", "Raw SAC", observation="full", model="raw-sac", feedback="full"),
    Method(
        "sparsepilot-random", "SparsePilot w/o UCB", probing="random", model="sparsepilot-random"
    ),
    Method(
        "sparsepilot-epsilon",
        "SparsePilot w/ eps-greedy",
        probing="epsilon-greedy",
        model="sparsepilot",
    ),
    Method("sparsepilot", "SparsePilot", model="sparsepilot"),
    # Ours: SparsePilot with the SAC settings of the strongest learned controller found
    # (params.yaml: tuned), so that a verdict about the belief is not one about SAC.
    Method("sparsepilot-tuned", "SparsePilot, tuned", model="sparsepilot-tuned", tuned=True),
    # Ours, a diagnostic: the SparsePilot policy with its belief held at the prior, i.e.
    # what it achieves from positions, scene features and time alone.
    Method(
        "sparsepilot-blind",
        "SparsePilot, no reports",
        observation="blind",
        model="sparsepilot",
        feedback="none",
    ),
    # Ours, the fair "no information" twin of the belief-value study: trained, as well as
    # evaluated, with its belief held at the prior.
    Method(
        "sparsepilot-noinfo",
        "SparsePilot trained without reports",
        observation="blind",
        model="sparsepilot-noinfo",
        feedback="none",
    ),
    # Ours, blind deployments fitted on training episodes (sparsepilot.planning.fitted): a
    # learned controller that cannot beat them has not learned the task.
    Method("fixed", "Best fixed deployment", baseline="fixed", feedback="none"),
    Method("ring", "Ring", baseline="ring", feedback="none"),
    # Ours, the belief-guided planner (sparsepilot.planning.planner) and its blind twin.
    Method("belief-planner", "Belief planner", baseline="belief-planner"),
    Method(
        "belief-planner-blind",
        "Belief planner, prior only",
        baseline="belief-planner-blind",
        feedback="none",
    ),
    # Ours, perfect information within the limits (sparsepilot.planning.perfect): every
    # user's position at the start and the twin's maps.
    Method("oracle-reach", "Oracle, reachable", baseline="oracle-reach", feedback="initial"),
    Method("open-loop", "Open-loop", baseline="open-loop", feedback="initial"),
    Method("closed-loop", "Closed-loop", baseline="closed-loop", feedback="full"),
)
METHODS: dict[str, Method] = {m.name: m for m in _ALL}
#: The paper's methods: SparsePilot and its baselines (its Sec. V-A), without the
#: motivation study's (its Sec. II).
PAPER_METHODS = (
    "static",
    "random",
    "greedy",
    "raw-sac",
    "sparsepilot-random",
    "sparsepilot-epsilon",
    "sparsepilot",
)
#: The cross-city table's methods: the paper's, what the belief is worth (no reports), and
#: SparsePilot with the strongest controller found.
MAIN_METHODS = PAPER_METHODS + ("sparsepilot-blind", "sparsepilot-tuned")
MOTIVATION_METHODS = ("static", "open-loop", "closed-loop")
#: The methods fitted to the city they are evaluated in (a planner of
#: :mod:`sparsepilot.planning`), which need the environment to build their policy.
PLANNED = ("fixed", "ring", "belief-planner", "belief-planner-blind", "oracle-reach")


def check_methods(names: Sequence[str]) -> tuple[Method, ...]:
    """The methods ``names``, in that order; a ValueError names any unknown one."""
    unknown = [n for n in names if n not in METHODS]
    if unknown:
        raise ValueError(f"unknown method(s) {', '.join(unknown)}; known: {', '.join(METHODS)}")
    return tuple(METHODS[n] for n in names)


#: The methods that train a model of their own (``sparsepilot train --method``).
TRAINED = tuple(m.name for m in _ALL if m.model == m.name)


def trained_method(name: str) -> Method:
    """The method ``name`` if it trains a model of its own, else a ValueError naming them."""
    if name not in TRAINED:
        raise ValueError(f"unknown method {name!r} to train; known: {', '.join(TRAINED)}")
    return METHODS[name]
