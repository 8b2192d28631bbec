"""The loop's truth: what a probed user reports is the hidden RSS of the deployment the
report describes, read in a probed cell that the user is in.

``test_env.py`` rebuilds the belief from the environment's own ``info``: that checks that
the loop is consistent with itself, not that it is true. Here every expected value comes
from outside the probe's path: UAV maps from a map provider of this file's own (the
public read the environment uses, :func:`sparsepilot.propagation.factory.uav_provider`,
a fresh instance solving every map itself, in memory) and BS maps solved here, read at each
user's map cell by this file's own indexing, maximised over UAVs and BSs in dBm, for the
UAV positions recorded from ``network_view()`` after every decision. Probing cells are
likewise recomputed here from the users' positions. The same truth is checked against
``hidden_state``, which the episode is scored on.

The synthetic town (``tests/conftest.py``) is used with converged maps on 10 m cells (see
the ``loop`` fixture); the environments get the BS maps by value and share a disk cache of
UAV maps among themselves. The file runs in about 15 s.

What is pinned (``sparsepilot/env/imperfections.py``, ``sparsepilot_env.py``, the paper's
Sec. V-D "reporting delay"):

- **Delay.** Decision t = 0 is ``reset()``'s probe of the initial deployment D_0; decision
  t >= 1 probes after the t-th ``step()``, i.e. after D_t (the deployment after t
  actions). With ``delay_steps = d`` a report at decision t describes D_max(0, t - d): the
  deployment after the action of step t - d, never one before the start.
- **Localisation error.** Users are located once per episode; a mislocated user is put in
  one of the 4-neighbours of its true probing cell (|d ix| + |d iy| = 1, bounced back
  inwards at the grid's edge, never diagonal, never left in place). It moves the cell a
  report is counted in, never the reported value.
- **Noise.** Each report is the true RSS plus an independent N(0, sigma^2) draw [dB].
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium
import numpy as np
import pytest

from sparsepilot.env import ENV_ID, Imperfections
from sparsepilot.propagation.factory import bs_transmitters, grid_for, solver_for, uav_provider
from sparsepilot.propagation.geometry import geometry_from_scene

SEEDS = (0, 1, 2)
# [dB]: "equal". The environments' maps come through their disk cache's float32 gains, read
# in float32 (up to about 1e-5 dB off at -100 dBm); ours are solved here in float64. A
# report of another deployment is off by dB (see the power check of test 1).
EXACT = 1e-4


# --- the independent truth ------------------------------------------------------------------
def _read_dbm(radio_map, users: np.ndarray) -> np.ndarray:  # [N_u] [dBm]
    """RSS of ``radio_map`` at each user's map cell, indexed here (not with the grid's or
    the map's own lookups): cell (iy, ix) spans [-h + ix c, -h + (ix + 1) c), the region's
    upper edge belongs to the last cell; rss = P + 10 log10(gain), clipped."""
    grid = radio_map.grid
    ij = np.floor((users[:, :2] + grid.half_size_m) / grid.cell_size_m).astype(np.int64)
    ij = np.clip(ij, 0, grid.n - 1)
    gain = np.asarray(radio_map.path_gain, np.float64)[ij[:, 1], ij[:, 0]]
    with np.errstate(divide="ignore"):
        rss = radio_map.transmitter.power_dbm + 10.0 * np.log10(gain)
    return np.clip(rss, *radio_map.rss_clip_dbm)


@pytest.fixture(scope="module")
def loop(small):
    """The town's parameters with converged maps on 10 m cells.

    At 20k samples the paper-mode maps leave most cells unreached (about 90 % of a low
    UAV's 5 m cells read the -140 dBm floor), so most reports would read the floor at every
    deployment and a report of the wrong deployment would go unnoticed; converged maps
    reach 80-98 % of the cells, and on 10 m cells they take about 0.06 s each.
    """
    return small.replace("radio", fidelity="converged", cell_size_m=10.0)


@dataclass
class Truth:
    """Best RSS per user [dBm] for a deployment, from maps of this file's own making."""

    provider: object
    bs_maps: tuple
    cache_dir: str  # the environments' UAV-map cache (not read by this truth)

    def best_rss(self, uavs: np.ndarray, users: np.ndarray) -> np.ndarray:  # [N_u] [dBm]
        rows = [_read_dbm(self.provider.map_at(p), users) for p in uavs]
        rows += [_read_dbm(m, users) for m in self.bs_maps]
        return np.max(rows, axis=0)


@pytest.fixture(scope="module")
def truth(town, loop, tmp_path_factory) -> Truth:
    radio, fidelity = loop.radio, loop.radio.fidelity
    geometry = geometry_from_scene(town)
    grid = grid_for(town.half_size_m, radio)
    solver = solver_for("embree", radio, fidelity)
    bs_maps = tuple(solver(geometry, tx, grid, 0) for tx in bs_transmitters(town, radio))
    # A provider of our own: it solves every UAV map itself, in memory; the environments
    # share a disk cache of theirs (so that each of them does not solve the maps again).
    provider = uav_provider(geometry, grid, radio, fidelity, None, seed=0, engine="embree")
    return Truth(provider, bs_maps, str(tmp_path_factory.mktemp("uav-maps")))


def _probing_cell(xy: np.ndarray, half: float, n_g: int) -> np.ndarray:  # [n] int
    """The probing cell ``iy * N_g + ix`` of each point, recomputed here."""
    ij = np.clip(np.floor((xy[:, :2] + half) / (2 * half / n_g)).astype(np.int64), 0, n_g - 1)
    return ij[:, 1] * n_g + ij[:, 0]


# --- episodes ---------------------------------------------------------------------------------
@dataclass
class Episode:
    users: np.ndarray  # [N_u, 2]
    deployments: list  # D_0 .. D_T, each [M, 3], as network_view() gave them
    probes: list  # the probe of decision t = 0 .. T-1: (cells, users, reported)
    hidden: list  # hidden_state.best_rss_dbm after each decision, D_0 .. D_T
    located: np.ndarray  # [N_u] the probing cell each user is located in (the env's record)


def _make(town, loop, truth, **imperfections):
    return gymnasium.make(
        ENV_ID,
        scene=town,
        params=loop,
        bs_maps=truth.bs_maps,
        uav_cache_dir=truth.cache_dir,
        imperfections=Imperfections(**imperfections),
    )


def _random_moves(seed: int, loop) -> np.ndarray:  # [T, 3 M] in [-1, 1]
    e = loop.episode
    return np.random.default_rng(100 + seed).uniform(-1, 1, size=(e.horizon, 3 * e.n_uavs))


def _run(env, seed: int, actions: np.ndarray) -> Episode:
    """One episode of ``actions``, recording what the truth needs after every decision."""
    core = env.unwrapped
    _, info = env.reset(seed=seed)
    view = core.network_view()
    users, deployments = view.users, [view.uavs]
    hidden = [core.hidden_state.best_rss_dbm.copy()]
    infos = [info]
    for t, action in enumerate(actions):
        _, _, terminated, _, info = env.step(action)
        assert terminated == (t == len(actions) - 1)
        deployments.append(core.network_view().uavs)
        hidden.append(core.hidden_state.best_rss_dbm.copy())
        infos.append(info)
    # No probe follows the last action: T probes, one per decision t = 0 .. T-1.
    assert infos[-1]["probed_cells"] == [] and infos[-1]["reported_rss_dbm"] == []
    probes = [
        (
            np.asarray(i["probed_cells"], np.int64),
            np.asarray(i["probed_users"], np.int64),
            np.asarray(i["reported_rss_dbm"], float),
        )
        for i in infos[:-1]
    ]
    for cells, who, reported in probes:
        assert len(cells) > 0 and len(who) == len(reported) > 0
    return Episode(
        users, deployments, probes, hidden, np.asarray(core._user_cells, np.int64).copy()
    )


def _truths(episode: Episode, truth: Truth) -> list[np.ndarray]:
    """The independent best RSS [dBm] of every user at D_0 .. D_T; checked against the
    hidden state the episode is scored on (which the probe must report, not be)."""
    truths = [truth.best_rss(d, episode.users) for d in episode.deployments]
    for t, (want, got) in enumerate(zip(truths, episode.hidden)):
        np.testing.assert_allclose(got, want, rtol=0, atol=EXACT, err_msg=f"hidden state, D_{t}")
    return truths


def _described(t: int, delay: int) -> int:
    """The deployment a report of decision t describes: D_max(0, t - delay)."""
    return max(0, t - delay)


# --- 1. every report is the truth of the deployment it describes ---------------------------
@pytest.mark.parametrize("delay", [0, 2])
def test_reports_are_the_true_rss_of_the_deployment_they_describe(town, loop, truth, delay):
    env = _make(town, loop, truth, delay_steps=delay)
    horizon = loop.episode.horizon
    # How many reports tell the pinned deployment from a wrong one (by > 0.1 dB): the
    # initial one, one step more delay, one step less (for delay 0: after the next move).
    power = {"initial": 0, "one step more": 0, "one step less": 0}
    for seed in SEEDS:
        episode = _run(env, seed, _random_moves(seed, loop))
        moves = np.diff(np.array(episode.deployments), axis=0)
        assert np.all(np.abs(moves).max(axis=(1, 2)) > 1.0)  # the UAVs move every step
        truths = _truths(episode, truth)
        assert len(episode.probes) == horizon
        for t, (_, who, reported) in enumerate(episode.probes):
            k = _described(t, delay)
            np.testing.assert_allclose(
                reported,
                truths[k][who],
                rtol=0,
                atol=EXACT,
                err_msg=f"decision {t}, delay {delay}, seed {seed}: the reports are not the "
                f"true RSS at D_{k}",
            )
            for name, alt in (
                ("initial", 0),
                ("one step more", _described(t, delay + 1)),
                ("one step less", _described(t, delay - 1)),
            ):
                power[name] += int(np.sum(np.abs(truths[alt][who] - truths[k][who]) > 0.1))
    # Not vacuous: the moves change what the reporting users hear, so reports of another
    # deployment would have been caught.
    assert all(n >= 5 for n in power.values()), power


# --- 2. probed cells are occupied, reporting users are in them ------------------------------
def test_probed_cells_are_occupied_and_hold_their_reporters(town, loop, truth):
    p, half = loop.probing, town.half_size_m
    env = _make(town, loop, truth)
    for seed in SEEDS:
        episode = _run(env, seed, _random_moves(seed, loop))
        true_cells = _probing_cell(episode.users, half, p.grid_size)
        # Without localisation error every user is located in its own cell.
        np.testing.assert_array_equal(episode.located, true_cells)
        occupancy = np.bincount(true_cells, minlength=p.grid_size**2)
        for t, (cells, who, _) in enumerate(episode.probes):
            where = f"seed {seed}, decision {t}"
            assert len(set(cells.tolist())) == len(cells), where
            assert len(cells) == min(p.cells_per_step, int(np.count_nonzero(occupancy))), where
            assert np.all(occupancy[cells] >= 1), f"{where}: an empty cell was probed"
            assert len(set(who.tolist())) == len(who), f"{where}: a user reported twice"
            # Reporters come cell by cell, in the probed cells' order: K_u per cell (all
            # where fewer), each in the cell its report is counted in.
            want = np.concatenate([np.full(min(p.users_per_cell, occupancy[c]), c) for c in cells])
            np.testing.assert_array_equal(true_cells[who], want, err_msg=where)


# --- 3. localisation error moves the cell, never the value ---------------------------------
@pytest.mark.parametrize("share", [0.3, 1.0])
def test_localisation_error_moves_the_cell_never_the_value(town, loop, truth, share):
    p, half = loop.probing, town.half_size_m
    env = _make(town, loop, truth, localisation_error=share)
    moved = users = 0
    for seed in SEEDS:
        episode = _run(env, seed, _random_moves(seed, loop))
        truths = _truths(episode, truth)
        true_cells = _probing_cell(episode.users, half, p.grid_size)
        ty, tx = np.divmod(true_cells, p.grid_size)
        ly, lx = np.divmod(episode.located, p.grid_size)
        assert np.all((ly >= 0) & (ly < p.grid_size) & (lx >= 0) & (lx < p.grid_size))
        distance = np.abs(ly - ty) + np.abs(lx - tx)
        # A mislocated user is in a 4-neighbour of its cell: never diagonal, never further.
        assert set(np.unique(distance).tolist()) <= {0, 1}, np.unique(distance)
        moved, users = moved + int(np.count_nonzero(distance)), users + len(distance)
        occupancy = np.bincount(episode.located, minlength=p.grid_size**2)
        for t, (cells, who, reported) in enumerate(episode.probes):
            where = f"seed {seed}, decision {t}"
            # The arms are the cells users are located in; their reports are counted there.
            assert np.all(occupancy[cells] >= 1), where
            want = np.concatenate([np.full(min(p.users_per_cell, occupancy[c]), c) for c in cells])
            np.testing.assert_array_equal(episode.located[who], want, err_msg=where)
            # The value is still the reporting user's own true RSS (noise off, delay 0).
            np.testing.assert_allclose(reported, truths[t][who], rtol=0, atol=EXACT, err_msg=where)
    if share == 1.0:
        assert moved == users  # every user is moved (at the edge the step bounces inwards)
    else:  # binomial over 450 users: the share's sd is about 0.02
        assert abs(moved / users - share) < 0.1, moved / users


# --- 4. noise: draws of the configured sigma, exact without ---------------------------------
def test_noise_has_the_configured_spread_and_no_noise_is_exact(town, loop, truth):
    sigma, seeds = 4.0, range(16)
    still = np.zeros((loop.episode.horizon, 3 * loop.episode.n_uavs))  # few maps to solve
    residuals = []
    for noise in (0.0, sigma):
        env = _make(town, loop, truth, rss_noise_db=noise)
        for seed in seeds:
            episode = _run(env, seed, still)
            truths = _truths(episode, truth)  # noise never touches the hidden state
            for t, (_, who, reported) in enumerate(episode.probes):
                error = reported - truths[t][who]
                if noise == 0:
                    np.testing.assert_allclose(
                        error, 0.0, rtol=0, atol=EXACT, err_msg=f"seed {seed}, decision {t}"
                    )
                else:
                    residuals.append(error)
    r = np.concatenate(residuals)
    n = len(r)
    assert n >= 300
    assert np.all(r != 0)  # every report is noisy
    assert abs(r.mean()) < 3 * sigma / np.sqrt(n), r.mean()
    assert abs(r.std(ddof=1) / sigma - 1) < 0.2, r.std(ddof=1)
    assert 0.6 < np.mean(np.abs(r) < sigma) < 0.76  # a normal's 68 % within one sigma
    assert abs(np.corrcoef(r[:-1], r[1:])[0, 1]) < 0.2  # independent draws
