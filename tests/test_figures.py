"""The paper's figures from synthetic artifacts: every figure writes its PDF and PNG, a
missing input names the command that makes it, ``sparsepilot figures`` reports and exits;
and the RSS maps from a real (tiny) episode log."""

from __future__ import annotations

import itertools
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.cli import app
from sparsepilot.config import load_params
from sparsepilot.env.sparsepilot_env import SparsePilotEnv
from sparsepilot.errors import ArtifactError
from sparsepilot.evaluation.methods import policy_for
from sparsepilot.evaluation.metrics import episode_metrics
from sparsepilot.evaluation.rollout import run_episode
from sparsepilot.figures import FIGURES, make_probing_table, make_rss_maps
from sparsepilot.figures.fidelity import fidelity_label
from sparsepilot.figures.style import cross_city_mean_std, mean_std, read_episodes
from sparsepilot.logs import EpisodeLogWriter
from sparsepilot.methods import MAIN_METHODS, METHODS, MOTIVATION_METHODS
from sparsepilot.propagation.stage import build_bs_maps

runner = CliRunner()
#: Coverage [%] a method reaches on average: the paper's ordering (its Sec. V-B).
LEVEL = {"static": 25.0, "random": 29.0, "greedy": 32.2, "raw-sac": 53.6,
         "sparsepilot-random": 58.3, "sparsepilot-epsilon": 61.5, "sparsepilot": 63.1,
         "sparsepilot-blind": 60.0, "open-loop": 41.0, "closed-loop": 56.0}
CITY_OFFSET = {"raleigh": 4.0, "atlanta": -3.0, "boston": -2.0, "chicago": 1.0}
N_USERS, HORIZON = 150, 5
TRAIN_SEEDS = (0, 1)


def _episode(rng, method: str, city: str, seed: int, train_seed: int, coverage: float,
             measurements: float) -> dict:
    cov = float(np.clip(coverage + rng.normal(0, 6), 0, 100))
    initial = float(np.clip(LEVEL["static"] + CITY_OFFSET.get(city, 0) + rng.normal(0, 5),
                            0, 100))
    rss = -128 + 0.7 * cov + rng.normal(0, 3)
    return {"city": city, "method": method, "train_seed": train_seed, "seed": seed,
            "coverage": cov,
            "coverage_gain": cov - initial, "initial_coverage": initial,
            "mean_rss_dbm": rss, "p10_rss_dbm": rss - 25, "reward": cov / 10 + rng.normal(),
            "fairness": float(np.clip(0.45 + cov / 200 + rng.normal(0, 0.05), 0, 1)),
            "load_variance": float(abs(250 - 2.5 * cov + rng.normal(0, 15))),  # [users^2]
            "measurements": measurements,
            "measurement_share": measurements / (N_USERS * HORIZON), "invalid": 0.0}


def _feedback(method: str) -> float:
    return METHODS[method].measurements(23, N_USERS, HORIZON)


