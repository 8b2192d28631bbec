"""Experiments (``pipeline/profiles/experiment-*.yaml``): valid overrides of the parameters,
refused when ill-formed, and the training-city gap computed as it says
(``sparsepilot.studies.experiments``)."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.config import load_params
from sparsepilot.errors import ArtifactError, ConfigError
from sparsepilot.evaluation.gaps import training_city_gap
from sparsepilot.evaluation.metrics import NO_SEED
from sparsepilot.evaluation.stats import crossed_interval
from sparsepilot.executor import SerialExecutor
from sparsepilot.studies.experiment_configs import EXPERIMENTS, experiment_params, experiments
from sparsepilot.studies.experiments import (
    belief_shares,
    contrast_pairs,
    contrasts,
    summary_rows,
)
from sparsepilot.studies.registry import run_study
from sparsepilot.studies.result import StudyRequest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", experiments())
def test_an_experiment_overrides_valid_parameters(name):
    base = load_params(profile="full")
    params = experiment_params(base, name)
    assert params.sac.seeds == params.experiment.seeds
    # A screen trains three seeds; the experiments that carry a verdict, five.
    assert len(params.sac.seeds) >= (5 if name in ("default", "layout-one") else 3)
    if name != "default":
        changes = yaml.safe_load(EXPERIMENTS.profile(name).read_text())
        for section, values in changes.items():
            for key, value in values.items():
                got = getattr(getattr(params, section), key)
                assert (list(got) if isinstance(got, tuple) else got) == value, (section, key)


def test_the_pipeline_runs_every_experiment():
    run = yaml.safe_load((ROOT / "pipeline" / "run.yaml").read_text())
    assert sorted(run["experiments"]) == sorted(experiments())


def test_layout_eval_pools_exactly_the_evaluation_episodes_layouts():
    params = experiment_params(load_params(profile="full"), "layout-eval")
    e = params.eval
    assert params.episode.layout_seeds == tuple(range(e.seed, e.seed + e.episodes))


def test_ill_formed_experiments_are_refused(params):
    with pytest.raises(ConfigError, match=r"no experiment is named 'nosuch'"):
        experiment_params(params, "nosuch")
    with pytest.raises(ConfigError, match=r"'static'.*train no model"):
        experiment_params(params.replace("experiment", trained=("static",)), "default")
    with pytest.raises(ConfigError, match=r"'sparsepilot-blind', which runs the 'sparsepilot'"):
        experiment_params(
            params.replace("experiment", trained=(), methods=("sparsepilot-blind",)), "default"
        )
    with pytest.raises(ConfigError, match=r"'nosuch', no method"):
        experiment_params(params.replace("experiment", methods=("nosuch",)), "default")
    with pytest.raises(ConfigError, match="seeds"):
        params.replace("experiment", seeds=())
    with pytest.raises(ConfigError, match=r"experiment.versus is 'nosuch', which names no"):
        experiment_params(params.replace("experiment", versus="nosuch"), "default")
    with pytest.raises(ConfigError, match=r"experiment.versus is 'default', which is the exp"):
        experiment_params(params.replace("experiment", versus="default"), "default")


def test_every_experiment_is_paired_with_one_that_exists(params):
    for name in experiments():
        other = experiment_params(params, name).experiment.versus
        assert other is None or (other in experiments() and other != name)
    assert experiment_params(params, "residual-coverage").experiment.versus == "residual"


def test_an_evaluation_without_its_models_names_the_command_that_trains_them(tmp_path):
    with pytest.raises(
        ArtifactError,
        match=r"no sparsepilot model for seed 0: run 'sparsepilot train --experiment layout-one'",
    ):
        run_study(
            load_params(profile="quick"),
            ArtifactLayout(tmp_path),
            SerialExecutor(),
            StudyRequest("experiment", experiment="layout-one"),
        )
    assert not (tmp_path / "experiments").exists()  # nothing half-made


def _episodes(values: dict[str, np.ndarray]) -> pd.DataFrame:
    """A frame of episodes: per city, coverage ``[seeds, episodes]``, seeds 1000 + e."""
    rows = []
    for city, table in values.items():
        for s, row in enumerate(table):
            for e, v in enumerate(row):
                rows.append(
                    {
                        "method": "sparsepilot",
                        "city": city,
                        "train_seed": s,
                        "seed": 1000 + e,
                        "coverage": float(v),
                        "reward": -float(v),
                    }
                )
    return pd.DataFrame(rows)


def test_training_city_gap_is_home_minus_the_other_cities_mean_paired():
    rng = np.random.default_rng(0)
    home, a, b = (rng.uniform(40, 90, (3, 4)) for _ in range(3))
    frame = _episodes({"raleigh": home, "atlanta": a, "boston": b})
    gap = training_city_gap(frame, "sparsepilot", "raleigh")
    expected = crossed_interval(home - (a + b) / 2)
    assert (gap.mean, gap.low, gap.high) == pytest.approx(
        (expected.mean, expected.low, expected.high)
    )
    assert gap.seeds == 3 and gap.episodes == 4
    alone = training_city_gap(frame[frame["city"] == "raleigh"], "sparsepilot", "raleigh")
    assert np.isnan(alone.mean)


def test_summary_rows_give_each_metric_with_its_crossed_interval():
    rng = np.random.default_rng(1)
    table = rng.uniform(40, 90, (3, 4))
    summary = summary_rows(_episodes({"raleigh": table}))
    (row,) = summary.to_dict("records")
    i = crossed_interval(table)
    assert (row["coverage"], row["coverage_low"], row["coverage_high"]) == pytest.approx(
        (i.mean, i.low, i.high)
    )
    assert row["reward"] == pytest.approx(-i.mean)
    assert row["train_seeds"] == 3 and row["episodes"] == 4


def _evaluated(layout: ArtifactLayout, name: str, frame: pd.DataFrame) -> None:
    """``frame`` written as the experiment ``name``'s evaluation (episodes and manifest)."""
    from sparsepilot.artifacts import write_manifest

    folder = layout.eval("experiment") / name
    folder.mkdir(parents=True)
    frame.to_parquet(folder / "episodes.parquet", index=False)
    write_manifest(
        folder, stage="experiment", inputs={}, params={"sac": {"train_city": "raleigh"}}, summary={}
    )


