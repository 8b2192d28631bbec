"""The evaluation stage: methods, metrics, paired seeds, studies, tables, logs, CLI."""

from __future__ import annotations

import json
import math

import gymnasium
import numpy as np
import pandas as pd
import pytest
from scipy import stats
from typer.testing import CliRunner

from sparsepilot.cli import app
from sparsepilot.env import ENV_ID
from sparsepilot.errors import ArtifactError
from sparsepilot.evaluation.metrics import (
    METRICS,
    episode_metrics,
    paired_differences,
    paired_table,
    summary_table,
)
from sparsepilot.evaluation.replay import check_replay, replay_metrics
from sparsepilot.evaluation.stage import (
    _metrics_by_row,
    _metrics_json,
    evaluate_study,
    study_tables,
)
from sparsepilot.evaluation.stats import crossed_interval, verdict
from sparsepilot.evaluation.studies import STUDY_NAMES, studies_from_params
from sparsepilot.logs import read_log
from sparsepilot.methods import METHODS, check_methods

BASELINES = ["static", "random", "greedy", "open-loop", "closed-loop"]


@pytest.fixture(scope="module")
def artifacts(town_artifacts):
    return town_artifacts


@pytest.fixture(scope="module")
def baseline_run(artifacts, small):
    study = studies_from_params(small)["cross-city"]
    return evaluate_study(
        study, small, artifacts, cities=["town"], methods=BASELINES, episodes=3, seed=50
    )


def test_every_method_meets_the_same_users_and_start(baseline_run):
    frame = baseline_run.episodes
    assert len(frame) == len(BASELINES) * 3
    start = frame.pivot(index="seed", columns="method", values="initial_coverage")
    assert (start.nunique(axis=1) == 1).all()  # paired: one start per seed
    static = frame[frame["method"] == "static"]
    np.testing.assert_allclose(static["coverage_gain"], 0.0)
    assert (static["measurements"] == 0).all()


def test_measurements_are_charged_by_what_a_method_consumes(baseline_run, small):
    frame = baseline_run.episodes.set_index("method")
    full = small.episode.n_users * small.episode.horizon
    assert (frame.loc["greedy", "measurements"] == full).all()
    assert (frame.loc["closed-loop", "measurements"] == full).all()
    assert (frame.loc["open-loop", "measurements"] == small.episode.n_users).all()
    assert METHODS["sparsepilot"].measurements(23, 150, 5) == 23


def test_tables_and_manifest_are_written(baseline_run):
    out = baseline_run.directory
    for name in (
        "episodes.parquet",
        "summary.csv",
        "paired.csv",
        "tables.md",
        "tables.tex",
        "manifest.json",
    ):
        assert (out / name).is_file(), name
    summary = pd.read_csv(out / "summary.csv")
    static = summary[summary["method"] == "static"].iloc[0]
    episodes = baseline_run.episodes[baseline_run.episodes["method"] == "static"]
    assert static["coverage_mean"] == pytest.approx(episodes["coverage"].mean())
    assert static["coverage_std"] == pytest.approx(episodes["coverage"].std(ddof=1))
    assert "± " in (out / "tables.md").read_text()
    assert r"\pm" in (out / "tables.tex").read_text()
    # One metrics file per method, each with the same few figures (dvc metrics' columns).
    metrics = {f.stem: json.loads(f.read_text()) for f in (out / "metrics").glob("*.json")}
    assert set(metrics) == set(BASELINES)
    assert metrics["static"]["coverage"] == round(static["coverage_mean"], 2)
    assert {key for figures in metrics.values() for key in figures} <= {
        "coverage",
        "reports",
        "lead",
    }


def test_log_replay_reproduces_the_table(baseline_run, artifacts):
    logs = sorted((artifacts / "logs" / "cross-city").glob("*.mcap"))
    assert len(logs) == len(BASELINES)
    for path in logs:
        log = read_log(path)
        assert len(log.episodes) == 3
        assert check_replay(replay_metrics(log), baseline_run.episodes).empty