def study_frames(episodes: int, cities: tuple[str, ...], seed: int = 0
                 ) -> dict[str, pd.DataFrame]:
    """Episode tables shaped like the eval stage's, with the paper's trends."""
    rng = np.random.default_rng(seed)
    p = load_params().studies
    seeds = range(1000, 1000 + episodes)

    def rows(study, methods, cities, variants, level):
        return pd.DataFrame([{"study": study, "variant": name, **values,
                              **_episode(rng, m, c, s, k, *level(m, c, values))}
                             for name, values in variants for c in cities for m in methods
                             for k in (TRAIN_SEEDS if METHODS[m].learned else (-1,))
                             for s in seeds])

    default = [("default", {})]

    def base(m, c, v):
        return LEVEL[m] + CITY_OFFSET.get(c, 0), _feedback(m)

    cross = rows("cross-city", MAIN_METHODS, cities, default, base)
    horizon = rows("horizon", ["sparsepilot"], cities, [(f"T={t}", {"horizon": t})
                                                        for t in p.horizons],
                   lambda m, c, v: (32.8 + 7.6 * (v["horizon"] - 1) + CITY_OFFSET.get(c, 0),
                                    4.65 * v["horizon"]))
    budget = rows("budget", ["sparsepilot"], cities[:1],
                  [(f"Kc={kc},Ku={ku}", {"cells_per_step": kc, "users_per_cell": ku})
                   for kc, ku in p.budgets],
                  lambda m, c, v: (89.6 * (1 - np.exp(-v["cells_per_step"] * v["users_per_cell"]
                                                      / 6)),
                                   HORIZON * 0.95 * v["cells_per_step"] * v["users_per_cell"]))
    levels = ([("rss_noise_db", x) for x in p.rss_noise_db]
              + [("delay_steps", x) for x in p.delay_steps]
              + [("localisation_error", x) for x in p.localisation_error])
    drop = {"rss_noise_db": 0.02, "delay_steps": 1.7, "localisation_error": 10.0}
    robustness = rows("robustness", ["sparsepilot"], cities[:1],
                      [(f"{i}={x:g}", {"impairment": i, "level": float(x)}) for i, x in levels],
                      lambda m, c, v: (89.6 - drop[v["impairment"]] * v["level"], 23.0))
    fidelity = rows("fidelity", MAIN_METHODS, cities[:1],
                    [(f"paper-{n}", {"fidelity": "paper", "samples_per_tx": n})
                     for n in p.fidelity_samples]
                    + [("converged", {"fidelity": "converged", "samples_per_tx": 0})],
                    lambda m, c, v: (min(LEVEL[m] + 25 * np.log10(max(v["samples_per_tx"], 1e5)
                                                                  / 1e5)
                                         + (60 if v["fidelity"] == "converged" else 0), 97),
                                     _feedback(m)))
    motivation = rows("motivation", MOTIVATION_METHODS, cities, default, base)
    return {"cross-city": cross, "probing": cross.assign(study="probing"),
            "fairness": cross.assign(study="fairness"), "motivation": motivation,
            "horizon": horizon, "budget": budget, "robustness": robustness,
            "fidelity": fidelity}


def write_synthetic(artifacts: Path, episodes: int = 3, cities=("raleigh", "boston"),
                    training_steps: int = 6_000) -> Path:
    """Synthetic eval tables, the probing table and training curves under ``artifacts``."""
    for study, frame in study_frames(episodes, cities).items():
        folder = artifacts / "eval" / study
        folder.mkdir(parents=True, exist_ok=True)
        frame.to_parquet(folder / "episodes.parquet", index=False)
    (artifacts / "eval" / "probing" / "tables.md").write_text("| method |\n| --- |\n")
    (artifacts / "eval" / "probing" / "tables.tex").write_text("\\begin{table}\\end{table}\n")
    rng = np.random.default_rng(1)
    for (method, final), seed in itertools.product((("sparsepilot", 6.0),
                                                    ("sparsepilot-random", 4.5)), TRAIN_SEEDS):
        folder = ArtifactLayout(artifacts).model(method, seed)
        folder.mkdir(parents=True, exist_ok=True)
        steps = np.arange(HORIZON, training_steps + 1, HORIZON)
        progress = 1 - np.exp(-steps / (training_steps / 4))
        pd.DataFrame({"step": steps, "episode_reward": -4 + (final + 4) * progress
                      + rng.normal(0, 1.5, len(steps)),
                      "coverage": 0.3 + 0.3 * progress, "measurements": 23}
                     ).to_csv(folder / "episodes.csv", index=False)
        updates = np.arange(100, training_steps + 1, 50)
        pd.DataFrame({"step": updates, "actor_loss": -2 - 8 * (1 - np.exp(-updates / 2000))
                      + rng.normal(0, 0.5, len(updates)),
                      "critic_loss": 5 * np.exp(-updates / 1500) + 0.2
                      + rng.exponential(0.2, len(updates)), "ent_coef": 0.1}
                     ).to_csv(folder / "updates.csv", index=False)
    return artifacts


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory) -> Path:
    return write_synthetic(tmp_path_factory.mktemp("figures") / "artifacts")


