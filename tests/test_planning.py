"""The planners (sparsepilot.planning): the posterior over the users, the belief planner's
choice against an exact enumeration, the fitted blind deployments flown as the
perfect-information study flies them, and the rollout's report hook."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from sparsepilot.env.sparsepilot_env import SparsePilotEnv
from sparsepilot.env.view import NetworkView
from sparsepilot.evaluation import oracle
from sparsepilot.evaluation.methods import policy_for, policy_from_model
from sparsepilot.evaluation.rollout import run_episode
from sparsepilot.methods import METHODS, PLANNED
from sparsepilot.planning.city import CityMaps, city_maps_from_env
from sparsepilot.planning.fitted import ring_positions
from sparsepilot.planning.planner import BeliefPlanner
from sparsepilot.planning.posterior import HotspotPosterior, LayoutPrior
from sparsepilot.studies.placements import assign_targets, fly


@pytest.fixture(scope="module")
def coarse(small):
    """The small town's parameters with a coarse UAV lattice and small fits: few maps."""
    p = small.replace("radio", uav_lattice_xy_m=250.0, uav_lattice_z_m=80.0)
    p = p.replace("perfect_information", train_episodes=3)
    p = p.replace(
        "planning",
        ring_radii_m=[200.0, 300.0],
        ring_z_m=[100.0, 180.0],
        ring_fit_episodes=2,
        support_m=50.0,
        particles=300,
    )
    return p


def _prior(n_hotspots=1, share=1.0, grid=4, half=400.0, users=100):
    return LayoutPrior(users, n_hotspots, share, 60.0, 300.0, half, np.ones(grid * grid))


def test_the_prior_expects_every_user_somewhere():
    post = HotspotPosterior(_prior(n_hotspots=3, share=0.6), 2, np.random.default_rng(0), 500)
    assert post.expected_counts().sum() == pytest.approx(100.0)
    np.testing.assert_allclose(post.weights.sum(), 1.0)


def test_reports_move_the_posterior_towards_the_hotspot():
    # One hotspot holding 90 % of the users, the rest uniform (0.6 a cell); cell 0 (the
    # lower-left corner) reports the most users it can, the other corners one user each
    # (exactly one there: what the uniform users give).
    post = HotspotPosterior(_prior(share=0.9), 2, np.random.default_rng(1), 4000)
    before = post.expected_counts()
    post.update([0, 3, 12, 15], [2, 1, 1, 1])
    after = post.expected_counts()
    assert after[0] > before[0] and after[5] > before[5]  # cell 5: diagonally inside of 0
    assert after[[3, 12, 15]].tolist() == [1.0, 1.0, 1.0]  # fewer than K_u: exactly that
    mean_centre = post.weights @ post.centres[:, 0, :]
    assert mean_centre[0] < -100 and mean_centre[1] < -100
    # Seen again, a cell adds nothing.
    weights = post.weights.copy()
    post.update([0], [2])
    np.testing.assert_array_equal(post.weights, weights)


def test_a_saturated_cell_expects_at_least_the_reports():
    post = HotspotPosterior(_prior(share=0.0), 2, np.random.default_rng(2), 100)
    post.update([5], [2])
    assert post.expected_counts()[5] >= 2.0


def _city(covers, base, candidates):
    support = np.array([[-300.0, -300.0], [300.0, -300.0], [-300.0, 300.0], [300.0, 300.0]])
    return CityMaps(
        np.asarray(candidates, float),
        support,
        np.array([0, 3, 12, 15]),
        np.asarray(covers, bool),
        np.asarray(base, bool),
        np.ones(16),
    )