def test_paired_difference_and_its_interval():
    frame = pd.DataFrame(
        {
            "city": "x",
            "seed": [0, 1, 2, 0, 1, 2],
            "method": ["sparsepilot"] * 3 + ["greedy"] * 3,
            "train_seed": [0] * 3 + [-1] * 3,
            "coverage": [50.0, 60.0, 70.0, 40.0, 52.0, 58.0],
        }
    )
    row = paired_table(frame, metrics=("coverage",)).query("city == 'x'").iloc[0]
    d = np.array([-10.0, -8.0, -12.0])
    half = 4.302652729911275 * d.std(ddof=1) / np.sqrt(3)  # t(0.975, 2)
    assert row["mean_diff"] == pytest.approx(-10.0)
    assert row["ci_low"] == pytest.approx(-10.0 - half)
    assert row["ci_high"] == pytest.approx(-10.0 + half)


def _seeded(rng, seeds, episodes, effect):
    """Episodes of learned methods (``seeds`` each) and a baseline (one), paired."""
    rows = []
    for method, shift in effect.items():
        for k in seeds if method != "static" else [-1]:
            seed_effect = rng.normal(0, 2) if k >= 0 else 0.0
            for e in range(episodes):
                rows.append(
                    {
                        "city": "x",
                        "method": method,
                        "train_seed": k,
                        "seed": e,
                        "coverage": 50 + shift + seed_effect + e % 5 + rng.normal(0, 1),
                    }
                )
    return pd.DataFrame(rows)


def test_tables_over_training_seeds():
    frame = _seeded(
        np.random.default_rng(0),
        [0, 1, 2],
        10,
        {"sparsepilot": 10.0, "sparsepilot-random": 5.0, "static": 0.0},
    )
    summary = summary_table(frame).set_index("method")
    per_seed = frame[frame.method == "sparsepilot"].groupby("train_seed")["coverage"]
    means = per_seed.mean().to_numpy()
    half = 4.302652729911275 * means.std(ddof=1) / np.sqrt(3)
    row = summary.loc["sparsepilot"]
    assert row["coverage_mean"] == pytest.approx(means.mean())
    assert (row["coverage_ci_low"], row["coverage_ci_high"]) == pytest.approx(
        (means.mean() - half, means.mean() + half)
    )
    assert row["coverage_std"] == pytest.approx(per_seed.std(ddof=1).mean())
    assert row["seeds"] == 3 and row["episodes"] == 10
    assert np.isnan(summary.loc["static", "coverage_ci_low"])  # a baseline: no seeds
    # Learned vs learned pair by seed; a baseline pairs with every seed of the other.
    paired = paired_table(frame, metrics=("coverage",)).query("city == 'x'").set_index("method")
    assert paired.loc["sparsepilot-random", "seeds"] == 3
    assert paired.loc["static", "pairs"] == 10 and paired.loc["static", "seeds"] == 3
    table = paired_differences(frame, "static", "sparsepilot", "coverage", ["city", "seed"])
    assert table.shape == (3, 10)
    assert paired.loc["static", "mean_diff"] == pytest.approx(table.to_numpy().mean())
    assert paired.loc["static", "ci_high"] < 0  # 10 points below, whatever the seed