# The theory and belief-value figures read their studies' own tables: tests/test_theory.py
# draws the one, test_belief_value_figure_draws_every_configuration below the other.
PLOTS = [name for name in FIGURES
         if name not in ("rss_maps", "probing_table", "theory", "belief_value")]


@pytest.mark.parametrize("name", PLOTS)
def test_figure_writes_pdf_and_png(synthetic, tmp_path, name):
    paths = FIGURES[name](synthetic, tmp_path)
    assert paths == [tmp_path / f"{name}.pdf", tmp_path / f"{name}.png"]
    assert paths[0].read_bytes().startswith(b"%PDF") and paths[0].stat().st_size > 1000
    assert paths[1].read_bytes().startswith(b"\x89PNG") and paths[1].stat().st_size > 1000
    # Written atomically: no temporary file is left next to them.
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{name}.pdf", f"{name}.png"]


def test_cross_city_marks_the_best_fixed_deployment(synthetic, tmp_path):
    from sparsepilot.figures.cross_city import make_cross_city

    without = make_cross_city(synthetic, tmp_path / "without")[1].read_bytes()
    artifacts = tmp_path / "artifacts"
    shutil.copytree(synthetic, artifacts)
    folder = artifacts / "eval" / "perfect-information"
    folder.mkdir(parents=True)
    pd.DataFrame({"city": ["raleigh", "boston"] * 2,
                  "deployment": ["fixed_flown"] * 2 + ["oracle"] * 2,
                  "name": ["best fixed deployment, flown (blind)"] * 2 + ["oracle"] * 2,
                  "coverage_mean": [88.3, 84.2, 98.4, 97.6]}
                 ).to_csv(folder / "summary.csv", index=False)
    with_line = make_cross_city(artifacts, tmp_path / "with")[1].read_bytes()
    assert with_line != without  # drawn where the stage has run, and only there
    (folder / "summary.csv").write_text("city,deployment,name,coverage_mean\n"
                                        "raleigh,fixed_flown,fixed,88\n")
    assert make_cross_city(artifacts, tmp_path / "partial")[1].read_bytes() == without


def test_probing_table_is_copied(synthetic, tmp_path):
    paths = make_probing_table(synthetic, tmp_path)
    assert [p.name for p in paths] == ["probing_table.md", "probing_table.tex"]
    assert paths[0].read_text() == (synthetic / "eval/probing/tables.md").read_text()


@pytest.mark.parametrize("name, command", [
    ("motivation", "sparsepilot eval --study motivation"),
    ("cross_city", "sparsepilot eval --study cross-city"),
    ("horizon", "sparsepilot eval --study horizon"),
    ("budget", "sparsepilot eval --study budget"),
    ("robustness", "sparsepilot eval --study robustness"),
    ("fairness", "sparsepilot eval --study fairness"),
    ("fidelity", "sparsepilot eval --study fidelity"),
    ("probing_table", "sparsepilot eval --study probing"),
    ("training", "sparsepilot train --method sparsepilot"),
    ("rss_maps", "sparsepilot eval --study cross-city"),
])
def test_missing_input_names_the_command(tmp_path, name, command):
    with pytest.raises(ArtifactError, match=f"run '{command}"):
        FIGURES[name](tmp_path / "artifacts", tmp_path / "out")
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_training_needs_both_probing_variants(synthetic, tmp_path):
    artifacts = tmp_path / "artifacts"
    shutil.copytree(synthetic / "models" / "sparsepilot", artifacts / "models" / "sparsepilot")
    with pytest.raises(ArtifactError, match="sparsepilot train --method sparsepilot-random"):
        FIGURES["training"](artifacts, tmp_path / "out")


