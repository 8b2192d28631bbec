"""Which cells to probe: UCB (the paper's), random (w/o UCB) and epsilon-greedy.

All three share one interface, ``select(state, t, occupied, k, rng) -> cells``, and one
state, :class:`ProbingState` (each arm's running badness ``q`` and probe count ``n``),
updated the same way whichever strategy chose the cells.

Ties (the paper is silent; ours): cells of equal score are ordered uniformly at random with
the generator passed in (the environment's ``np_random``), so the choice is deterministic
for a seed. At t = 0 every occupied cell scores the same; ordering ties by cell index would
put the first probes in the grid's southern row every episode.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

__all__ = [
    "ProbingState",
    "ucb_scores",
    "ProbingStrategy",
    "UCBProbing",
    "RandomProbing",
    "EpsilonGreedyProbing",
    "STRATEGIES",
    "strategy_for",
]


@dataclass(frozen=True)
class ProbingState:
    """Per-arm statistics over the N_g^2 cells: running mean badness and probe counts."""

    q: np.ndarray  # [N_g^2]
    n: np.ndarray  # [N_g^2] int

    @classmethod
    def initial(cls, n_cells: int) -> ProbingState:
        return cls(np.zeros(n_cells), np.zeros(n_cells, np.int64))

    def update(self, cells: np.ndarray, badness: np.ndarray) -> ProbingState:
        """``q <- (n q + q~) / (n + 1)``, then ``n <- n + 1``, for each probed cell."""
        q, n = self.q.copy(), self.n.copy()
        q[cells] = (n[cells] * q[cells] + badness) / (n[cells] + 1)
        n[cells] += 1
        return ProbingState(q, n)


def ucb_scores(state: ProbingState, t: int, beta: float) -> np.ndarray:
    """``UCB_m(t) = q_m + beta sqrt(log(t + 2) / (n_m + 1))`` (t = 0 at the first step)."""
    return state.q + beta * np.sqrt(np.log(t + 2) / (state.n + 1))


def _top(
    scores: np.ndarray, candidates: np.ndarray, k: int, rng: np.random.Generator
) -> np.ndarray:
    """The ``k`` best candidates by score, best first; ties in a uniformly random order."""
    idx = rng.permutation(np.flatnonzero(candidates))
    return idx[np.argsort(-scores[idx], kind="stable")[:k]]


class ProbingStrategy(Protocol):
    """What the environment asks of a probing strategy."""

    @property
    def name(self) -> str:
        """The strategy's name, one of :data:`STRATEGIES`."""
        ...

    def select(
        self, state: ProbingState, t: int, occupied: np.ndarray, k: int, rng: np.random.Generator
    ) -> np.ndarray:
        """Up to ``k`` distinct cell indices of ``occupied`` (a boolean ``[N_g^2]`` mask) to
        probe at step ``t``, drawing any randomness from ``rng``."""
        ...


@dataclass(frozen=True)
class UCBProbing:
    """The top ``k`` occupied cells by UCB score (ties at random)."""

    beta: float = 1.0
    name: str = "ucb"

    def select(
        self, state: ProbingState, t: int, occupied: np.ndarray, k: int, rng: np.random.Generator
    ) -> np.ndarray:
        return _top(ucb_scores(state, t, self.beta), occupied, k, rng)


@dataclass(frozen=True)
class RandomProbing:
    """``k`` occupied cells uniformly at random, without replacement."""

    name: str = "random"

    def select(
        self, state: ProbingState, t: int, occupied: np.ndarray, k: int, rng: np.random.Generator
    ) -> np.ndarray:
        idx = np.flatnonzero(occupied)
        return np.sort(rng.choice(idx, size=min(k, len(idx)), replace=False))


@dataclass(frozen=True)
class EpsilonGreedyProbing:
    """Each of the ``k`` picks: with probability epsilon a random remaining occupied cell,
    else the remaining one with the highest estimated badness ``q`` (ties at random)."""

    epsilon: float = 0.1
    name: str = "epsilon-greedy"

    def select(
        self, state: ProbingState, t: int, occupied: np.ndarray, k: int, rng: np.random.Generator
    ) -> np.ndarray:
        remaining = occupied.copy()
        chosen = []
        for _ in range(min(k, int(occupied.sum()))):
            if rng.random() < self.epsilon:
                cell = int(rng.choice(np.flatnonzero(remaining)))
            else:
                cell = int(_top(state.q, remaining, 1, rng)[0])
            chosen.append(cell)
            remaining[cell] = False
        return np.array(chosen, dtype=np.int64)


STRATEGIES = ("ucb", "random", "epsilon-greedy")


def strategy_for(name: str, beta: float, epsilon: float) -> ProbingStrategy:
    if name == "ucb":
        return UCBProbing(beta)
    if name == "random":
        return RandomProbing()
    if name == "epsilon-greedy":
        return EpsilonGreedyProbing(epsilon)
    raise ValueError(f"unknown probing strategy {name!r}; known: {', '.join(STRATEGIES)}")