def test_the_summary_sets_each_experiment_beside_default_and_the_paper(tmp_path, params):
    from sparsepilot.studies.experiments_summary import paper_pattern

    rng = np.random.default_rng(2)
    base = {c: rng.uniform(40, 80, (5, 4)) for c in ("raleigh", "atlanta", "boston")}
    shared = {c: v + (12.0 if c == "raleigh" else 0.0) for c, v in base.items()}
    layout = ArtifactLayout(tmp_path)
    _evaluated(layout, "default", _episodes(base))
    _evaluated(layout, "layout-one", _episodes(shared))
    result = run_study(params, layout, SerialExecutor(), StudyRequest("experiments-summary"))
    values = pd.read_csv(result.directory / "values.csv").set_index("experiment")
    one = values.loc["layout-one"]
    # Only Raleigh moved, by 12 pp in every episode: its gain and the gap's are exactly 12.
    assert one["home_vs_default_mean"] == pytest.approx(12.0)
    assert one["gap_vs_default_mean"] == pytest.approx(12.0)
    gap = crossed_interval(shared["raleigh"] - (shared["atlanta"] + shared["boston"]) / 2)
    assert one["gap_mean"] == pytest.approx(gap.mean) and one["gap_low"] == pytest.approx(gap.low)
    assert np.isnan(values.loc["default", "gap_vs_default_mean"])
    paper = paper_pattern(ROOT / "pipeline" / "paper.yaml")
    assert paper["home"] == pytest.approx(89.60)
    assert paper["away"] == pytest.approx((7 * 63.08 - 89.60) / 6)
    table = (result.directory / "table.md").read_text()
    assert f"{paper['gap']:.2f}" in table and "paper (its default setting)" in table


def test_the_summary_without_an_evaluated_experiment_names_the_command(tmp_path, params):
    with pytest.raises(ArtifactError, match="sparsepilot eval --study experiment --experiment"):
        run_study(
            params, ArtifactLayout(tmp_path), SerialExecutor(), StudyRequest("experiments-summary")
        )
    assert not (tmp_path / "eval" / "experiments-summary").exists()