def test_unit_suffixed_columns_are_read(synthetic, tmp_path):
    """An eval table whose columns carry units ("coverage [%]") reads as the bare keys."""
    frame = pd.read_parquet(synthetic / "eval/horizon/episodes.parquet").rename(
        columns={"coverage": "coverage [%]", "coverage_gain": "coverage_gain [pp]"})
    folder = tmp_path / "eval" / "horizon"
    folder.mkdir(parents=True)
    frame.to_parquet(folder / "episodes.parquet")
    assert {"coverage", "coverage_gain"} <= set(read_episodes(tmp_path, "horizon").columns)
    with pytest.raises(ArtifactError, match="lacks the column"):
        read_episodes(tmp_path, "horizon", ["cells_per_step"])


def test_summaries():
    frame = pd.DataFrame({"city": ["a", "a", "b", "b"], "method": ["m"] * 4,
                          "train_seed": -1, "coverage": [10.0, 20.0, 30.0, 50.0]})
    per_city = mean_std(frame, ["city", "method"], "coverage")
    assert per_city["mean"].tolist() == [15.0, 40.0]
    assert per_city["std"].round(4).tolist() == [7.0711, 14.1421]
    avg = cross_city_mean_std(frame, ["method"], "coverage")
    assert avg.loc[0, "mean"] == 27.5 and avg.loc[0, "n"] == 2
    assert avg.loc[0, "std"] == pytest.approx(np.std([15.0, 40.0], ddof=1))
    # With training seeds: the eval tables' average, the mean over seeds of each seed's
    # mean over cities (here seed 0: (10 + 30) / 2, seed 1: (20 + 50) / 2).
    seeded = frame.assign(train_seed=[0, 1, 0, 1])
    assert cross_city_mean_std(seeded, ["method"], "coverage").loc[0, "mean"] == 27.5
    assert [fidelity_label("paper", n) for n in (100_000, 1_000_000, 10_000_000, 2_500_000)
            ] == ["100k", "1M", "10M", "2.5M"]
    assert fidelity_label("converged", 0) == "converged"


