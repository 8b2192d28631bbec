"""The theory study's measures (sparsepilot.evaluation.theory) on hand-made rollouts.

The rollout: a 2 x 2 grid, K_c = 1, K_u = 2, tau = -90 dBm, D_max = 60 dB, alpha = 0.7; six
users, located in cells 0, 0, 1, 1, 1, 2 (cell 3 is empty). Every expected value below is
worked out by hand in the comments.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sparsepilot.evaluation.theory import (
    Constants,
    ProbeStep,
    TheoryEpisode,
    cell_truth,
    hoeffding_radius,
    ideal_belief,
    lemma1_rows,
    lemma2_bound,
    lemma2_rows,
    record_episode,
    substitute_belief,
    theorem1_rows,
)

C = Constants(
    grid_size=2,
    cells_per_step=1,
    users_per_cell=2,
    threshold_dbm=-90.0,
    deficiency_max_db=60.0,
    alpha=0.7,
    delta=0.05,
)
CELLS = np.array([0, 0, 1, 1, 1, 2])
# Decision 0: cell 0 (-100, -80): o = 1/2, d = (10/60 + 0)/2 = 1/12, mu = 0.35 + 0.025 = 0.375;
# cell 1 (-120, -95, -70): o = 2/3, d = (30 + 5 + 0)/60/3 = 7/36, mu = 0.525; cell 2 (-60): 0.
RSS0 = np.array([-100.0, -80.0, -120.0, -95.0, -70.0, -60.0])
# Decision 1: cell 0 unchanged (0.375); cell 1 all covered (0); cell 2 (-120): o = 1,
# d = 1/2, mu = 0.85.
RSS1 = np.array([-100.0, -80.0, -60.0, -60.0, -60.0, -120.0])
PRIOR_O = 0.5


def _step(t, rss, selected, users, q, n, outage, deficiency, coverage, reward):
    outage, deficiency = np.array(outage, float), np.array(deficiency, float)
    return ProbeStep(
        t,
        rss,
        tuple(selected),
        tuple(users),
        np.array(q, float),
        np.array(n),
        outage,
        deficiency,
        outage,
        deficiency,
        coverage,
        reward,
    )


def _estimated():
    # t = 0 probes cell 1, users 2 and 4 (-120, -70): o = 1/2, d = 1/4, q~ = 0.35 + 0.075.
    s0 = _step(
        0,
        RSS0,
        [1],
        [2, 4],
        [0, 0.425, 0, 0],
        [0, 1, 0, 0],
        [PRIOR_O] * 4,
        [0, 0.25, 0, 0],
        0.4,
        1.0,
    )
    # t = 1 probes cell 0, both its users report: o = 1/2, d = 1/12, q~ = 0.375.
    s1 = _step(
        1,
        RSS1,
        [0],
        [0, 1],
        [0.375, 0.425, 0, 0],
        [1, 1, 0, 0],
        [PRIOR_O] * 4,
        [1 / 12, 0.25, 0, 0],
        0.5,
        2.0,
    )
    return TheoryEpisode("sparsepilot", "ucb", "estimated", 0, 7, CELLS, 0.3, (s0, s1))


def test_cell_truth_is_over_all_users_of_a_cell():
    truth = cell_truth(RSS0, CELLS, C)
    np.testing.assert_allclose(truth.outage[:3], [0.5, 2 / 3, 0.0])
    np.testing.assert_allclose(truth.deficiency[:3], [1 / 12, 7 / 36, 0.0])
    np.testing.assert_allclose(truth.mu[:3], [0.375, 0.525, 0.0])
    assert np.isnan(truth.mu[3]) and truth.users.tolist() == [2, 3, 1, 0]


def test_hoeffding_radius():
    assert hoeffding_radius(1, 0.05) == pytest.approx(math.sqrt(math.log(40) / 2))
    assert hoeffding_radius(4, 0.05, arms=100) == pytest.approx(math.sqrt(math.log(4000) / 8))
    assert np.isnan(hoeffding_radius(0, 0.05))


def test_lemma1_errors_by_hand():
    rows = lemma1_rows(_estimated(), C).set_index(["t", "cell"])
    assert list(rows.index) == [(0, 1), (1, 0), (1, 1)]
    first = rows.loc[(0, 1)]
    assert first["err_q"] == pytest.approx(0.1)  # |0.425 - 0.525|
    assert first["err_outage"] == pytest.approx(1 / 6)  # |1/2 - 2/3|
    assert first["err_deficiency"] == pytest.approx(1 / 18)  # |1/4 - 7/36|
    assert first["fresh"] and not first["complete"]  # two of its three users reported
    assert first["bound"] == pytest.approx(math.sqrt(math.log(2 * 4 / 0.05) / 2))
    assert first["bound_cell"] == pytest.approx(math.sqrt(math.log(2 / 0.05) / 2))
    stale = rows.loc[(1, 1)]  # not probed at t = 1; its users are all covered now
    assert not stale["fresh"]
    assert stale["err_q"] == pytest.approx(0.425)  # against mu(1) = 0
    assert stale["err_q_probed"] == pytest.approx(0.1)  # against mu at its probe, 0.525
    assert stale["err_outage"] == pytest.approx(0.5)
    assert stale["err_deficiency"] == pytest.approx(0.25)


def test_lemma1_error_is_zero_where_every_user_reported():
    row = lemma1_rows(_estimated(), C).set_index(["t", "cell"]).loc[(1, 0)]
    assert row["complete"]
    assert row["err_q"] == 0 and row["err_outage"] == 0 and row["err_deficiency"] == 0


def test_lemma2_regret_by_hand():
    rows = lemma2_rows(_estimated(), C)
    # t = 1: the oracle's top cell is cell 1 (0.525), the one probed: no regret.
    # t = 2: the oracle's is cell 2 (0.85), cell 0 (0.375) was probed: 0.475.
    np.testing.assert_allclose(rows["regret"], [0.0, 0.475])
    np.testing.assert_allclose(rows["cumulative"], [0.0, 0.475])
    np.testing.assert_allclose(rows["oracle_cumulative"], [0.525, 0.525 + 0.85])
    assert rows["overlap"].tolist() == [1, 0]
    # The lemma's fixed S*: mean mu = 0.375, 0.2625, 0.425 -> cell 2; regrets
    # 0.425 - 0.2625 and 0.425 - 0.375.
    np.testing.assert_allclose(rows["regret_fixed"], [0.1625, 0.05])
    np.testing.assert_allclose(rows["cumulative_fixed"], [0.1625, 0.2125])
    # At T = 2 the gaps to mu_(1) = 0.425 are 0.05 and 0.1625.
    log_term = math.log(2) / 0.05 + math.log(2) / 0.1625
    assert rows["bound_log"].iloc[-1] == pytest.approx(log_term)
    assert rows["bound_auer"].iloc[-1] == pytest.approx(
        8 * log_term + (1 + math.pi**2 / 3) * (0.05 + 0.1625)
    )
    assert rows["bound_log"].iloc[0] == 0  # ln 1


def test_lemma2_regret_is_zero_when_the_oracle_is_probed():
    e = _estimated()
    oracle = (
        e.steps[0],
        _step(
            1,
            RSS1,
            [2],
            [5],
            [0, 0.425, 0.85, 0],
            [0, 1, 1, 0],
            [PRIOR_O] * 4,
            [0, 0.25, 0.5, 0],
            0.5,
            2.0,
        ),
    )
    rows = lemma2_rows(TheoryEpisode("m", "ucb", "estimated", 0, 7, CELLS, 0.3, oracle), C)
    assert rows["cumulative"].tolist() == [0.0, 0.0]


def test_lemma2_bound_ignores_ties_and_small_grids():
    occupied = np.ones(4, bool)
    # mu_(2) = 0.5; the cell tied with it has no gap, the last one a gap of 0.5.
    assert lemma2_bound(np.array([0.9, 0.5, 0.5, 0.0]), occupied, 2, 5) == pytest.approx(
        (math.log(5) / 0.5, 8 * math.log(5) / 0.5 + (1 + math.pi**2 / 3) * 0.5)
    )
    assert lemma2_bound(np.array([0.9, 0.5, 0.5, 0.0]), occupied, 4, 5) == (0.0, 0.0)


def test_theorem1_pairs_ideal_with_estimated():
    est = _estimated()
    steps = tuple(
        ProbeStep(**{**s.__dict__, "coverage": c, "reward": r})
        for s, c, r in zip(est.steps, (0.5, 0.6), (1.0, 3.0))
    )
    ideal = TheoryEpisode("sparsepilot", "ucb", "ideal-probed", 0, 7, CELLS, 0.3, steps)
    other = TheoryEpisode("sparsepilot", "ucb", "ideal-probed", 0, 8, CELLS, 0.3, steps)
    rows = theorem1_rows([est, ideal, other], C)  # seed 8 has no estimated twin
    assert len(rows) == 1
    row = rows.iloc[0]
    assert row["coverage_gap"] == pytest.approx(10.0)  # 60 % - 50 %
    assert row["return_gap"] == pytest.approx(1.0)  # (1 + 3) - (1 + 2)
    # t = 0: only cell 1 probed, error (1/6 + 1/18)/2 = 1/9; t = 1: cells 0 and 1 with
    # weights 2/5 and 3/5 (their users), errors 0 and (1/2 + 1/4)/2.
    assert row["belief_error"] == pytest.approx((1 / 9 + 0.6 * 0.375) / 2)
    radius = math.sqrt(math.log(2 * 4 / 0.05) / 2)  # n = 1 everywhere
    assert row["term"] == pytest.approx(radius)
    assert row["lb_needed"] == pytest.approx(10.0 / radius)
    # The same errors weighted by user density over all occupied cells (3 of 6 users).
    assert row["distance"] == pytest.approx((0.5 / 9 + 0.5 * 0.375) / 2)


def test_ideal_belief_readings():
    truth = cell_truth(RSS0, CELLS, C)
    o, d = np.full(4, 0.5), np.zeros(4)
    n = np.array([0, 1, 0, 0])
    po, pd_ = ideal_belief(o, d, n, truth, "ideal-probed")
    np.testing.assert_allclose(po, [0.5, 2 / 3, 0.5, 0.5])
    np.testing.assert_allclose(pd_, [0, 7 / 36, 0, 0])
    oo, od = ideal_belief(o, d, n, truth, "ideal-occupied")
    np.testing.assert_allclose(oo, [0.5, 2 / 3, 0.0, 0.5])  # cell 3 is empty: the prior
    np.testing.assert_allclose(od, [1 / 12, 7 / 36, 0, 0])
    np.testing.assert_array_equal(ideal_belief(o, d, n, truth, "estimated")[0], o)
    with pytest.raises(ValueError):
        ideal_belief(o, d, n, truth, "oracle")


def test_substitute_belief_rewrites_only_outage_and_deficiency():
    head = np.arange(5, dtype=np.float32)
    belief = np.stack([np.full(4, 0.5), np.zeros(4), np.ones(4)], axis=-1)  # per cell o, d, u
    obs = np.concatenate([head, belief.reshape(2, 2, 3).ravel()]).astype(np.float32)
    new = substitute_belief(obs, np.array([0.1, 0.2, 0.3, 0.4]), np.array([1, 2, 3, 4]) / 10, 2)
    np.testing.assert_array_equal(new[:5], head)
    tail = new[5:].reshape(4, 3)
    np.testing.assert_allclose(tail[:, 0], [0.1, 0.2, 0.3, 0.4])
    np.testing.assert_allclose(tail[:, 1], [0.1, 0.2, 0.3, 0.4])
    np.testing.assert_array_equal(tail[:, 2], 1.0)
    assert obs[5] == 0.5  # the input is not changed


class _Still:
    """A policy that never moves and keeps what it was shown."""

    def __init__(self):
        self.seen = []

    def reset(self, rng, view):
        pass

    def act(self, observation, view):
        self.seen.append(observation)
        return np.zeros(15, np.float32)


def test_recorder_shows_the_ideal_belief_and_leaves_the_env_alone(town, small):
    from sparsepilot.env.sparsepilot_env import SparsePilotEnv

    p = small.replace("episode", horizon=2)
    c = Constants.from_params(p)
    env = SparsePilotEnv(town, p)
    policy = _Still()
    ideal = record_episode(env, policy, 3, c, "ideal-probed")
    estimated = record_episode(env, _Still(), 3, c, "estimated")
    m = c.n_cells
    for step, shown in zip(ideal.steps, policy.seen):
        truth = cell_truth(step.rss_dbm, ideal.user_cells, c)
        probed = step.n >= 1
        tail = shown[-3 * m :].reshape(m, 3)
        np.testing.assert_allclose(tail[probed, 0], truth.outage[probed], atol=1e-6)
        np.testing.assert_allclose(tail[probed, 1], truth.deficiency[probed], atol=1e-6)
        np.testing.assert_allclose(tail[:, 2], 1 / np.sqrt(step.n + 1), atol=1e-6)
    # The policy does not move, so both runs meet the same states and probe the same cells.
    for a, b in zip(ideal.steps, estimated.steps):
        assert a.selected == b.selected
        np.testing.assert_array_equal(a.q, b.q)
        np.testing.assert_array_equal(a.outage, b.outage)
    assert lemma1_rows(estimated, c)["err_q"].notna().all()


def test_seed_episode_interval_and_interval_by():
    import pandas as pd

    from sparsepilot.evaluation.theory import interval_by, seed_episode_interval

    frame = pd.DataFrame(
        {
            "train_seed": [0, 0, 0, 1, 1],
            "seed": [1, 2, 3, 1, 2],
            "x": [1.0, 2.0, 3.0, 5.0, 7.0],
            "n": [1, 1, 2, 1, 2],
        }
    )
    one = seed_episode_interval(frame[frame["train_seed"] == 0], "x")
    assert one.mean == pytest.approx(2.0) and one.episodes == 3  # a t interval over episodes
    both = seed_episode_interval(frame, "x")  # only the episodes both seeds ran: 1 and 2
    assert both.mean == pytest.approx((1 + 2 + 5 + 7) / 4) and both.episodes == 2
    table = interval_by(frame, "x").set_index("n")
    assert table.loc[1, "mean"] == pytest.approx((1 + 2 + 5) / 3)
    assert table.loc[2, "episodes"] == 2 and table.loc[2, "rows"] == 2


def test_theory_figure_from_the_tables(tmp_path):
    from sparsepilot.figures.theory import make_theory

    est = _estimated()
    ideal = TheoryEpisode("sparsepilot", "ucb", "ideal-probed", 0, 7, CELLS, 0.3, est.steps)
    lemma1_rows(est, C).to_parquet(tmp_path / "lemma1.parquet")
    lemma2_rows(est, C).to_parquet(tmp_path / "lemma2.parquet")
    theorem1_rows([est, ideal], C).to_parquet(tmp_path / "theorem1.parquet")
    paths = make_theory(tmp_path, tmp_path / "out", source=tmp_path, delta=0.05, cells=4)
    assert [p.name for p in paths] == ["theory.pdf", "theory.png"]
    assert all(p.stat().st_size > 0 for p in paths)


def test_theory_figure_names_the_missing_study(tmp_path):
    from sparsepilot.errors import ArtifactError
    from sparsepilot.figures.theory import make_theory

    with pytest.raises(ArtifactError, match="run 'sparsepilot eval --study theory' first"):
        make_theory(tmp_path, tmp_path / "out")


# --- the study (sparsepilot.studies.theory) ----------------------------------------------


@pytest.fixture(scope="module")
def trained(town_artifacts, small, tmp_path_factory):
    """An artifact root with the test town and a tiny SparsePilot model (seed 0) only."""
    from sparsepilot.agents.train import train_method

    root = tmp_path_factory.mktemp("theory")
    for folder in ("scenes", "radiomaps"):
        (root / folder).symlink_to(town_artifacts / folder)
    train_method("sparsepilot", "town", small.replace("sac", seeds=(0,)), root, seed=0, steps=60)
    return root


def _theory(params, root, **request):
    from sparsepilot.artifacts import ArtifactLayout
    from sparsepilot.executor import SerialExecutor
    from sparsepilot.studies.registry import run_study
    from sparsepilot.studies.result import StudyRequest

    return run_study(
        params, ArtifactLayout(root), SerialExecutor(), StudyRequest("theory", **request)
    )


def test_the_study_writes_its_tables_with_a_manifest_of_its_parameters(trained, small, tmp_path):
    import pandas as pd

    from sparsepilot.artifacts import verify_artifact
    from sparsepilot.figures.theory import make_theory

    p = small.replace("sac", seeds=(0,)).replace("theory", delta=0.1)
    result = _theory(p, trained, cities=("town",), episodes=1)
    manifest = verify_artifact(result.directory)
    assert {
        "lemma1.parquet",
        "lemma2.parquet",
        "theorem1.parquet",
        "episodes.parquet",
        "table.md",
    } == set(manifest["files"])
    assert manifest["stage"] == "theory" and set(manifest["inputs"]["models"]) == {"sparsepilot"}
    # theory.delta of the parameters reaches the study, its tables and its record.
    assert manifest["params"]["theory"] == {"delta": 0.1}
    assert result.tables[0][0].startswith("Lemma 1 (delta = 0.1, N_g = 10)")
    assert "delta = 0.1" in (result.directory / "table.md").read_text()
    # The random-probing model is not trained: its run is left out, and said so.
    [warning] = result.warnings
    assert (
        "sparsepilot-random seed 0" in warning
        and "sparsepilot train --method sparsepilot-random --train-seed 0" in warning
    )
    episodes = pd.read_parquet(result.directory / "episodes.parquet")
    assert sorted(set(zip(episodes["method"], episodes["belief"]))) == [
        ("sparsepilot", "estimated"),
        ("sparsepilot", "ideal-occupied"),
        ("sparsepilot", "ideal-probed"),
        ("sparsepilot-epsilon", "estimated"),
    ]
    # The figure takes delta from the study's manifest.
    assert [p.name for p in make_theory(trained, tmp_path)] == ["theory.pdf", "theory.png"]


def test_the_study_runs_in_one_city(small, tmp_path):
    from sparsepilot.errors import ConfigError

    with pytest.raises(ConfigError, match="runs in one city, not 2"):
        _theory(small, tmp_path, cities=("town", "raleigh"))
    assert not any(tmp_path.iterdir())


def test_lemma2_table_fits_the_rate_constant_instead_of_counting_it_as_a_bound():
    """Lemma 2 gives its rate up to an unstated constant: the table fits the constant
    (least squares over t > 1) and counts no episode as exceeding the rate."""
    import pandas as pd

    from sparsepilot.studies.theory_tables import lemma2_tables

    rows = []
    for seed in range(3):
        for t in range(1, 6):
            rate = (seed + 1.0) * math.log(t)
            rows.append(
                {
                    "probing": "ucb",
                    "train_seed": 0,
                    "seed": seed,
                    "t": t,
                    "bound_log": rate,
                    "cumulative": 0.25 * rate,  # the regret grows at the rate, constant 0.25
                    "cumulative_fixed": 0.25 * rate,
                    "regret": 0.1,
                    "overlap": 0.5,
                    "oracle_cumulative": 2.0,
                    "bound_auer": 100.0,
                }
            )
    table = lemma2_tables(pd.DataFrame(rows), C)[0][1]
    assert table.loc[0, "rate's constant, fitted"] == "0.250"
    assert not any("R_T >" in column for column in table.columns)
