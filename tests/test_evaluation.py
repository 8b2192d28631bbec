"""The evaluation stage: methods, metrics, paired seeds, studies, tables, logs, CLI."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from sparsepilot.cli import app
from sparsepilot.errors import ArtifactError
from sparsepilot.evaluation.methods import METHODS, check_methods
from sparsepilot.evaluation.metrics import episode_metrics, paired_table
from sparsepilot.evaluation.stage import evaluate_study
from sparsepilot.evaluation.studies import studies_from_params
from sparsepilot.logs import check_replay, read_log, replay_metrics

BASELINES = ["static", "random", "greedy", "open-loop", "closed-loop"]


@pytest.fixture(scope="module")
def artifacts(town, small):
    from sparsepilot.propagation.stage import build_bs_maps

    root = town.directory.parents[1]
    build_bs_maps(town.directory, root / "radiomaps" / "town", small.radio, small.coverage,
                  ["paper"])
    return root


@pytest.fixture(scope="module")
def baseline_run(artifacts, small):
    study = studies_from_params(small)["cross-city"]
    return evaluate_study(study, small, artifacts, cities=["town"], methods=BASELINES,
                          episodes=3, seed=50)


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
    for name in ("episodes.parquet", "summary.csv", "paired.csv", "tables.md", "tables.tex",
                 "metrics.json", "manifest.json"):
        assert (out / name).is_file(), name
    summary = pd.read_csv(out / "summary.csv")
    static = summary[summary["method"] == "static"].iloc[0]
    episodes = baseline_run.episodes[baseline_run.episodes["method"] == "static"]
    assert static["coverage_mean"] == pytest.approx(episodes["coverage"].mean())
    assert static["coverage_std"] == pytest.approx(episodes["coverage"].std(ddof=1))
    assert "± " in (out / "tables.md").read_text()
    assert r"\pm" in (out / "tables.tex").read_text()
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics["city=town"]) == set(BASELINES)


def test_log_replay_reproduces_the_table(baseline_run, artifacts):
    logs = sorted((artifacts / "logs" / "cross-city").glob("*.mcap"))
    assert len(logs) == len(BASELINES)
    for path in logs:
        log = read_log(path)
        assert len(log.episodes) == 3
        assert check_replay(replay_metrics(log), baseline_run.episodes).empty


def test_paired_difference_and_its_interval():
    frame = pd.DataFrame({"city": "x", "seed": [0, 1, 2, 0, 1, 2],
                          "method": ["sparsepilot"] * 3 + ["greedy"] * 3,
                          "coverage": [50.0, 60.0, 70.0, 40.0, 52.0, 58.0]})
    row = paired_table(frame, metrics=("coverage",)).query("city == 'x'").iloc[0]
    d = np.array([-10.0, -8.0, -12.0])
    half = 4.302652729911275 * d.std(ddof=1) / np.sqrt(3)  # t(0.975, 2)
    assert row["mean_diff"] == pytest.approx(-10.0)
    assert row["ci_low"] == pytest.approx(-10.0 - half)
    assert row["ci_high"] == pytest.approx(-10.0 + half)


def test_episode_metrics_from_a_record(town, small):
    from sparsepilot.env.sparsepilot_env import SparsePilotEnv
    from sparsepilot.evaluation.methods import policy_for
    from sparsepilot.evaluation.rollout import run_episode

    env = SparsePilotEnv(town, small)
    record = run_episode(env, METHODS["random"], policy_for(METHODS["random"], None), seed=4)
    m = episode_metrics(record, small.coverage.threshold_dbm, small.reward.percentile)
    final = record.steps[-1]
    covered = final.best_rss_dbm >= small.coverage.threshold_dbm
    assert m["coverage"] == pytest.approx(100 * covered.mean())
    assert m["coverage_gain"] == pytest.approx(100 * (covered.mean() - record.initial_coverage))
    assert m["p10_rss_dbm"] == pytest.approx(np.percentile(final.best_rss_dbm, 10))
    assert m["reward"] == pytest.approx(sum(s.reward for s in record.steps))
    assert m["measurements"] == 0  # Random consumes no feedback


def test_missing_inputs_name_the_stage_to_run(artifacts, small, tmp_path):
    study = studies_from_params(small)["cross-city"]
    bare = tmp_path / "bare"  # the town's scene and radio maps, no models
    for stage in ("scenes", "radiomaps"):
        (bare / stage).mkdir(parents=True)
        (bare / stage / "town").symlink_to(artifacts / stage / "town")
    with pytest.raises(ArtifactError, match="sparsepilot train --method sparsepilot"):
        evaluate_study(study, small, bare, cities=["town"], methods=["sparsepilot"],
                       episodes=1)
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
    result = evaluate_study(horizon, small, artifacts, cities=["town"], methods=["greedy"],
                            episodes=2, logs=False)
    frame = result.episodes
    assert sorted(frame["horizon"].unique()) == [1, 3]
    per_t = frame.groupby("horizon")["measurements"].first()
    assert per_t[1] * 3 == per_t[3]  # full feedback: N_u per step
    fairness = evaluate_study(studies_from_params(small)["fairness"], small, artifacts,
                              cities=["town"], methods=["static", "greedy"])
    assert set(fairness.episodes["method"]) == {"static", "greedy"}
    assert "Jain" in (fairness.directory / "tables.md").read_text()


def test_cli_eval_and_its_errors(artifacts, small, tmp_path):
    runner = CliRunner()
    args = ["eval", "--city", "town", "--methods", "static,random", "--episodes", "2",
            "--artifacts", str(artifacts), "--no-logs", "--set", "scene.region_half_size_m=500",
            "--set", "radio.samples_per_tx=20000"]
    result = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert "Static" in result.output
    bad = runner.invoke(app, ["eval", "--study", "nope", "--artifacts", str(tmp_path)])
    assert bad.exit_code == 1 and "--study 'nope'" in bad.output
    missing = runner.invoke(app, ["eval", "--city", "nowhere", "--methods", "static",
                                  "--artifacts", str(artifacts)])
    assert missing.exit_code == 1 and "scenes build --city nowhere" in missing.output