def test_contrasts_pair_a_learned_method_with_a_blind_deployment_by_episode():
    rng = np.random.default_rng(1)
    learned = {c: rng.uniform(40, 90, (3, 4)) for c in ("raleigh", "boston")}
    fixed = {c: rng.uniform(40, 90, (1, 4)) for c in ("raleigh", "boston")}
    frame = pd.concat(
        [
            _episodes(learned),
            _episodes(fixed).assign(method="fixed", train_seed=NO_SEED),
            _episodes(fixed).assign(method="planner-unknown", train_seed=NO_SEED),
        ]
    )
    assert contrast_pairs(frame) == [("sparsepilot", "fixed")]
    got = contrasts(frame).set_index("city")
    for city in ("raleigh", "boston"):
        want = crossed_interval(learned[city] - fixed[city])  # the fixed row for every seed
        assert got.loc[city, ["mean", "low", "high"]].tolist() == pytest.approx(
            [want.mean, want.low, want.high]
        )
        assert got.loc[city, "cities_at_or_above"] == int(want.mean >= 0)
        reward = crossed_interval(-learned[city] + fixed[city])  # the frame's reward: -coverage
        assert got.loc[city, "reward_mean"] == pytest.approx(reward.mean)
    mean = crossed_interval(
        (learned["raleigh"] + learned["boston"]) / 2 - (fixed["raleigh"] + fixed["boston"]) / 2
    )
    assert got.loc["all", "mean"] == pytest.approx(mean.mean)
    assert got.loc["all", "cities"] == 2
    assert got.loc["all", "cities_at_or_above"] == sum(
        np.mean(learned[c] - fixed[c]) >= 0 for c in ("raleigh", "boston")
    )


def test_the_belief_share_is_the_reports_value_over_perfect_information_s():
    rng = np.random.default_rng(2)
    blind = {c: rng.uniform(60, 80, (1, 20)) for c in ("raleigh", "boston")}
    planner = {c: blind[c] + rng.uniform(0, 4, (1, 20)) for c in blind}
    perfect = {c: blind[c] + rng.uniform(8, 12, (1, 20)) for c in blind}
    frame = pd.concat(
        _episodes(v).assign(method=m, train_seed=NO_SEED)
        for m, v in (
            ("belief-planner-blind", blind),
            ("belief-planner", planner),
            ("oracle-reach", perfect),
        )
    )
    got = belief_shares(frame).set_index("city")
    assert list(got["blind"].unique()) == ["belief-planner-blind"]  # no fixed: one row set
    for city in ("raleigh", "boston"):
        value, full = np.mean(planner[city] - blind[city]), np.mean(perfect[city] - blind[city])
        assert got.loc[city, "value"] == pytest.approx(value)
        assert got.loc[city, "perfect"] == pytest.approx(full)
        assert got.loc[city, "share"] == pytest.approx(value / full)
        assert got.loc[city, "share_low"] < value / full < got.loc[city, "share_high"]
    assert (
        0 < got.loc["all", "share_low"] < got.loc["all", "share"] < got.loc["all", "share_high"] < 1
    )


def test_the_reports_value_to_a_learned_controller_is_paired_by_training_seed(tmp_path, params):
    """SparsePilot against its no-report twin: a contrast of :func:`contrast_pairs`, paired
    by training seed and episode, which the summary sets apart in ``belief.csv``."""
    rng = np.random.default_rng(3)
    informed = {c: rng.uniform(40, 90, (3, 4)) for c in ("raleigh", "boston")}
    blind = {c: rng.uniform(40, 90, (3, 4)) for c in ("raleigh", "boston")}
    frame = pd.concat(
        [_episodes(informed), _episodes(blind).assign(method="sparsepilot-noinfo")],
        ignore_index=True,
    )
    assert ("sparsepilot", "sparsepilot-noinfo") in contrast_pairs(frame)
    paired = contrasts(frame)
    layout = ArtifactLayout(tmp_path)
    _evaluated(layout, "residual", frame)
    paired.to_csv(layout.eval("experiment") / "residual" / "contrasts.csv", index=False)
    result = run_study(params, layout, SerialExecutor(), StudyRequest("experiments-summary"))
    belief = pd.read_csv(result.directory / "belief.csv").set_index("city")
    want = crossed_interval(informed["raleigh"] - blind["raleigh"])  # seed by seed
    assert belief.loc["raleigh", ["mean", "low", "high"]].tolist() == pytest.approx(
        [want.mean, want.low, want.high]
    )
    assert set(belief["b"]) == {"sparsepilot-noinfo"}
    controller = result.directory / "controller.csv"
    assert not controller.exists() or "sparsepilot-noinfo" not in set(pd.read_csv(controller)["b"])
    assert (
        "The reports' value to a learned controller" in (result.directory / "table.md").read_text()
    )