def test_the_planner_places_for_the_expected_users_as_an_exact_search_does(coarse):
    rng = np.random.default_rng(3)
    covers = rng.random((8, 4)) < 0.4
    candidates = np.column_stack([rng.uniform(-300, 300, (8, 2)), np.full(8, 100.0)])
    p = coarse.replace("episode", n_uavs=2, n_users=100)
    planner = BeliefPlanner("belief-planner", _city(covers, np.zeros(4, bool), candidates), p)
    view = NetworkView(
        np.array([[0.0, 0.0, 100.0], [10.0, 0.0, 100.0]]),
        np.zeros((0, 2)),
        np.zeros(0, bool),
        np.array([250.0, 250.0, 40.0]),
        500.0,
        (50.0, 220.0),
    )
    planner.reset(np.random.default_rng(0), view)
    planner.observe({"probed_cells": [0, 15], "cell_reports": [2, 1]})
    w = planner.support_weights()
    chosen = planner.plan(view, p.episode.horizon)
    best = max(
        (w[covers[a] | covers[b]].sum(), (a, b)) for a, b in itertools.permutations(range(8), 2)
    )[0]
    assert w[covers[chosen[0]] | covers[chosen[1]]].sum() >= 0.5 * best  # the 1/2 guarantee
    # Here greedy and swaps find the best.
    assert w[covers[chosen[0]] | covers[chosen[1]]].sum() == pytest.approx(best)


def test_the_blind_twin_ignores_the_reports(coarse):
    city = _city(np.eye(4, dtype=bool), np.zeros(4, bool), np.zeros((4, 3)) + [0, 0, 100])
    view = NetworkView(
        np.zeros((1, 3)) + [0, 0, 100],
        np.zeros((0, 2)),
        np.zeros(0, bool),
        np.array([250.0, 250.0, 40.0]),
        500.0,
        (50.0, 220.0),
    )
    blind = BeliefPlanner("belief-planner-blind", city, coarse, informed=False)
    blind.reset(np.random.default_rng(0), view)
    before = blind.support_weights()
    blind.observe({"probed_cells": [0], "cell_reports": [2]})
    np.testing.assert_array_equal(blind.support_weights(), before)


def test_float_covers_choose_as_bool_covers_do():
    rng = np.random.default_rng(4)
    covers = rng.random((40, 30)) < 0.2
    base = rng.random(30) < 0.1
    reach = rng.random((3, 40)) < 0.6
    w = rng.random(30)
    got = oracle.greedy_assignment(oracle.as_float_covers(covers), base, reach, w)[0]
    want = oracle.greedy_assignment(covers, base, reach, w)[0]
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(
        oracle.improve_by_swaps(oracle.as_float_covers(covers), base, got, w, allowed=reach),
        oracle.improve_by_swaps(covers, base, want, w, allowed=reach),
    )


def test_ring_positions_are_evenly_spaced_on_the_circle():
    ring = ring_positions(500.0, 180.0, 4)
    np.testing.assert_allclose(
        ring, [[500, 0, 180], [0, 500, 180], [-500, 0, 180], [0, -500, 180]], atol=1e-9
    )


def test_the_city_maps_are_the_environment_s_own(town, coarse, tmp_path):
    env = SparsePilotEnv(town, coarse, uav_cache_dir=str(tmp_path))
    city = city_maps_from_env(env, 100.0)
    assert not town_indoor(env, city.support).any()
    i = len(city.candidates) // 2
    radio = env._radio
    rss = radio.provider.map_at(city.candidates[i]).rss_at_cells(
        radio.grid.flat_index(city.support)
    )
    np.testing.assert_array_equal(city.covers[i], rss >= coarse.coverage.threshold_dbm)
    assert city.outdoor.shape == (coarse.probing.grid_size**2,)
    assert ((city.outdoor >= 0) & (city.outdoor <= 1)).all()


def town_indoor(env, points):
    return env.obstacles.indoor(points)


@pytest.mark.parametrize("name", ["fixed", "ring"])
def test_a_fitted_deployment_flies_as_the_perfect_information_study_flies_it(
    town, coarse, tmp_path, name
):
    env = SparsePilotEnv(town, coarse, uav_cache_dir=str(tmp_path))
    policy = policy_from_model(METHODS[name], None, -1, "", env=env)
    seed = coarse.eval.seed
    record = run_episode(env, METHODS[name], policy, seed)
    env.reset(seed=seed)
    e = coarse.episode
    limits = np.array([e.max_dxy_m, e.max_dxy_m, e.max_dz_m])
    flown = fly(env, seed, assign_targets(env.network_view().uavs, policy.targets, limits))
    assert record.steps[-1].coverage == pytest.approx(flown)
    assert 0.0 <= policy.fitted["train_coverage"] <= 1.0
    if name == "ring":
        assert policy.fitted["radius_m"] in coarse.planning.ring_radii_m
        assert policy.fitted["z_m"] in coarse.planning.ring_z_m


