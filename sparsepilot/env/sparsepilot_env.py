"""``SparsePilot-v0``: UAVs restore coverage, seeing only a sparse-probing belief map.

The loop is the paper's Algorithm 1: at every decision t = 0..T-1 the controller first
probes (the strategy picks cells of the current deployment, a few users there report
through the imperfections, q, n and the belief are updated), then builds s_t and acts.
``reset()`` probes the initial deployment and returns s_0; ``step(a_t)`` moves every UAV
(dx, dy, dz within the limits, then into the region and altitude range), scores the move
on the hidden state (every user's best RSS over UAVs and BSs, read from each transmitter's
map at the user's 5 m cell) and, while another decision follows (t + 1 < T), probes the
new deployment for s_{t+1}. No probe follows the last action, and every report counted
informed a decision. Randomness comes only from ``reset(seed=...)`` through
``self.np_random``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from ..config import Params
from ..probing import (
    BeliefMap,
    ProbingState,
    cell_of,
    occupied_cells,
    probe_users,
    report_cells,
    strategy_for,
)
from ..propagation.cache import RadioMapCache
from ..propagation.factory import bs_transmitters, grid_for, solver_for, uav_provider
from ..propagation.geometry import geometry_from_scene
from ..propagation.grid import RadioGrid
from ..propagation.radiomap import RadioMap
from ..propagation.uav import UAVMapProvider
from ..scene.export import SceneArtifact
from ..scene.features import normalised_features
from .episode import Obstacles, initial_deployment, invalid_placements, sample_users
from .imperfections import Imperfections
from .network import NetworkState, network_state
from .reward import movement_cost, reward_terms
from .view import NetworkView

__all__ = ["SparsePilotEnv", "MAX_BS", "OBSERVATIONS", "unwrap"]

#: BS slots in the observation (Boston's single BS leaves one masked).
MAX_BS = 2
OBSERVATIONS = ("belief", "full", "blind")


@dataclass(frozen=True)
class _Radio:
    """The radio side of an environment: BS maps and the UAV lattice, for one scene."""

    provider: UAVMapProvider
    bs_maps: tuple[RadioMap, ...]
    grid: RadioGrid


class SparsePilotEnv(gym.Env):
    """The SparsePilot environment (Gymnasium).

    Parameters
    ----------
    scene
        A scene artifact (:func:`sparsepilot.scene.export.read_scene`).
    params
        All parameters (episode, probing, belief, reward, radio, coverage).
    probing
        ``"ucb"``, ``"random"`` or ``"epsilon-greedy"``.
    observation
        ``"belief"`` (SparsePilot), ``"full"`` (Raw SAC: every user's position, RSS and
        coverage; the only variant that sees the hidden state) or ``"blind"`` (the belief
        slot held at its prior: what a belief-trained policy does without any report).
    imperfections
        Noise, delay and localisation error of the reports.
    cache_dir
        The BS maps' cache (``artifacts/radiomaps/<city>``), or None for memory only.
    uav_cache_dir
        The memo of UAV maps (``artifacts/uav-maps/<city>``), and of BS maps ``cache_dir``
        does not hold; None: ``cache_dir`` holds both.
    engine, fidelity
        Radio engine and fidelity; None takes ``radio.fidelity``.
    bs_maps
        The BS maps by value, one per base station in the scene's order (what a stage's
        driver sends its tasks, so that a worker needs no copy of the cache); None: from
        ``cache_dir``. Maps of other transmitters or another grid are an error.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        scene: SceneArtifact,
        params: Params,
        probing: str = "ucb",
        observation: str = "belief",
        imperfections: Imperfections = Imperfections(),
        cache_dir: str | None = None,
        uav_cache_dir: str | None = None,
        engine: str = "embree",
        fidelity: str | None = None,
        radio_seed: int = 0,
        bs_maps: Sequence[RadioMap] | None = None,
    ) -> None:
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation {observation!r} is not one of {OBSERVATIONS}")
        self.scene, self.params, self.observation_kind = scene, params, observation
        self.imperfections = imperfections
        self.strategy = strategy_for(probing, params.probing.ucb_beta, params.probing.epsilon)
        self.half = scene.half_size_m
        self.obstacles = Obstacles.from_parts(scene.footprints.parts)
        self.phi = normalised_features(scene.features)
        stations = scene.base_stations[:MAX_BS]
        self.bs_positions = np.zeros((MAX_BS, 3))
        self.bs_mask = np.zeros(MAX_BS)
        for k, bs in enumerate(stations):
            self.bs_positions[k], self.bs_mask[k] = bs.position, 1.0
        self._radio = self._make_radio(
            cache_dir,
            uav_cache_dir or cache_dir,
            engine,
            fidelity or params.radio.fidelity,
            radio_seed,
            bs_maps,
        )
        e, m = params.episode, params.episode.n_uavs
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(3 * m,), dtype=np.float32)
        low, high = self._bounds()
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self._limits = np.array([e.max_dxy_m, e.max_dxy_m, e.max_dz_m])
        self._prior = (
            BeliefMap.initial(params.probing.grid_size, params.belief.init).as_array().ravel()
        )  # what "blind" always sees

    # --- radio ---------------------------------------------------------------------------
    def _make_radio(self, cache_dir, uav_cache_dir, engine, fidelity, seed, bs_maps) -> _Radio:
        radio = self.params.radio
        geometry = geometry_from_scene(self.scene)
        grid = grid_for(self.half, radio)
        cache = RadioMapCache(cache_dir) if cache_dir else None
        uav_cache = RadioMapCache(uav_cache_dir) if uav_cache_dir else None
        solver = solver_for(engine, radio, fidelity)
        transmitters = bs_transmitters(self.scene, radio)
        if bs_maps is not None:
            bs = tuple(bs_maps)
            if [m.transmitter.key() for m in bs] != [tx.key() for tx in transmitters] or any(
                m.grid != grid or m.metadata.get("fidelity") != fidelity for m in bs
            ):
                raise ValueError(
                    f"bs_maps are not the {fidelity} maps of the base stations "
                    f"of scene {self.scene.name!r} on its grid"
                )
        else:
            bs = tuple(
                self._bs_map(cache, uav_cache, solver, geometry, tx, grid, seed)
                for tx in transmitters
            )
        return _Radio(
            uav_provider(geometry, grid, radio, fidelity, uav_cache, seed, engine), bs, grid
        )

    @staticmethod
    def _bs_map(cache, memo, solver, geometry, tx, grid, seed):
        """A BS map from the radio-map stage's cache, which is only read (it is that stage's
        output); one it did not make (another fidelity, say) is computed into the memo."""
        found = cache.find(solver, geometry, tx, grid, seed) if cache and memo else None
        if found is not None:
            return found
        store = memo or cache
        return (
            store.get(solver, geometry, tx, grid, seed)
            if store
            else solver(geometry, tx, grid, seed)
        )

    def _rss(self, uavs: np.ndarray) -> np.ndarray:  # [n_uav + n_bs, N_u] [dBm]
        uav = self._radio.provider.rss(uavs, self._user_map_cells)
        return np.vstack([uav, self._bs_rss]) if len(self._bs_rss) else uav

    def _network_state(self, uavs: np.ndarray) -> NetworkState:
        p = self.params
        return network_state(
            self._rss(uavs),
            p.coverage.threshold_dbm,
            p.reward.percentile,
            floor_dbm=p.radio.rss_clip_dbm[0],
            load_users=p.reward.load_users,
        )

    # --- observation ---------------------------------------------------------------------
    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Every entry lies in [-1, 1] except the scene features (>= 0, unbounded)."""
        m, n_u = self.params.episode.n_uavs, self.params.episode.n_users
        g = self.params.probing.grid_size
        extra = n_u * 4 if self.observation_kind == "full" else g * g * 3
        before, after = m * 3 + MAX_BS * 4, 1 + extra
        low = np.concatenate(
            [np.full(before, -1.0), np.zeros(len(self.phi)), np.full(after, -1.0)]
        ).astype(np.float32)
        high = np.concatenate(
            [np.ones(before), np.full(len(self.phi), np.inf), np.ones(after)]
        ).astype(np.float32)
        return low, high

    def _normalise(self, positions: np.ndarray) -> np.ndarray:
        z_max = self.params.episode.uav_z_range_m[1]
        return np.column_stack([positions[:, :2] / self.half, positions[:, 2:3] / z_max])

    def _observe(self) -> np.ndarray:
        e = self.params.episode
        parts = [
            self._normalise(self._uavs).ravel(),
            np.column_stack([self._normalise(self.bs_positions), self.bs_mask]).ravel(),
            self.phi,
            [self._t / e.horizon],
        ]
        if self.observation_kind == "full":
            low, high = self.params.radio.rss_clip_dbm
            state = self._state
            parts += [
                (self._users / self.half).ravel(),
                (state.best_rss_dbm - low) / (high - low),
                (state.best_rss_dbm >= self.params.coverage.threshold_dbm),
            ]
        elif self.observation_kind == "blind":
            parts.append(self._prior)
        else:
            parts.append(self._belief.as_array().ravel())
        return np.concatenate([np.asarray(p, np.float64).ravel() for p in parts]).astype(np.float32)

    # --- episode ---------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Draw users and the initial deployment, probe it (decision t = 0), return s_0.

        Returns
        -------
        observation, info
            ``info``: ``coverage`` of the initial deployment and the probe's keys
            (``probed_cells``, ``cell_reports``: how many users reported in each of them,
            ``probed_users``, ``reported_rss_dbm``, ``measurements``: reports so far,
            ``distinct_cells``: cells probed at least once so far).
        """
        super().reset(seed=seed)
        rng, p = self.np_random, self.params
        layout = self._layout_rng(rng)
        self._users = sample_users(layout, self.obstacles, self.half, p.episode)
        self._user_map_cells = self._radio.grid.flat_index(self._users)
        self._bs_rss = np.array(
            [m.rss_at_cells(self._user_map_cells) for m in self._radio.bs_maps]
        ).reshape(-1, len(self._users))
        self._uavs = initial_deployment(layout, self.half, p.episode)
        true_cells = cell_of(self._users, self.half, p.probing.grid_size)
        # Users are located once per episode, after the hidden state is drawn (so that the
        # imperfections never change it); the error puts some in a neighbouring cell.
        self._user_cells = self.imperfections.mislocated(true_cells, p.probing.grid_size, rng)
        self._occupied = occupied_cells(self._user_cells, p.probing.grid_size)
        self._t = 0
        self._probing = ProbingState.initial(p.probing.grid_size**2)
        self._belief = BeliefMap.initial(p.probing.grid_size, p.belief.init)
        self._state = self._network_state(self._uavs)
        self._initial_coverage = self._state.coverage
        self._history = [self._state]
        self._measurements = 0
        probe = self._probe()
        return self._observe(), {"coverage": self._state.coverage, **probe}

    def _layout_rng(self, rng: np.random.Generator) -> np.random.Generator:
        """The generator an episode's users and start are drawn from: the episode's own,
        or, with ``episode.layout_seeds``, a fresh one seeded by a pool member that the
        episode's generator picks (so that every episode shares one of the pool's
        layouts, and the rest of the episode, its imperfections, stays its own)."""
        seeds = self.params.episode.layout_seeds
        if seeds is None:
            return rng
        return np.random.default_rng(seeds[int(rng.integers(len(seeds)))])

    def step(self, action: np.ndarray):
        """Execute a_t, score it on the hidden state, probe for s_{t+1} unless t + 1 = T.

        Returns
        -------
        observation, reward, terminated, truncated, info
            ``info``: ``coverage``, ``coverage_gain`` (over the initial deployment),
            ``mean_rss_dbm``, ``percentile_rss_dbm``, ``invalid`` placements,
            ``reward_terms`` (each weighted term and ``total``), ``fairness``,
            ``load_variance`` [users^2], and the probe's keys as in :meth:`reset` (empty
            cell, user and report lists after the last action).
        """
        p, e = self.params, self.params.episode
        action = np.clip(np.asarray(action, float).reshape(e.n_uavs, 3), -1.0, 1.0)
        target = self._uavs + action * self._limits
        moved = np.column_stack(
            [np.clip(target[:, :2], -self.half, self.half), np.clip(target[:, 2], *e.uav_z_range_m)]
        )
        displacement = moved - self._uavs
        self._uavs = moved
        invalid = invalid_placements(moved, self.obstacles, e)
        previous = self._state
        self._state = self._network_state(moved)
        self._history.append(self._state)
        terms = reward_terms(
            previous,
            self._state,
            movement_cost(displacement, e),
            int(invalid.sum()),
            p.reward,
            p.coverage,
        )
        self._t += 1
        done = self._t >= e.horizon
        probe = self._no_probe() if done else self._probe()
        info = {
            "coverage": self._state.coverage,
            "coverage_gain": self._state.coverage - self._initial_coverage,
            "mean_rss_dbm": self._state.mean_rss_dbm,
            "percentile_rss_dbm": self._state.percentile_dbm,
            "invalid": int(invalid.sum()),
            **probe,
            "reward_terms": terms,
            "fairness": self._state.fairness,
            "load_variance": self._state.load_variance,
        }
        return self._observe(), terms["total"], done, False, info

    @property
    def radio_maps_fetched(self) -> int:
        """UAV maps read from the disk cache or computed (not served from memory)."""
        return self._radio.provider.misses

    @property
    def hidden_state(self) -> NetworkState:
        """The current :class:`~sparsepilot.env.network.NetworkState` (privileged: for
        evaluation and logs, never part of a belief observation)."""
        return self._state

    @property
    def belief_map(self) -> np.ndarray:  # [N_g, N_g, 3]: outage, deficiency, uncertainty
        return self._belief.as_array()

    @property
    def users(self) -> np.ndarray:  # [N_u, 2] [m], local ENU
        return self._users.copy()

    def network_view(self) -> NetworkView:
        """The privileged view (users, coverage, UAVs) for the baselines allowed it."""
        return NetworkView(
            self._uavs.copy(),
            self._users.copy(),
            self._state.best_rss_dbm >= self.params.coverage.threshold_dbm,
            self._limits.copy(),
            float(self.half),
            (
                float(self.params.episode.uav_z_range_m[0]),
                float(self.params.episode.uav_z_range_m[1]),
            ),
        )

    def _no_probe(self) -> dict[str, Any]:
        return {
            "probed_cells": [],
            "cell_reports": [],
            "probed_users": [],
            "reported_rss_dbm": [],
            "measurements": self._measurements,
            "distinct_cells": int(np.count_nonzero(self._probing.n)),
        }

    def _probe(self) -> dict[str, Any]:
        """Probe the current deployment and update q, n and the belief; return the probe's
        ``info`` keys: the cells, the users and what they reported, the episode's reports
        so far and how many distinct cells have been probed."""
        p, rng = self.params, self.np_random
        cells = self.strategy.select(
            self._probing, self._t, self._occupied, p.probing.cells_per_step, rng
        )
        users = probe_users(self._user_cells, cells, p.probing.users_per_cell, rng)
        # Delayed reports describe the network as it was some steps ago.
        seen = self._history[max(0, len(self._history) - 1 - self.imperfections.delay_steps)]
        reported = [self.imperfections.noisy(seen.best_rss_dbm[u], rng) for u in users]
        report = report_cells(
            cells, reported, p.coverage.threshold_dbm, p.probing.deficiency_max_db, p.probing.alpha
        )
        self._probing = self._probing.update(cells, report.badness)
        self._belief = self._belief.update(
            cells, report.outage, report.deficiency, self._probing.n, p.belief.eta
        )
        self._measurements += report.measurements
        return {
            **self._no_probe(),
            "probed_cells": [int(c) for c in cells],
            "cell_reports": [int(r) for r in report.reports],
            "probed_users": [int(u) for u in np.concatenate([[], *users])],
            "reported_rss_dbm": [float(r) for r in np.concatenate([[], *reported])],
        }


def unwrap(env: gym.Env) -> SparsePilotEnv:
    """The :class:`SparsePilotEnv` under ``env``'s wrappers (``env.unwrapped``), where the
    privileged state is read; a TypeError if ``env`` wraps another environment."""
    core = env.unwrapped
    if not isinstance(core, SparsePilotEnv):
        raise TypeError(f"{type(core).__name__} is not a SparsePilotEnv")
    return core