def test_crossed_interval_by_hand_and_its_coverage():
    table = np.array([[1.0, 2.0, 4.0], [3.0, 3.0, 6.0]])
    # Grand mean 19/6; MS_seeds = 3 * sum((m_s - 19/6)^2) / 1; MS_episodes = 2 * ... / 2.
    m = table.mean()
    ms_s = 3 * np.sum((table.mean(1) - m) ** 2)
    ms_e = 2 * np.sum((table.mean(0) - m) ** 2) / 2
    resid = table - table.mean(1, keepdims=True) - table.mean(0, keepdims=True) + m
    ms_r = np.sum(resid**2) / 2
    var = (ms_s + ms_e - ms_r) / 6
    dof = (ms_s + ms_e - ms_r) ** 2 / (ms_s**2 + ms_e**2 / 2 + ms_r**2 / 2)
    interval = crossed_interval(table)
    assert interval.mean == pytest.approx(m) and interval.dof == pytest.approx(dof)
    assert interval.high - m == pytest.approx(stats.t.ppf(0.975, dof) * np.sqrt(var))
    # One seed: the paired t interval over episodes.
    one = crossed_interval(table[:1])
    assert one.high - one.mean == pytest.approx(
        stats.t.ppf(0.975, 2) * table[0].std(ddof=1) / np.sqrt(3)
    )
    # It covers the true mean about 95 % of the time with seed, episode and residual noise
    # (counting seeds as episodes would undercover badly: seeds move every episode).
    rng = np.random.default_rng(1)
    hits = [
        crossed_interval(
            rng.normal(0, 2, (3, 1)) + rng.normal(0, 4, (1, 20)) + rng.normal(0, 1, (3, 20))
        ).excludes_zero
        for _ in range(2000)
    ]
    assert 1 - np.mean(hits) == pytest.approx(0.95, abs=0.02)
    assert verdict(crossed_interval(table + 20)) == "reproduces"
    assert verdict(crossed_interval(-table - 20)) == "does not reproduce"
    assert verdict(crossed_interval(table - m)) == "within noise"


def test_crossed_interval_dof_never_below_its_smallest_mean_square():
    # Two seeds apart by 4 pp over a noisy residual: MS_s + MS_e - MS_r is small beside the
    # squares Satterthwaite divides by, so its raw degrees of freedom fall below one (0.49
    # here, a t quantile of 190); the interval uses the seeds' one.
    rng = np.random.default_rng(1)
    table = np.array([[4.0], [0.0]]) + rng.normal(0, 12, (2, 20))
    s, e = table.shape
    m = table.mean()
    ms_s = e * np.sum((table.mean(1) - m) ** 2)
    ms_e = s * np.sum((table.mean(0) - m) ** 2) / (e - 1)
    resid = table - table.mean(1, keepdims=True) - table.mean(0, keepdims=True) + m
    ms_r = np.sum(resid**2) / (e - 1)
    combined = max(ms_s + ms_e - ms_r, ms_r)
    raw = combined**2 / (ms_s**2 + ms_e**2 / (e - 1) + ms_r**2 / (e - 1))
    assert raw < 1
    interval = crossed_interval(table)
    assert interval.dof == 1
    assert interval.high - m == pytest.approx(stats.t.ppf(0.975, 1) * np.sqrt(combined / (s * e)))


def test_episode_metrics_from_a_record(town, small):
    from sparsepilot.evaluation.methods import policy_for
    from sparsepilot.evaluation.rollout import run_episode

    env = gymnasium.make(ENV_ID, scene=town, params=small)
    record = run_episode(env, METHODS["random"], policy_for(METHODS["random"], None, -1), seed=4)
    m = episode_metrics(
        record,
        small.coverage.threshold_dbm,
        small.reward.percentile,
        floor_dbm=-140.0,
        load_users="all",
    )
    final = record.steps[-1]
    covered = final.best_rss_dbm >= small.coverage.threshold_dbm
    assert m["coverage"] == pytest.approx(100 * covered.mean())
    # The return term by term: every term of the reward, summing to the return.
    from sparsepilot.evaluation.metrics import REWARD_TERMS

    assert set(final.reward_terms) - {"total"} == set(REWARD_TERMS)
    assert sum(m[f"return_{t}"] for t in REWARD_TERMS) == pytest.approx(m["reward"])
    assert m["final_z_m"] == pytest.approx(final.uavs[:, 2].mean())
    assert m["final_radius_m"] == pytest.approx(np.hypot(*final.uavs[:, :2].T).mean())
    assert m["coverage_gain"] == pytest.approx(100 * (covered.mean() - record.initial_coverage))
    assert m["p10_rss_dbm"] == pytest.approx(np.percentile(final.best_rss_dbm, 10))
    assert m["reward"] == pytest.approx(sum(s.reward for s in record.steps))
    assert m["measurements"] == 0  # Random consumes no feedback
    # Loads by both definitions: every user heard (all) or covered ones only.
    assert m["load_variance"] == m["load_variance_all"]
    heard = final.best_rss_dbm > -140.0
    loads = np.bincount(final.serving[heard], minlength=record.n_transmitters)
    assert m["load_variance_all"] == pytest.approx(np.var(loads[loads > 0]))
    loads = np.bincount(final.serving[covered], minlength=record.n_transmitters)
    assert m["load_variance_covered"] == pytest.approx(np.var(loads[loads > 0]))
    # The probes come before each decision; none follows the last.
    assert m["distinct_cells"] == len({c for s in record.steps for c in s.probed_cells})