def test_a_planned_method_needs_its_city():
    for name in PLANNED:
        with pytest.raises(TypeError, match="fitted to a city"):
            policy_for(METHODS[name], None, -1)
        with pytest.raises(TypeError, match="pass its env"):
            policy_from_model(METHODS[name], None, -1, "")


class _Recorder:
    name = "recorder"

    def __init__(self):
        self.seen = []

    def reset(self, rng, view):
        pass

    def observe(self, info):
        self.seen.append(list(info["probed_cells"]))

    def act(self, observation, view):
        return np.zeros(3 * len(view.uavs), np.float32)


def test_the_rollout_gives_a_report_reader_each_probe_before_its_decision(town, coarse, tmp_path):
    env = SparsePilotEnv(town, coarse, uav_cache_dir=str(tmp_path))
    policy = _Recorder()
    record = run_episode(env, METHODS["static"], policy, 11)
    assert policy.seen == [list(s.probed_cells) for s in record.steps]
    assert len(policy.seen) == coarse.episode.horizon


def test_each_probed_cell_says_how_many_users_reported(town, coarse, tmp_path):
    env = SparsePilotEnv(town, coarse, uav_cache_dir=str(tmp_path))
    _, info = env.reset(seed=2)
    assert len(info["cell_reports"]) == len(info["probed_cells"])
    assert sum(info["cell_reports"]) == len(info["probed_users"])
    assert all(1 <= k <= coarse.probing.users_per_cell for k in info["cell_reports"])


def test_the_belief_planner_runs_an_episode_in_the_environment(town, coarse, tmp_path):
    env = SparsePilotEnv(town, coarse, uav_cache_dir=str(tmp_path))
    for name in ("belief-planner", "belief-planner-blind"):
        policy = policy_from_model(METHODS[name], None, -1, "", env=env)
        record = run_episode(env, METHODS[name], policy, 5)
        assert record.steps[-1].coverage >= 0.0
        assert not any(s.invalid for s in record.steps)


def test_the_reachable_oracle_is_the_perfect_information_study_s(town, coarse, tmp_path):
    from sparsepilot.studies.placements import candidate_positions, covers_per_episode, read_episode

    env = SparsePilotEnv(town, coarse, uav_cache_dir=str(tmp_path))
    policy = policy_from_model(METHODS["oracle-reach"], None, -1, "", env=env)
    e = coarse.episode
    for seed in (1000, 1001):
        ep = read_episode(env, seed)
        candidates = candidate_positions(
            env, coarse.radio.uav_lattice_xy_m, coarse.radio.uav_lattice_z_m
        )
        np.testing.assert_array_equal(policy.city.candidates, candidates)
        (cov,), _ = covers_per_episode(env, candidates, [ep])
        np.testing.assert_array_equal(policy.city.at_cells(ep.cells), cov)
        reach = oracle.reachable(
            candidates, ep.starts, e.horizon, e.max_dxy_m, e.max_dz_m, e.uav_z_range_m
        )
        best = oracle.improve_by_swaps(
            cov, ep.base, oracle.greedy_assignment(cov, ep.base, reach)[0], allowed=reach
        )
        record = run_episode(env, METHODS["oracle-reach"], policy, seed)
        want = oracle.coverage_of(best, cov, ep.base)
        assert record.steps[-1].coverage == pytest.approx(want)


def test_a_fitted_deployment_is_fitted_once_per_scene_and_parameters(town, coarse, tmp_path):
    from sparsepilot.planning import registry

    calls = []
    real = registry.fixed_deployment_from_episodes

    def counting(env, name):
        calls.append(name)
        return real(env, name)

    build = registry._memoised("fixed", counting)
    env = SparsePilotEnv(town, coarse, uav_cache_dir=str(tmp_path))
    first = build(env)
    again = build(
        SparsePilotEnv(town, coarse.replace("reward", w_load=0.0), uav_cache_dir=str(tmp_path))
    )
    np.testing.assert_array_equal(first.targets, again.targets)
    assert first.fitted == again.fitted
    assert calls == ["fixed"]  # the reward is not read by the fit
    build(
        SparsePilotEnv(
            town,
            coarse.replace("perfect_information", train_episodes=2),
            uav_cache_dir=str(tmp_path),
        )
    )
    assert calls == ["fixed", "fixed"]
