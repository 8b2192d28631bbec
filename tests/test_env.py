"""SparsePilot-v0: Gymnasium conformance, determinism, information, budget."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from sparsepilot.env import ENV_ID, Imperfections
from sparsepilot.env.sparsepilot_env import SparsePilotEnv
from sparsepilot.probing import BeliefMap, ProbingState, report_cells


@pytest.fixture(scope="module")
def env(town, small):
    return SparsePilotEnv(town, small)


def test_passes_gymnasium_checks(env):
    # The checkers report most findings as warnings: here each one fails the test, but
    # the one about unbounded observations (the scene features phi have no upper bound).
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings(
            "ignore", message=".*Box observation space maximum value is infinity"
        )
        check_env(env, skip_render_check=True)


def test_passes_stable_baselines3_checks(env):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(env, warn=True)


def test_registered():
    assert ENV_ID in gymnasium.registry


def _rollout(env, seed, actions):
    obs, info = env.reset(seed=seed)
    trace = [obs]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        trace.append((obs, reward, info["probed_cells"], info["measurements"]))
        if terminated:
            break
    return trace, terminated


def test_same_seed_same_episode(env, small):
    actions = np.random.default_rng(0).uniform(-1, 1, size=(5, 3 * small.episode.n_uavs))
    a, done = _rollout(env, 7, actions)
    b, _ = _rollout(env, 7, actions)
    assert done
    np.testing.assert_array_equal(a[0], b[0])
    for (oa, ra, ca, ma), (ob, rb, cb, mb) in zip(a[1:], b[1:]):
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb and ca == cb and ma == mb
    c, _ = _rollout(env, 8, actions)
    assert not np.array_equal(a[0], c[0])


def test_gymnasium_make_changes_nothing_of_an_episode(env, town, small):
    """``gymnasium.make`` adds the passive API checker and order enforcing, no time limit
    (an episode ends itself after T decisions); they warn of nothing and change no
    observation, reward or probe."""
    actions = np.random.default_rng(1).uniform(-1, 1, size=(5, 3 * small.episode.n_uavs))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        made = gymnasium.make(ENV_ID, scene=town, params=small)
        assert str(made) == f"<OrderEnforcing<PassiveEnvChecker<SparsePilotEnv<{ENV_ID}>>>>"
        assert made.observation_space == env.observation_space
        assert made.action_space == env.action_space
        got, done = _rollout(made, 7, actions)
    want, _ = _rollout(env, 7, actions)
    assert done and len(got) == len(want)
    np.testing.assert_array_equal(got[0], want[0])
    for (oa, ra, ca, ma), (ob, rb, cb, mb) in zip(got[1:], want[1:]):
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb and ca == cb and ma == mb


def _replay(small, probes, env):
    """The belief map rebuilt from the probes' reports alone (Algorithm 1's updates); the
    reports are grouped into cells by where the users were located, as the env does."""
    p = small.probing
    state = ProbingState.initial(p.grid_size**2)
    belief = BeliefMap.initial(p.grid_size, small.belief.init)
    for info in probes:
        cells = np.asarray(info["probed_cells"], np.int64)
        located = env._user_cells[np.asarray(info["probed_users"], np.int64)]
        reported = np.asarray(info["reported_rss_dbm"])
        report = report_cells(
            cells,
            [reported[located == c] for c in cells],
            small.coverage.threshold_dbm,
            p.deficiency_max_db,
            p.alpha,
        )
        state = state.update(cells, report.badness)
        belief = belief.update(cells, report.outage, report.deficiency, state.n, small.belief.eta)
    return belief.as_array().ravel()


def _observed_belief(obs, small):
    g = small.probing.grid_size
    return obs[-g * g * 3 :]


def test_first_observation_holds_the_first_reports(town, small):
    """Algorithm 1: the first probe sees the initial deployment, before the first action;
    with T = 1 that single round is all the policy ever sees and all that is counted."""
    one = small.replace("episode", horizon=1)
    env = SparsePilotEnv(town, one)
    obs, info = env.reset(seed=3)
    g, p = one.probing.grid_size, one.probing
    assert len(info["probed_cells"]) == p.cells_per_step
    assert (
        0
        < info["measurements"]
        == len(info["reported_rss_dbm"])
        <= p.cells_per_step * p.users_per_cell
    )
    belief = _observed_belief(obs, one).reshape(g, g, 3)
    probed = np.zeros(g * g, bool)
    probed[info["probed_cells"]] = True
    assert np.all(belief.reshape(-1, 3)[probed, 2] == pytest.approx(1 / np.sqrt(2)))
    assert np.all(belief.reshape(-1, 3)[~probed] == [0.5, 0.0, 1.0])  # the prior elsewhere
    obs, _, terminated, _, after = env.step(np.zeros(env.action_space.shape))
    # No probe follows the last action: nothing more is reported or counted.
    assert terminated and after["probed_cells"] == [] and after["reported_rss_dbm"] == []
    assert after["measurements"] == info["measurements"]
    assert obs.shape == (5 * 3 + 2 * 4 + 12 + 1 + g * g * 3,)


def test_observation_depends_only_on_reports_taken_before(env, small):
    """s_t is the belief rebuilt from the reports of decisions 0..t alone: nothing taken
    after t (nor any hidden RSS) enters it; and at most T K_c K_u reports are taken."""
    p = small.probing
    actions = np.random.default_rng(4).uniform(
        -1, 1, size=(small.episode.horizon, 3 * small.episode.n_uavs)
    )
    obs, info = env.reset(seed=9)
    probes = [info]
    for action in actions:
        np.testing.assert_allclose(
            _observed_belief(obs, small), _replay(small, probes, env), atol=1e-6
        )
        obs, _, done, _, info = env.step(action)
        probes.append(info)
    assert done and probes[-1]["probed_cells"] == []
    assert info["measurements"] == sum(len(i["reported_rss_dbm"]) for i in probes)
    assert info["measurements"] <= small.episode.horizon * p.cells_per_step * p.users_per_cell
    assert info["distinct_cells"] == len({c for i in probes for c in i["probed_cells"]})


def test_blind_observation_keeps_the_prior_while_probing_goes_on(town, small):
    blind = SparsePilotEnv(town, small, observation="blind")
    seeing = SparsePilotEnv(town, small)
    g = small.probing.grid_size
    first, _ = blind.reset(seed=2)
    seeing.reset(seed=2)
    action = np.full(blind.action_space.shape, 0.3, np.float32)
    for _ in range(small.episode.horizon):
        obs, _, _, _, info = blind.step(action)
        seen, *_ = seeing.step(action)
        np.testing.assert_array_equal(obs[-g * g * 3 :], first[-g * g * 3 :])
        np.testing.assert_array_equal(obs[: -g * g * 3], seen[: -g * g * 3])
    assert info["measurements"] > 0 and not np.array_equal(seen[-g * g * 3 :], first[-g * g * 3 :])


def test_full_observation_for_raw_sac(town, small):
    full = SparsePilotEnv(town, small, observation="full")
    obs, _ = full.reset(seed=1)
    assert obs.shape == (5 * 3 + 2 * 4 + 12 + 1 + 150 * 4,)
    assert full.observation_space.contains(obs)


def test_measurement_budget_and_reward_terms(env, small):
    _, info = env.reset(seed=11)
    covered = info["coverage"]
    total = 0
    for _ in range(small.episode.horizon):
        _, reward, terminated, _, info = env.step(np.zeros(3 * small.episode.n_uavs))
        terms = info["reward_terms"]
        # The coverage terms come from this step's deployment against the last one's
        # (the paper's w_c = 20 and w_C = 2), and the reward is every term's sum.
        assert terms["coverage_gain"] == pytest.approx(20.0 * (info["coverage"] - covered))
        assert terms["coverage"] == pytest.approx(2.0 * info["coverage"])
        covered = info["coverage"]
        assert reward == pytest.approx(sum(v for k, v in terms.items() if k != "total"))
        assert set(terms) >= {
            "coverage_gain",
            "percentile_gain",
            "mean_gain",
            "coverage",
            "percentile",
            "load",
            "movement",
            "invalid",
        }
        assert terms["movement"] == 0.0
        total = info["measurements"]
    assert terminated and 0 < total <= 30


def test_imperfections_change_reports_not_the_truth(town, small):
    clean = SparsePilotEnv(town, small)
    noisy = SparsePilotEnv(
        town,
        small,
        imperfections=Imperfections(rss_noise_db=6.0, delay_steps=2, localisation_error=0.3),
    )
    action = np.full(3 * small.episode.n_uavs, 0.3)
    _, first_clean = clean.reset(seed=5)
    _, first_noisy = noisy.reset(seed=5)
    assert first_clean["coverage"] == first_noisy["coverage"]
    _, _, _, _, a = clean.step(action)
    _, _, _, _, b = noisy.step(action)
    assert a["coverage"] == b["coverage"]  # the hidden state is the same
    # ... but what the users report is not: noise on every report, users mislocated.
    assert first_clean["reported_rss_dbm"] != first_noisy["reported_rss_dbm"]
    assert not np.array_equal(clean._user_cells, noisy._user_cells)
    with pytest.raises(ValueError):
        Imperfections(localisation_error=1.5)


def test_moves_respect_limits_and_region(env, small):
    env.reset(seed=2)
    start = env._uavs.copy()
    env.step(np.ones(3 * small.episode.n_uavs))
    delta = env._uavs - start
    assert np.all(np.abs(delta[:, :2]) <= small.episode.max_dxy_m + 1e-9)
    assert np.all(np.abs(delta[:, 2]) <= small.episode.max_dz_m + 1e-9)
    assert np.all(np.abs(env._uavs[:, :2]) <= 500.0)
    lo, hi = small.episode.uav_z_range_m
    assert np.all((env._uavs[:, 2] >= lo) & (env._uavs[:, 2] <= hi))


def test_baselines_follow_their_rules(env, small):
    from sparsepilot.agents.baselines import BASELINES

    returns = {}
    for name, make in BASELINES.items():
        policy = make()
        obs, _ = env.reset(seed=21)
        policy.reset(np.random.default_rng(0), env.network_view())
        total, done = 0.0, False
        while not done:
            view = env.network_view()
            action = policy.act(obs, view)
            assert action.shape == env.action_space.shape and env.action_space.contains(action)
            if name == "static":
                assert not action.any()
            if name == "greedy":
                assert np.all(action.reshape(-1, 3)[:, 2] == 0)  # altitude unchanged
            obs, reward, done, _, info = env.step(action)
            total += reward
        returns[name] = (total, info["coverage"])
    assert set(returns) == {"static", "random", "greedy", "open-loop", "closed-loop"}
    # Static never moves: its coverage stays the initial one; the full-information
    # planners that fly to the users end above it in this town.
    _, start = env.reset(seed=21)
    assert returns["static"][1] == start["coverage"]
    assert returns["open-loop"][1] > returns["static"][1]
    assert returns["closed-loop"][1] > returns["static"][1]


def test_first_probes_spread_over_the_grid(env, small):
    """At t = 0 every occupied cell has the same UCB score: random ties spread the first
    probes over the grid (ties by cell index put them all in the southern rows)."""
    g = small.probing.grid_size
    rows = set()
    for seed in range(12):
        _, info = env.reset(seed=seed)
        rows |= {c // g for c in info["probed_cells"]}
    assert len(rows) >= 4


def _layout(env, seed):
    env.reset(seed=seed)
    return env._users.copy(), env._uavs.copy()


def test_layout_pool_shares_users_and_start_across_episodes(town, small):
    """``episode.layout_seeds``: every episode's users and start are one pool member's
    (the same whatever the episode's seed, for a pool of one); without it each episode
    draws its own. The rest of the episode stays the episode's: the reports differ."""
    fresh = SparsePilotEnv(town, small)
    one = SparsePilotEnv(town, small.replace("episode", layout_seeds=(11,)))
    pool = SparsePilotEnv(town, small.replace("episode", layout_seeds=(11, 12)))
    a, b = _layout(one, 1), _layout(one, 2)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(_layout(fresh, 1)[0], _layout(fresh, 2)[0])
    members = {_layout(pool, s)[0].tobytes() for s in range(12)}
    assert members == {
        _layout(one, 0)[0].tobytes(),
        _layout(SparsePilotEnv(town, small.replace("episode", layout_seeds=(12,))), 0)[0].tobytes(),
    }
    noisy = Imperfections(rss_noise_db=6.0)
    shared = SparsePilotEnv(town, small.replace("episode", layout_seeds=(11,)), imperfections=noisy)
    assert (
        shared.reset(seed=1)[1]["reported_rss_dbm"] != shared.reset(seed=2)[1]["reported_rss_dbm"]
    )


def test_layout_pool_must_name_a_seed(small):
    from sparsepilot.errors import ConfigError

    with pytest.raises(ConfigError, match="layout_seeds"):
        small.replace("episode", layout_seeds=())