def _same(a, b) -> bool:
    return a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))


def test_a_wrapped_environment_records_the_same_episode(town, small):
    """The rollout reads the privileged state through ``env.unwrapped``: under
    ``gymnasium.make``'s wrappers and RecordEpisodeStatistics it records the raw
    environment's episode exactly, and the wrapper sees every step of it."""
    from sparsepilot.env.sparsepilot_env import SparsePilotEnv
    from sparsepilot.evaluation.methods import policy_for
    from sparsepilot.evaluation.rollout import run_episode

    raw = SparsePilotEnv(town, small)
    wrapped = gymnasium.wrappers.RecordEpisodeStatistics(
        gymnasium.make(ENV_ID, scene=town, params=small)
    )
    assert wrapped.unwrapped is not wrapped and isinstance(wrapped.unwrapped, SparsePilotEnv)
    for name in ("random", "closed-loop"):
        method = METHODS[name]
        want = run_episode(raw, method, policy_for(method, None, -1), seed=6)
        got = run_episode(wrapped, method, policy_for(method, None, -1), seed=6)
        metrics = [
            episode_metrics(
                r,
                small.coverage.threshold_dbm,
                small.reward.percentile,
                floor_dbm=small.radio.rss_clip_dbm[0],
                load_users=small.reward.load_users,
            )
            for r in (got, want)
        ]
        assert metrics[0].keys() == metrics[1].keys()
        assert all(_same(metrics[0][k], metrics[1][k]) for k in metrics[0]), name
        assert got.probing_measurements == want.probing_measurements > 0  # the reports
        np.testing.assert_array_equal(got.users, want.users)
        np.testing.assert_array_equal(got.initial_uavs, want.initial_uavs)
        assert got.initial_coverage == want.initial_coverage
        for a, b in zip(got.steps, want.steps, strict=True):
            for field in vars(b):
                x, y = getattr(a, field), getattr(b, field)
                if isinstance(y, np.ndarray):
                    np.testing.assert_array_equal(x, y)
                else:
                    assert x == y, field
        assert wrapped.length_queue[-1] == small.episode.horizon
        assert wrapped.return_queue[-1] == pytest.approx(sum(s.reward for s in want.steps))


def _study_episodes(
    study, rng: np.random.Generator, seeds=(0, 1), episodes: int = 3
) -> pd.DataFrame:
    """Made-up episodes of every city, variant, method and training seed of ``study``."""
    rows = []
    for variant in study.variants:
        for city in study.cities or ("a", "b"):
            for name in study.methods:
                for seed in seeds if METHODS[name].learned else [-1]:
                    rows += [
                        {
                            "study": study.name,
                            "city": city,
                            "method": name,
                            "variant": variant.name,
                            **variant.values,
                            "train_seed": seed,
                            "seed": e,
                            **{m: float(rng.normal(50, 10)) for m in METRICS},
                        }
                        for e in range(episodes)
                    ]
    return pd.DataFrame(rows)