def test_an_experiment_is_paired_with_the_one_it_changes_by_seed_and_episode(tmp_path, params):
    """``experiment.versus``: residual-cnn against residual, on the seeds both trained."""
    from sparsepilot.studies.experiments_summary import paired_experiments

    rng = np.random.default_rng(4)
    cities = ("raleigh", "boston", "atlanta")
    five = {c: rng.uniform(60, 90, (5, 4)) for c in cities}
    three = {c: rng.uniform(60, 90, (3, 4)) for c in cities[:2]}  # seeds 0-2, two cities
    fixed = {c: rng.uniform(60, 90, (1, 4)) for c in cities}
    residual = pd.concat(
        [_episodes(five), _episodes(fixed).assign(method="fixed", train_seed=NO_SEED)]
    )
    cnn = pd.concat([_episodes(three), _episodes(fixed).assign(method="fixed", train_seed=NO_SEED)])
    rows = pd.DataFrame(paired_experiments(cnn, residual, "raleigh")).set_index("city")
    assert set(rows["method"]) == {"sparsepilot"}  # the blind deployment is not paired
    home = crossed_interval(three["raleigh"] - five["raleigh"][:3])
    assert rows.loc["raleigh", ["coverage_mean", "coverage_low", "coverage_high"]].tolist() == (
        pytest.approx([home.mean, home.low, home.high])
    )
    assert rows.loc["raleigh", "reward_mean"] == pytest.approx(-home.mean)
    both = crossed_interval(
        (three["raleigh"] + three["boston"]) / 2 - (five["raleigh"][:3] + five["boston"][:3]) / 2
    )
    assert rows.loc["all", "coverage_mean"] == pytest.approx(both.mean)  # Atlanta left out
    assert rows.loc["all", "coverage_low"] == pytest.approx(both.low)
    assert rows.loc["all", "cities"] == 2 and rows.loc["all", "train_seeds"] == 3
    other_reward = pd.DataFrame(paired_experiments(cnn, residual, "raleigh", same_reward=False))
    assert other_reward["reward_mean"].isna().all()  # two rewards' returns: no difference
    assert other_reward["coverage_mean"].tolist() == pytest.approx(rows["coverage_mean"].tolist())

    layout = ArtifactLayout(tmp_path)
    _evaluated(layout, "residual", residual)
    _evaluated(layout, "residual-cnn", cnn)
    result = run_study(params, layout, SerialExecutor(), StudyRequest("experiments-summary"))
    versus = pd.read_csv(result.directory / "versus.csv").set_index("city")
    assert set(versus["experiment"]) == {"residual-cnn"} and set(versus["versus"]) == {"residual"}
    assert versus.loc["raleigh", "coverage_mean"] == pytest.approx(home.mean)
    table = (result.directory / "table.md").read_text()
    assert "residual-cnn - residual" in table and f"{home.mean:+.2f}" in table
    assert versus["reward_mean"].notna().all()  # residual-cnn keeps residual's reward

    _evaluated(layout, "residual-coverage", cnn)  # a reward of coverage alone
    result = run_study(params, layout, SerialExecutor(), StudyRequest("experiments-summary"))
    versus = pd.read_csv(result.directory / "versus.csv")
    coverage_only = versus[versus["experiment"] == "residual-coverage"]
    assert len(coverage_only) == 2 and coverage_only["reward_mean"].isna().all()