def test_cli_only(synthetic, tmp_path):
    out = tmp_path / "out"
    result = runner.invoke(app, ["figures", "--only", "budget", "--only", "horizon",
                                 "--artifacts", str(synthetic), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == ["budget.pdf", "budget.png",
                                                     "horizon.pdf", "horizon.png"]
    result = runner.invoke(app, ["figures", "--only", "horizon", "--artifacts",
                                 str(tmp_path / "none"), "--out", str(out)])
    assert result.exit_code == 1
    assert "sparsepilot eval --study horizon" in result.output
    result = runner.invoke(app, ["figures", "--only", "nope", "--out", str(out)])
    assert result.exit_code == 1 and "no such figure" in result.output


def test_cli_skips_missing_inputs(tmp_path):
    artifacts = tmp_path / "artifacts"
    (artifacts / "eval" / "probing").mkdir(parents=True)
    for ext in ("md", "tex"):
        (artifacts / "eval" / "probing" / f"tables.{ext}").write_text("table\n")
    args = ["figures", "--artifacts", str(artifacts), "--out", str(tmp_path / "out")]
    result = runner.invoke(app, args)
    assert result.exit_code == 1 and "skipped" in result.output
    assert (tmp_path / "out" / "probing_table.md").is_file()
    assert runner.invoke(app, [*args, "--allow-missing"]).exit_code == 0


@pytest.fixture(scope="module")
def logged(tmp_path_factory, town, small):
    """Artifacts holding the town's scene, its radio cache and cross-city logs of Static
    and Greedy for two seeds, from real episodes."""
    artifacts = tmp_path_factory.mktemp("rss") / "artifacts"
    shutil.copytree(town.directory, artifacts / "scenes" / "town")
    layout = ArtifactLayout(artifacts)
    bs_dir, uav_dir = layout.radiomaps("town"), layout.uav_maps("town")
    build_bs_maps(town.directory, bs_dir, small.radio, small.coverage, ["paper"])
    env = SparsePilotEnv(town, small, cache_dir=str(bs_dir), uav_cache_dir=str(uav_dir))
    run = {"study": "cross-city", "city": "town", "variant": "default", "train_seed": -1,
           "params_hash": "test", "code_version": "test",
           "threshold_dbm": small.coverage.threshold_dbm,
           "percentile": float(small.reward.percentile), "rss_floor_dbm": -140.0,
           "load_users": "all", "half_size_m": town.half_size_m,
           "grid_size": small.probing.grid_size}
    for name in ("static", "greedy"):
        method = METHODS[name]
        path = artifacts / "logs" / "cross-city" / f"town__{name}__default.mcap"
        with EpisodeLogWriter(path, scene=town, run={**run, "method": name}) as log:
            for seed in (5, 6):
                record = run_episode(env, method, policy_for(method, None, -1), seed)
                log.write_episode(record, episode_metrics(
                    record, run["threshold_dbm"], run["percentile"],
                    floor_dbm=run["rss_floor_dbm"], load_users=run["load_users"]))
    return artifacts


def test_rss_maps_from_logs(logged, small, tmp_path):
    paths = make_rss_maps(logged, tmp_path, params=small)
    assert [p.name for p in paths] == ["rss_maps.pdf", "rss_maps.png"]
    assert all(p.stat().st_size > 1000 for p in paths)
    make_rss_maps(logged, tmp_path, params=small, seed=6)
    with pytest.raises(ArtifactError, match="no episode of seed 99"):
        make_rss_maps(logged, tmp_path, params=small, seed=99)


def test_rss_maps_needs_the_radio_cache(logged, small, tmp_path):
    artifacts = tmp_path / "artifacts"
    shutil.copytree(logged / "logs", artifacts / "logs")
    shutil.copytree(logged / "scenes", artifacts / "scenes")
    with pytest.raises(ArtifactError, match="sparsepilot radiomap build --city town"):
        make_rss_maps(artifacts, tmp_path / "out", params=small)


def test_belief_value_figure_draws_every_configuration(tmp_path):
    import pandas as pd

    from sparsepilot.errors import ArtifactError
    from sparsepilot.figures.belief_value import make_belief_value

    with pytest.raises(ArtifactError, match="belief_value.py --summarise"):
        make_belief_value(tmp_path, tmp_path / "out")
    rows = [{"config": c, "contrast": "x", "method": "sparsepilot", "reference": r,
             "mean_pp": m, "low_pp": m - 3, "high_pp": m + 3, "seeds": 2, "episodes": 20,
             "verdict": "within noise"}
            for c, m in (("default", -2.0), ("one-hotspot", 4.0))
            for r in ("sparsepilot-noinfo", "sparsepilot-blind")]
    source = tmp_path / "eval" / "belief-value-summary"
    source.mkdir(parents=True)
    pd.DataFrame(rows).to_csv(source / "values.csv", index=False)
    paths = make_belief_value(tmp_path, tmp_path / "out")
    assert [p.name for p in paths] == ["belief_value.pdf", "belief_value.png"]
    assert all(p.stat().st_size > 1000 for p in paths)


def test_belief_value_axis_ignores_interval_ends_no_coverage_difference_can_reach():
    import pandas as pd

    from sparsepilot.figures.belief_value import axis_limit_pp

    values = pd.DataFrame({"mean_pp": [2.0, -8.0], "low_pp": [-228.7, -12.8],
                           "high_pp": [232.5, 40.0]})
    assert axis_limit_pp(values) == pytest.approx(44.0)
    assert axis_limit_pp(values.assign(high_pp=[1.0, 1.0], low_pp=[0.0, -1.0],
                                       mean_pp=[0.5, 0.0])) == 5.0
