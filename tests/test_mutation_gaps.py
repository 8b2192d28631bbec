"""Small checks that kill mutants the rest of the suite let survive (docs/testing.md).

Each test names the behaviour a surviving mutant of ``benchmarks/mutation_score.py`` broke
unnoticed: dtypes a docstring promises, boundaries (at the threshold, at a band edge, one
cell, one footprint), which randomness a draw spreads over, and errors that must be raised.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pandas as pd
import pytest
import shapely
from scipy import stats

from sparsepilot.env.episode import (
    Obstacles,
    initial_deployment,
    invalid_placements,
    sample_users,
)
from sparsepilot.env.imperfections import Imperfections
from sparsepilot.env.network import load_variance, state_from_serving, user_loads
from sparsepilot.env.sparsepilot_env import SparsePilotEnv
from sparsepilot.errors import RadioMapError, SceneError
from sparsepilot.evaluation.metrics import (
    NO_SEED,
    city_average,
    city_spread,
    cross_city_table,
    episode_metrics,
    paired_table,
    summary_table,
)
from sparsepilot.evaluation.stats import Interval, crossed_interval, t_interval, verdict
from sparsepilot.itu import ITU_PARAMETERS
from sparsepilot.methods import METHODS
from sparsepilot.probing import (
    STRATEGIES,
    BeliefMap,
    EpsilonGreedyProbing,
    RandomProbing,
    UCBProbing,
    cell_of,
    occupied_cells,
    probe_users,
    report_cells,
    strategy_for,
)
from sparsepilot.propagation import interaction
from sparsepilot.propagation.interaction import slab_tables
from sparsepilot.propagation.materials import RadioMaterial

# --- probing --------------------------------------------------------------------------------


def test_cells_are_integers_and_every_cell_has_an_arm():
    cells = cell_of(np.array([[-10.0, -10.0], [5.0, -9.0]]), 10.0, 4)
    assert cells.dtype.kind == "i" and cells.tolist() == [0, 3]
    occupied = occupied_cells(cells, 4)  # the cells above the last occupied one too
    assert occupied.tolist() == [True, False, False, True] + [False] * 12


def test_belief_map_is_float32_as_the_observation_holds_it():
    assert BeliefMap.initial(3, (0.5, 0.0, 1.0)).as_array().dtype == np.float32


def test_probe_users_never_draws_a_user_twice():
    user_cells = np.zeros(3, np.int64)  # three users, two reports asked: often a repeat
    for seed in range(40):
        (chosen,) = probe_users(user_cells, np.array([0]), 2, np.random.default_rng(seed))
        assert len(np.unique(chosen)) == 2


def test_a_report_names_its_cells():
    report = report_cells([3, 8], [np.array([-100.0]), np.array([-80.0])], -90.0, 60.0, 0.5)
    assert report.cells.dtype == np.int64 and report.cells.tolist() == [3, 8]


@pytest.mark.parametrize("name", STRATEGIES)
def test_strategy_for_every_name(name):
    strategy = strategy_for(name, beta=2.5, epsilon=0.3)
    assert strategy.name == name
    expected = {
        "ucb": UCBProbing(2.5),
        "random": RandomProbing(),
        "epsilon-greedy": EpsilonGreedyProbing(0.3),
    }[name]
    assert strategy == expected


# --- environment: episode start -------------------------------------------------------------


def test_users_spread_over_the_region_and_hotspots_are_gaussian(params):
    h = 1000.0
    none = Obstacles(np.array([], dtype=object), np.zeros(0))
    uniform = params.replace("episode", hotspot_share=0.0, n_users=400).episode
    users = sample_users(np.random.default_rng(0), none, h, uniform)
    assert np.all(users.min(axis=0) < -0.8 * h) and np.all(users.max(axis=0) > 0.8 * h)
    hot = params.replace("episode", hotspot_share=1.0, n_hotspots=1, n_users=400).episode
    centres = []
    for seed in range(12):
        users = sample_users(np.random.default_rng(seed), none, h, hot)
        # One hotspot: every user about it, with its std along each axis.
        assert np.all(np.abs(users.std(axis=0) / hot.hotspot_std_m - 1) < 0.2)
        centres.append(users.mean(axis=0))
    centres = np.array(centres)  # uniform in [-extent, extent]^2: both signs on both axes
    assert np.all(centres.min(axis=0) < 0) and np.all(centres.max(axis=0) > 0)
    assert np.all(np.abs(centres) <= hot.hotspot_extent_m + 60)


def test_the_start_is_a_cluster_at_the_depot_in_any_direction(params):
    e = params.episode
    centres = []
    for seed in range(24):
        start = initial_deployment(np.random.default_rng(seed), 5000.0, e)
        centre = start[:, :2].mean(axis=0)
        assert abs(np.linalg.norm(centre) - e.initial_depot_radius_m) <= e.initial_spread_m
        # Spread about it in every direction, not along one ray.
        assert np.linalg.svd(start[:, :2] - centre, compute_uv=False)[-1] > 1.0
        centres.append(centre)
    quadrants = {(bool(x > 0), bool(y > 0)) for x, y in centres}
    assert len(quadrants) == 4  # the depot's direction is uniform
    clipped = initial_deployment(np.random.default_rng(0), 300.0, e)  # the depot outside
    assert np.all(np.abs(clipped[:, :2]) <= 300.0)


def test_the_start_is_drawn_in_its_documented_order(params):
    """Same seed, same start: the depot's direction, then each UAV's distance (uniform over
    the disc) and bearing from it, then the heights."""
    e = params.episode
    for seed in range(3):
        rng = np.random.default_rng(seed)
        angle = rng.uniform(0, 2 * np.pi)
        depot = e.initial_depot_radius_m * np.array([np.cos(angle), np.sin(angle)])
        r = e.initial_spread_m * np.sqrt(rng.random(e.n_uavs))
        phi = rng.uniform(0, 2 * np.pi, size=e.n_uavs)
        z = rng.uniform(*e.initial_z_m, size=e.n_uavs)
        xy = depot + np.column_stack([r * np.cos(phi), r * np.sin(phi)])
        start = initial_deployment(np.random.default_rng(seed), 5000.0, e)
        np.testing.assert_allclose(start, np.column_stack([xy, z]))


def test_a_region_of_buildings_has_no_room_for_users(params):
    full = Obstacles(np.array([shapely.box(-200, -200, 200, 200)], dtype=object), np.ones(1))
    n = params.episode.n_users
    with pytest.raises(SceneError, match=f"could not place {n} outdoor users in 3 rounds"):
        sample_users(np.random.default_rng(0), full, 100.0, params.episode, max_rounds=3)


def test_obstacles_use_the_footprint_not_its_box_one_building_one_point():
    ell = shapely.Polygon([(0, 0), (100, 0), (100, 20), (20, 20), (20, 100), (0, 100)])
    one = Obstacles(np.array([ell], dtype=object), np.array([30.0]))
    points = np.array([[10.0, 10.0], [80.0, 80.0]])  # in the L; in its box only
    assert one.indoor(points).tolist() == [True, False]
    assert one.roof_at(points).tolist() == [30.0, 0.0]
    assert one.roof_at(points[:1]).tolist() == [30.0]


# --- environment: the loop ------------------------------------------------------------------


def test_a_step_reports_what_its_docstring_lists_and_epsilon_greedy_runs(town, small):
    env = SparsePilotEnv(town, small, probing="epsilon-greedy")
    assert env.strategy == EpsilonGreedyProbing(small.probing.epsilon)
    env.reset(seed=3)
    _, _, _, _, info = env.step(np.zeros(env.action_space.shape, np.float32))
    state = env.hidden_state
    assert info["coverage_gain"] == pytest.approx(info["coverage"] - env._initial_coverage)
    assert (info["mean_rss_dbm"], info["percentile_rss_dbm"]) == (
        state.mean_rss_dbm,
        state.percentile_dbm,
    )
    assert info["invalid"] == int(invalid_placements(env._uavs, env.obstacles, small.episode).sum())
    assert (info["fairness"], info["load_variance"]) == (state.fairness, state.load_variance)


def test_bs_maps_are_read_from_the_stage_cache_else_computed_into_the_memo(town, small, tmp_path):
    def files(folder):
        return sorted(p for p in folder.rglob("*") if p.is_file())

    direct = SparsePilotEnv(town, small)
    # An empty stage cache: each map is computed into the memo.
    stage, memo = tmp_path / "stage", tmp_path / "memo"
    computed = SparsePilotEnv(town, small, cache_dir=str(stage), uav_cache_dir=str(memo))
    for a, b in zip(direct._radio.bs_maps, computed._radio.bs_maps, strict=True):
        np.testing.assert_allclose(a.path_gain, b.path_gain, rtol=1e-6)  # stored as float32
    assert files(memo) and not files(stage)
    # The memo as the stage's cache: read from it, nothing computed into the new memo.
    again = tmp_path / "again"
    read = SparsePilotEnv(town, small, cache_dir=str(memo), uav_cache_dir=str(again))
    for a, b in zip(direct._radio.bs_maps, read._radio.bs_maps, strict=True):
        np.testing.assert_allclose(a.path_gain, b.path_gain, rtol=1e-6)  # stored as float32
    assert not files(again)


# --- environment: network state and imperfections -------------------------------------------


def test_exactly_at_the_threshold_is_covered_and_counted():
    best, serving = np.array([-90.0, -95.0]), np.array([0, 1])
    state = state_from_serving(
        best, serving, 2, -90.0, 50.0, floor_dbm=-200.0, load_users="covered"
    )
    assert state.coverage == 0.5
    assert user_loads(best, serving, 2, -90.0, -200.0, "covered").tolist() == [1, 0]


def test_no_serving_transmitter_has_no_load_variance():
    assert load_variance(np.zeros(3)) == 0.0


@pytest.mark.parametrize(
    "bad", [{"rss_noise_db": -1.0}, {"delay_steps": -1}, {"localisation_error": 1.5}]
)
def test_each_invalid_imperfection_alone_is_refused(bad):
    with pytest.raises(ValueError, match="invalid"):
        Imperfections(**bad)


def test_no_imperfection_draws_nothing():
    rng = np.random.default_rng(0)
    cells, rss = np.array([5, 6]), np.array([-80.0, -90.0])
    assert Imperfections().mislocated(cells, 4, rng).tolist() == [5, 6]
    assert Imperfections().noisy(rss, rng) is rss
    assert rng.random() == np.random.default_rng(0).random()


def test_one_db_of_noise_is_noise():
    rss = np.full(50, -80.0)
    assert np.std(Imperfections(rss_noise_db=1.0).noisy(rss, np.random.default_rng(0))) > 0.5


def test_mislocation_reaches_every_neighbour_even_the_edge_rows():
    everywhere = Imperfections(localisation_error=1.0)
    assert everywhere.mislocated(np.array([5]), 4, np.random.default_rng(0)).item() != 5
    # Cell 5 is (iy, ix) = (1, 1) of a 4 x 4 grid: its neighbours 1, 4, 6 and 9, two of
    # them on the grid's first row or column (no bounce there).
    moved = everywhere.mislocated(np.full(400, 5), 4, np.random.default_rng(1))
    assert set(moved.tolist()) == {1, 4, 6, 9}


# --- propagation: materials -----------------------------------------------------------------


def test_permittivity_errors_name_the_material_and_its_bands():
    known = re.escape(", ".join(ITU_PARAMETERS))
    with pytest.raises(RadioMapError, match=f"unknown ITU material 'itu_cheese'; known: {known}"):
        RadioMaterial("itu_cheese", 0.1).permittivity(3.5e9)
    (low, high), *_ = ITU_PARAMETERS["concrete"]
    with pytest.raises(RadioMapError, match=f"defined for {low:g}-{high:g} GHz"):
        RadioMaterial("itu_concrete", 0.1).permittivity(high * 1e9 * 10)


def test_permittivity_at_both_ends_of_each_band():
    for kind, bands in ITU_PARAMETERS.items():
        for low, high in bands:
            for f_ghz in (low, high):  # the first band holding it, ends included
                eta = RadioMaterial(kind, 0.1).permittivity(f_ghz * 1e9)
                a, b, _, _ = next(p for (lo, hi), p in bands.items() if lo <= f_ghz <= hi)
                assert eta.real == pytest.approx(a * f_ghz**b)


# --- evaluation: intervals --------------------------------------------------------------------


def test_t_intervals_of_none_one_and_two_values():
    empty = t_interval([])
    assert np.isnan([empty.mean, empty.low, empty.high]).all()
    assert (empty.dof, empty.seeds, empty.episodes) == (0, 0, 0)
    one = t_interval([2.0])
    assert one.mean == 2.0 and np.isnan([one.low, one.high]).all()
    assert (one.dof, one.seeds, one.episodes) == (0, 1, 1)
    two = t_interval([1.0, 3.0])  # mean 2, s.e. 1, t(0.975, 1) = 12.706
    assert (two.low, two.high) == pytest.approx((2 - 12.7062, 2 + 12.7062), abs=1e-3)
    assert (two.dof, two.seeds, two.episodes) == (1, 2, 1)


def test_verdicts_at_zero_and_without_an_interval():
    assert verdict(t_interval([1.0])) == "within noise"
    assert verdict(Interval(1.0, 0.0, 2.0, 5, 2, 3)) == "within noise"
    assert verdict(Interval(-1.0, -2.0, 0.0, 5, 2, 3)) == "within noise"


def test_crossed_intervals_of_odd_tables():
    with pytest.raises(ValueError, match=r"needs a \[seeds, episodes\] table, got \(0, 3\)"):
        crossed_interval(np.empty((0, 3)))
    single = crossed_interval([[3.0]])  # one seed, one episode: a mean, no interval
    assert single.mean == 3.0 and np.isnan([single.low, single.high]).all()
    flat = crossed_interval(np.full((2, 3), 5.0))  # no spread: a zero-width interval
    assert (flat.low, flat.high) == (5.0, 5.0)


def test_crossed_interval_scales_with_its_table_and_crosses_two_episodes():
    table = np.array([[1.0, 4.0], [2.0, 7.0], [6.0, 5.0]])  # [3 seeds, 2 episodes]
    big, small = crossed_interval(table), crossed_interval(table / 100)
    assert (small.low, small.high, small.dof) == pytest.approx(
        (big.low / 100, big.high / 100, big.dof)
    )
    # By hand (the docstring's decomposition): not the t interval of the six values.
    s, e, mean = 3, 2, table.mean()
    ms_s = e * np.sum((table.mean(axis=1) - mean) ** 2) / (s - 1)
    ms_e = s * np.sum((table.mean(axis=0) - mean) ** 2) / (e - 1)
    residual = table - table.mean(axis=1)[:, None] - table.mean(axis=0)[None, :] + mean
    ms_r = np.sum(residual**2) / ((s - 1) * (e - 1))
    combined = max(ms_s + ms_e - ms_r, ms_r)
    dof = combined**2 / (ms_s**2 / (s - 1) + ms_e**2 / (e - 1) + ms_r**2 / ((s - 1) * (e - 1)))
    assert big.dof == pytest.approx(max(dof, 1))
    half = stats.t.ppf(0.975, big.dof) * np.sqrt(combined / (s * e))
    assert (big.low, big.high) == pytest.approx((mean - half, mean + half))


def test_a_one_seed_table_is_the_paired_t_interval_over_its_episodes():
    table = np.array([[1.0, 2.0, 4.0, 7.0]])
    crossed, paired = crossed_interval(table, 0.8), t_interval(table[0], 0.8)
    assert (crossed.low, crossed.high, crossed.dof) == (paired.low, paired.high, 3)
    assert (crossed.seeds, crossed.episodes) == (1, 4)


# --- propagation: the slab tables the kernels read ------------------------------------------


def test_slab_tables_are_read_only():
    concrete = RadioMaterial("itu_concrete", 0.2)
    assert not slab_tables((concrete,), 3.5e9).flags.writeable
    assert not interaction._slab_table(concrete, 3.5e9, 299_792_458.0 / 3.5e9).flags.writeable


# --- evaluation: the tables -------------------------------------------------------------------


def _frame(spec) -> pd.DataFrame:
    """Episodes: per (city, method, training seeds, episode seeds), normal metric values."""
    rng = np.random.default_rng(0)
    return pd.DataFrame(
        [
            {
                "city": c,
                "method": m,
                "train_seed": t,
                "seed": e,
                "coverage": float(rng.normal(50, 10)),
                "mean_rss_dbm": float(rng.normal(-80, 5)),
            }
            for c, m, seeds, episodes in spec
            for t in seeds
            for e in episodes
        ]
    )


def test_summaries_keep_the_first_appearance_order_and_their_confidence():
    frame = _frame([("x", "zeta", [0, 1, 2], range(2)), ("x", "alpha", [NO_SEED], range(5))])
    summary = summary_table(frame)
    assert summary["method"].tolist() == ["zeta", "alpha"]
    assert summary["episodes"].tolist() == [2, 5]
    narrow = summary_table(frame, confidence=0.5)
    width = summary["coverage_ci_high"] - summary["coverage_ci_low"]
    assert (narrow["coverage_ci_high"] - narrow["coverage_ci_low"])[0] < width[0]


def test_the_cross_city_table_by_hand():
    spec = [
        (c, m, s, range(3))
        for c in ("x", "y")
        for m, s in (("zeta", [0, 1, 2]), ("alpha", [NO_SEED]))
    ]
    frame = _frame(spec)
    table = cross_city_table(frame)
    assert table["method"].tolist() == ["zeta", "alpha"]
    assert city_average(frame, ["method"], ["coverage"])["method"].tolist()[0] == "zeta"
    assert city_spread(frame, ["method"], ["coverage"])["method"].tolist() == ["zeta", "alpha"]
    zeta = table.set_index("method").loc["zeta"]
    assert zeta["cities"] == 2
    own = frame[frame["method"] == "zeta"]
    per_seed = own.groupby(["train_seed", "city"])["coverage"].mean().groupby("train_seed").mean()
    expected = t_interval(per_seed.to_numpy())
    assert (zeta["coverage_ci_low"], zeta["coverage_ci_high"]) == pytest.approx(
        (expected.low, expected.high)
    )
    narrow = cross_city_table(frame, confidence=0.5).set_index("method").loc["zeta"]
    assert narrow["coverage_ci_high"] < zeta["coverage_ci_high"]


def test_paired_tables_skip_a_city_without_the_reference_and_unpaired_methods():
    frame = _frame(
        [
            ("x", "sparsepilot", [0, 1], range(3)),
            ("y", "zeta", [0, 1], range(3)),
            ("x", "zeta", [0, 1], range(3)),
            ("x", "late", [0, 1], range(10, 13)),
        ]
    )
    paired = paired_table(frame, metrics=("coverage",), confidence=0.5)
    assert sorted(zip(paired["city"], paired["method"])) == [("all", "zeta"), ("x", "zeta")]
    wide = paired_table(frame, metrics=("coverage",)).set_index("city").loc["x"]
    narrow = paired.set_index("city").loc["x"]
    assert narrow["ci_high"] - narrow["ci_low"] < wide["ci_high"] - wide["ci_low"]


def test_episode_metrics_give_every_column(town, small):
    from sparsepilot.evaluation.methods import policy_for
    from sparsepilot.evaluation.rollout import run_episode

    env = SparsePilotEnv(town, small)
    record = run_episode(env, METHODS["random"], policy_for(METHODS["random"], None, -1), seed=4)
    m = episode_metrics(
        dataclasses.replace(record, method="sparsepilot"),
        small.coverage.threshold_dbm,
        small.reward.percentile,
        floor_dbm=-140.0,
        load_users="all",
    )
    final, steps, users = record.steps[-1], len(record.steps), len(record.users)
    state = state_from_serving(
        final.best_rss_dbm,
        final.serving,
        record.n_transmitters,
        small.coverage.threshold_dbm,
        small.reward.percentile,
        floor_dbm=-140.0,
        load_users="all",
    )
    assert m["initial_coverage"] == pytest.approx(100 * record.initial_coverage)
    assert m["mean_rss_dbm"] == state.mean_rss_dbm and m["fairness"] == state.fairness
    assert m["invalid"] == sum(s.invalid for s in record.steps)
    assert m["measurements"] == record.probing_measurements > 0  # SparsePilot's: the probes
    assert m["measurement_share"] == pytest.approx(record.probing_measurements / (users * steps))
    full = episode_metrics(
        dataclasses.replace(record, method="greedy"),
        small.coverage.threshold_dbm,
        small.reward.percentile,
        floor_dbm=-140.0,
        load_users="all",
    )
    assert full["measurement_share"] == 1.0  # every user, every step