@pytest.mark.parametrize("name", STUDY_NAMES)
def test_metrics_hold_a_few_short_headline_figures(params, name):
    """Each study, at the paper's sweep points, gives a few short keys, all numbers, two
    levels deep; written one file per row, ``dvc metrics show`` has three columns."""
    study = studies_from_params(params)[name]
    tables = study_tables(study, _study_episodes(study, np.random.default_rng(1))).data
    metrics = _metrics_json(study, tables)
    assert all(isinstance(rows, dict) for rows in metrics.values())
    flat = {f"{key}.{row}": value for key, rows in metrics.items() for row, value in rows.items()}
    assert all(type(v) is float and math.isfinite(v) for v in flat.values())
    assert len(flat) <= 30 and max(map(len, flat)) <= 40, (len(flat), max(flat, key=len))
    paired = tables.get("paired")
    reference = None if paired is None else paired["reference"].iloc[0]
    assert set(metrics) == (
        {"coverage"}
        | ({"reports"} if "measurements" in study.metrics else set())
        | ({"lead"} if reference else set())
    )
    variants = [v.name for v in study.variants]
    others = [m for m in study.methods if m != reference]
    main = tables.get("average", tables["summary"])
    if len(variants) == 1:  # by method
        assert list(metrics["coverage"]) == list(study.methods)
        assert metrics["coverage"] == {
            m: round(c, 2) for m, c in zip(main["method"], main["coverage_mean"])
        }
        if reference:
            assert set(metrics["lead"]) == set(others)
            for method in others:  # a paired mean difference, here of a complete design
                lead = metrics["coverage"][reference] - metrics["coverage"][method]
                assert metrics["lead"][method] == pytest.approx(lead, abs=0.011)
    elif len(study.methods) == 1:  # by variant
        assert list(metrics["coverage"]) == variants
    else:  # the reference's figures by variant, the differences by variant and method
        assert list(metrics["coverage"]) == variants
        assert set(metrics["lead"]) == {f"{v}/{m}" for v in variants for m in others}
    # Written one file per row: every file's keys are among the three figures.
    rows = _metrics_by_row(metrics)
    assert set(rows) == {row.replace("/", "_") for figures in metrics.values() for row in figures}
    assert {key for figures in rows.values() for key in figures} == set(metrics)
    for key, figures in metrics.items():
        for row, value in figures.items():
            assert rows[row.replace("/", "_")][key] == value


def test_missing_inputs_name_the_stage_to_run(artifacts, small, tmp_path):
    study = studies_from_params(small)["cross-city"]
    bare = tmp_path / "bare"  # the town's scene and radio maps, no models
    for stage in ("scenes", "radiomaps"):
        (bare / stage).mkdir(parents=True)
        (bare / stage / "town").symlink_to(artifacts / stage / "town")
    with pytest.raises(ArtifactError, match="sparsepilot train --method sparsepilot"):
        evaluate_study(study, small, bare, cities=["town"], methods=["sparsepilot"], episodes=1)
    with pytest.raises(ArtifactError, match="scenes build --city nowhere"):
        evaluate_study(study, small, artifacts, cities=["nowhere"], methods=["static"])
    with pytest.raises(ArtifactError, match="radiomap build --city empty"):
        (artifacts / "scenes" / "empty").mkdir(exist_ok=True)
        (artifacts / "scenes" / "empty" / "manifest.json").write_text("{}")
        evaluate_study(study, small, artifacts, cities=["empty"], methods=["static"])
    with pytest.raises(ArtifactError, match="eval --study cross-city"):
        evaluate_study(studies_from_params(small)["probing"], small, tmp_path)
    with pytest.raises(ValueError, match="unknown method"):
        check_methods(["ppo"])


def test_a_sweep_study_and_a_derived_study(artifacts, small, baseline_run):
    horizon = studies_from_params(small.replace("studies", horizons=[1, 3]))["horizon"]
    result = evaluate_study(
        horizon, small, artifacts, cities=["town"], methods=["greedy"], episodes=2, logs=False
    )
    frame = result.episodes
    assert sorted(frame["horizon"].unique()) == [1, 3]
    per_t = frame.groupby("horizon")["measurements"].first()
    assert per_t[1] * 3 == per_t[3]  # full feedback: N_u per step
    for t in (1, 3):
        figures = json.loads((result.directory / "metrics" / f"T={t}.json").read_text())
        assert figures["reports"] == per_t[t]
    fairness = evaluate_study(
        studies_from_params(small)["fairness"],
        small,
        artifacts,
        cities=["town"],
        methods=["static", "greedy"],
    )
    assert set(fairness.episodes["method"]) == {"static", "greedy"}
    assert "Jain" in (fairness.directory / "tables.md").read_text()


def test_cli_eval_and_its_errors(artifacts, small, tmp_path):
    runner = CliRunner()
    args = [
        "eval",
        "--city",
        "town",
        "--method",
        "static",
        "--method",
        "random",
        "--episodes",
        "2",
        "--artifacts",
        str(artifacts),
        "--no-logs",
        "--set",
        "scene.region_half_size_m=500",
        "--set",
        "radio.samples_per_tx=20000",
    ]
    result = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert "Static" in result.output
    bad = runner.invoke(app, ["eval", "--study", "nope", "--artifacts", str(tmp_path)])
    assert bad.exit_code == 1 and "--study 'nope'" in bad.output
    missing = runner.invoke(
        app, ["eval", "--city", "nowhere", "--method", "static", "--artifacts", str(artifacts)]
    )
    assert missing.exit_code == 1 and "scenes build --city nowhere" in missing.output


def test_variance_components_of_a_purely_additive_table_are_its_effects_variances():
    from sparsepilot.evaluation.stats import variance_components

    seeds = np.array([0.0, 1.0, 3.0])
    episodes = np.array([2.0, -1.0, 0.5, 4.0, -2.0])
    var_s, var_e, var_r = variance_components(seeds[:, None] + episodes[None, :])
    assert var_s == pytest.approx(seeds.var(ddof=1))
    assert var_e == pytest.approx(episodes.var(ddof=1))
    assert var_r == pytest.approx(0.0, abs=1e-12)


def test_seeds_to_resolve_grows_as_the_effect_shrinks_and_stops_at_the_episodes():
    from sparsepilot.evaluation.stats import seeds_to_resolve

    g = np.random.default_rng(0)
    table = g.normal(0.0, 1.0, (3, 1))[:, [0] * 20] * 4.0 + g.normal(0.0, 1.0, (3, 20))
    big, small = seeds_to_resolve(table, 20.0), seeds_to_resolve(table, 4.0)
    assert big is not None and small is not None and big <= small
    # An episode effect no number of seeds averages away: more episodes, not seeds.
    shared = g.normal(0.0, 30.0, (1, 20))[[0] * 3]
    assert seeds_to_resolve(shared + g.normal(0.0, 0.1, (3, 20)), 1.0) is None


def test_equivalence_holds_inside_the_margin_only():
    from sparsepilot.evaluation.stats import equivalence

    g = np.random.default_rng(1)
    near = 0.3 + g.normal(0.0, 1.0, (3, 40))
    same, interval = equivalence(near, 2.0)
    assert same and -2.0 < interval.low < interval.high < 2.0
    assert not equivalence(near + 5.0, 2.0)[0]
    # The 90 % interval of the two one-sided tests is inside the 95 % one.
    wide = crossed_interval(near)
    assert wide.low < interval.low and interval.high < wide.high


def test_an_interval_holding_zero_and_the_papers_effect_is_underpowered():
    from sparsepilot.evaluation.stats import Interval

    holding = Interval(1.0, -3.0, 5.0, 10, 3, 20)
    assert verdict(holding) == "within noise"
    assert verdict(holding, effect=4.0) == "underpowered"
    assert verdict(holding, effect=6.0) == "within noise"  # the paper's effect excluded
    assert verdict(Interval(3.0, 1.0, 5.0, 10, 3, 20), effect=4.0) == "reproduces"
