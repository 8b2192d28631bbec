"""The paper's figures from synthetic artifacts: every figure writes its PDF and PNG, a
missing input names the command that makes it, ``sparsepilot figures`` reports and exits;
and what every figure draws, read back from its artists (the RSS maps from a real, tiny
episode log), equals the artifact table it is drawn from."""

from __future__ import annotations

import itertools
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import PathCollection, PolyCollection
from matplotlib.colors import to_rgba
from matplotlib.container import BarContainer, ErrorbarContainer
from scipy import stats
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
from sparsepilot.figures.belief_value import draw_belief_value
from sparsepilot.figures.budget import draw_budget
from sparsepilot.figures.cross_city import draw_cross_city
from sparsepilot.figures.fairness import draw_fairness
from sparsepilot.figures.fidelity import draw_fidelity, samples_label
from sparsepilot.figures.horizon import draw_horizon
from sparsepilot.figures.motivation import draw_motivation
from sparsepilot.figures.robustness import draw_robustness
from sparsepilot.figures.rss_maps import draw_rss_maps
from sparsepilot.figures.style import METHOD_COLORS, cross_city_mean_std, mean_std, read_episodes
from sparsepilot.figures.theory import draw_theory
from sparsepilot.figures.training import WINDOW, draw_training
from sparsepilot.figures.twin_parity import (
    CONVERGED_COLOR,
    DODGE,
    PAPER_COLORS,
    draw_twin_parity,
)
from sparsepilot.logs import EpisodeLogWriter, read_log
from sparsepilot.methods import MAIN_METHODS, METHODS, MOTIVATION_METHODS
from sparsepilot.propagation.stage import build_bs_maps

runner = CliRunner()
#: Coverage [%] a method reaches on average: the paper's ordering (its Sec. V-B).
LEVEL = {
    "static": 25.0,
    "random": 29.0,
    "greedy": 32.2,
    "raw-sac": 53.6,
    "sparsepilot-random": 58.3,
    "sparsepilot-epsilon": 61.5,
    "sparsepilot": 63.1,
    "sparsepilot-blind": 60.0,
    "sparsepilot-tuned": 66.0,
    "open-loop": 41.0,
    "closed-loop": 56.0,
}
CITY_OFFSET = {"raleigh": 4.0, "atlanta": -3.0, "boston": -2.0, "chicago": 1.0}
N_USERS, HORIZON = 150, 5
TRAIN_SEEDS = (0, 1)


def _episode(
    rng, method: str, city: str, seed: int, train_seed: int, coverage: float, measurements: float
) -> dict:
    cov = float(np.clip(coverage + rng.normal(0, 6), 0, 100))
    initial = float(np.clip(LEVEL["static"] + CITY_OFFSET.get(city, 0) + rng.normal(0, 5), 0, 100))
    rss = -128 + 0.7 * cov + rng.normal(0, 3)
    return {
        "city": city,
        "method": method,
        "train_seed": train_seed,
        "seed": seed,
        "coverage": cov,
        "coverage_gain": cov - initial,
        "initial_coverage": initial,
        "mean_rss_dbm": rss,
        "p10_rss_dbm": rss - 25,
        "reward": cov / 10 + rng.normal(),
        "fairness": float(np.clip(0.45 + cov / 200 + rng.normal(0, 0.05), 0, 1)),
        "load_variance": float(abs(250 - 2.5 * cov + rng.normal(0, 15))),  # [users^2]
        "measurements": measurements,
        "measurement_share": measurements / (N_USERS * HORIZON),
        "invalid": 0.0,
    }


def _feedback(method: str) -> float:
    return METHODS[method].measurements(23, N_USERS, HORIZON)


def study_frames(episodes: int, cities: tuple[str, ...], seed: int = 0) -> dict[str, pd.DataFrame]:
    """Episode tables shaped like the eval stage's, with the paper's trends."""
    rng = np.random.default_rng(seed)
    p = load_params().studies
    seeds = range(1000, 1000 + episodes)

    def rows(study, methods, cities, variants, level):
        return pd.DataFrame(
            [
                {
                    "study": study,
                    "variant": name,
                    **values,
                    **_episode(rng, m, c, s, k, *level(m, c, values)),
                }
                for name, values in variants
                for c in cities
                for m in methods
                for k in (TRAIN_SEEDS if METHODS[m].learned else (-1,))
                for s in seeds
            ]
        )

    default = [("default", {})]

    def base(m, c, v):
        return LEVEL[m] + CITY_OFFSET.get(c, 0), _feedback(m)

    cross = rows("cross-city", MAIN_METHODS, cities, default, base)
    horizon = rows(
        "horizon",
        ["sparsepilot"],
        cities,
        [(f"T={t}", {"horizon": t}) for t in p.horizons],
        lambda m, c, v: (
            32.8 + 7.6 * (v["horizon"] - 1) + CITY_OFFSET.get(c, 0),
            4.65 * v["horizon"],
        ),
    )
    budget = rows(
        "budget",
        ["sparsepilot"],
        cities[:1],
        [
            (f"Kc={kc},Ku={ku}", {"cells_per_step": kc, "users_per_cell": ku})
            for kc, ku in p.budgets
        ],
        lambda m, c, v: (
            89.6 * (1 - np.exp(-v["cells_per_step"] * v["users_per_cell"] / 6)),
            HORIZON * 0.95 * v["cells_per_step"] * v["users_per_cell"],
        ),
    )
    levels = (
        [("rss_noise_db", x) for x in p.rss_noise_db]
        + [("delay_steps", x) for x in p.delay_steps]
        + [("localisation_error", x) for x in p.localisation_error]
    )
    drop = {"rss_noise_db": 0.02, "delay_steps": 1.7, "localisation_error": 10.0}
    robustness = rows(
        "robustness",
        ["sparsepilot"],
        cities[:1],
        [(f"{i}={x:g}", {"impairment": i, "level": float(x)}) for i, x in levels],
        lambda m, c, v: (89.6 - drop[v["impairment"]] * v["level"], 23.0),
    )
    fidelity = rows(
        "fidelity",
        MAIN_METHODS,
        cities[:1],
        [(f"paper-{n}", {"fidelity": "paper", "samples_per_tx": n}) for n in p.fidelity_samples]
        + [("converged", {"fidelity": "converged", "samples_per_tx": 0})],
        lambda m, c, v: (
            min(
                LEVEL[m]
                + 25 * np.log10(max(v["samples_per_tx"], 1e5) / 1e5)
                + (60 if v["fidelity"] == "converged" else 0),
                97,
            ),
            _feedback(m),
        ),
    )
    motivation = rows("motivation", MOTIVATION_METHODS, cities, default, base)
    return {
        "cross-city": cross,
        "probing": cross.assign(study="probing"),
        "fairness": cross.assign(study="fairness"),
        "motivation": motivation,
        "horizon": horizon,
        "budget": budget,
        "robustness": robustness,
        "fidelity": fidelity,
    }


def write_synthetic(
    artifacts: Path, episodes: int = 3, cities=("raleigh", "boston"), training_steps: int = 6_000
) -> Path:
    """Synthetic eval tables, the probing table and training curves under ``artifacts``."""
    for study, frame in study_frames(episodes, cities).items():
        folder = artifacts / "eval" / study
        folder.mkdir(parents=True, exist_ok=True)
        frame.to_parquet(folder / "episodes.parquet", index=False)
    (artifacts / "eval" / "probing" / "tables.md").write_text("| method |\n| --- |\n")
    (artifacts / "eval" / "probing" / "tables.tex").write_text("\\begin{table}\\end{table}\n")
    rng = np.random.default_rng(1)
    for (method, final), seed in itertools.product(
        (("sparsepilot", 6.0), ("sparsepilot-random", 4.5)), TRAIN_SEEDS
    ):
        folder = ArtifactLayout(artifacts).model(method, seed)
        folder.mkdir(parents=True, exist_ok=True)
        steps = np.arange(HORIZON, training_steps + 1, HORIZON)
        progress = 1 - np.exp(-steps / (training_steps / 4))
        pd.DataFrame(
            {
                "step": steps,
                "episode_reward": -4 + (final + 4) * progress + rng.normal(0, 1.5, len(steps)),
                "coverage": 0.3 + 0.3 * progress,
                "measurements": 23,
            }
        ).to_csv(folder / "episodes.csv", index=False)
        updates = np.arange(100, training_steps + 1, 50)
        pd.DataFrame(
            {
                "step": updates,
                "actor_loss": -2
                - 8 * (1 - np.exp(-updates / 2000))
                + rng.normal(0, 0.5, len(updates)),
                "critic_loss": 5 * np.exp(-updates / 1500)
                + 0.2
                + rng.exponential(0.2, len(updates)),
                "ent_coef": 0.1,
            }
        ).to_csv(folder / "updates.csv", index=False)
    write_twin_parity(artifacts)
    write_experiments_summary(artifacts)
    return artifacts


def write_experiments_summary(artifacts: Path, cities=("raleigh", "boston")) -> Path:
    """A synthetic experiments summary: two experiments, their controllers and the
    planner experiment's belief share."""
    from sparsepilot.artifacts import write_manifest

    folder = artifacts / "eval" / "experiments-summary"
    folder.mkdir(parents=True, exist_ok=True)
    experiments = ("default", "action-target")
    cells = lambda key, mean: {f"{key}_mean": mean, f"{key}_low": mean - 3, f"{key}_high": mean + 3}  # noqa: E731
    pd.DataFrame(
        [
            {
                "experiment": e,
                "method": "sparsepilot",
                **cells("home", 60 + 10 * k),
                **cells("away", 55 + 5 * k),
                **cells("gap", 5 + 5 * k),
            }
            for k, e in enumerate(experiments)
        ]
    ).to_csv(folder / "values.csv", index=False)
    pd.DataFrame(
        [
            {"experiment": e, "method": m, **cells("reward", r + k), **cells("coverage", 70.0)}
            for k, e in enumerate(experiments)
            for m, r in (("sparsepilot", -4.0), ("fixed", -1.0), ("ring", -2.0))
        ]
    ).to_csv(folder / "metrics.csv", index=False)
    pd.DataFrame(
        [
            {
                "experiment": e,
                "a": "sparsepilot",
                "b": b,
                "city": c,
                "mean": -20.0 + 10 * k,
                "low": -25.0 + 10 * k,
                "high": -15.0 + 10 * k,
                "train_city": "raleigh",
                "cities_at_or_above": 0,
                "cities": 2,
            }
            for k, e in enumerate(experiments)
            for b in ("fixed", "ring")
            for c in (*cities, "all")
        ]
    ).to_csv(folder / "controller.csv", index=False)
    pd.DataFrame(
        [
            {
                "experiment": "planner",
                "planner": "belief-planner",
                "oracle": "oracle-reach",
                "blind": blind,
                "city": c,
                "value": 1.0 + k,
                "value_low": -1.0 + k,
                "value_high": 3.0 + k,
                "perfect": 12.0,
                "perfect_low": 10.0,
                "perfect_high": 14.0,
                "share": (1.0 + k) / 12,
                "share_low": 0.0,
                "share_high": 0.3,
                "episodes": 3,
            }
            for blind in ("belief-planner-blind", "fixed")
            for k, c in enumerate((*cities, "all"))
        ]
    ).to_csv(folder / "belief_share.csv", index=False)
    pd.DataFrame(
        [
            {
                "experiment": "residual",
                "a": "sparsepilot",
                "b": "sparsepilot-noinfo",
                "city": c,
                "mean": 0.5 * (k + 1),
                "low": 0.5 * (k + 1) - 2,
                "high": 0.5 * (k + 1) + 2,
                "train_city": "raleigh",
                "cities_at_or_above": 1,
                "cities": 2,
            }
            for k, c in enumerate(reversed((*cities, "all")))  # another order than the planner's
        ]
    ).to_csv(folder / "belief.csv", index=False)
    write_manifest(
        folder,
        stage="experiments-summary",
        inputs={},
        params={},
        summary={
            "experiments": list(experiments),
            "paper": {"home": 89.6, "away": 58.66, "gap": 30.94},
        },
    )
    return folder


def write_twin_parity(artifacts: Path, cities=("raleigh", "boston"), positions: int = 3) -> Path:
    """A synthetic table of the twin-parity study: paper 100k and 1M, converged."""
    from sparsepilot.propagation.parity import PARITY_COLUMNS
    from sparsepilot.studies.twin_parity import ROW_KEYS

    rng = np.random.default_rng(7)
    maps = (("paper 100k", "paper", 100_000), ("paper 1M", "paper", 1_000_000))
    maps += (("converged", "converged", 10_000_000),)
    rows = []
    for city, k, (name, mode, samples) in itertools.product(cities, range(positions), maps):
        row = {c: float(rng.uniform(0, 1)) for c in PARITY_COLUMNS}
        row |= {"reach_diff_pp": rng.normal(0, 2), "coverage_diff_pp": rng.normal(0, 3)}
        row |= {"ref_reach_std": rng.uniform(0.001, 0.02), "cells_both": 1000}
        rows.append(
            {
                "city": city,
                "surfaces": "original" if city == "raleigh" else "extruded",
                "position": k,
                "x_m": rng.uniform(-900, 900),
                "y_m": rng.uniform(-900, 900),
                "z_m": 50.0 + 40 * k + (city == "boston"),
                "map": name,
                "mode": mode,
                "samples": samples,
                "seeds": 10,
                "coverage_target_pp": 3.0,
                "reach_target_pp": 0.2 if mode == "paper" else np.nan,
                "agreement_margin_pp": np.nan if mode == "paper" else 2.0,
                **row,
            }
        )
    folder = artifacts / "eval" / "twin-parity"
    folder.mkdir(parents=True, exist_ok=True)
    frame = pd.DataFrame(rows, columns=[*ROW_KEYS, *PARITY_COLUMNS])
    frame.to_parquet(folder / "positions.parquet", index=False)
    return folder / "positions.parquet"


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory) -> Path:
    return write_synthetic(tmp_path_factory.mktemp("figures") / "artifacts")


# The theory and belief-value figures read their studies' own tables: tests/test_theory.py
# and test_theory_panels_are_the_studys_tables below draw the one,
# test_belief_value_figure_draws_every_configuration below the other.
PLOTS = [
    name for name in FIGURES if name not in ("rss_maps", "probing_table", "theory", "belief_value")
]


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
    pd.DataFrame(
        {
            "city": ["raleigh", "boston"] * 2,
            "deployment": ["fixed_flown"] * 2 + ["oracle"] * 2,
            "name": ["best fixed deployment, flown (blind)"] * 2 + ["oracle"] * 2,
            "coverage_mean": [88.3, 84.2, 98.4, 97.6],
        }
    ).to_csv(folder / "summary.csv", index=False)
    with_line = make_cross_city(artifacts, tmp_path / "with")[1].read_bytes()
    assert with_line != without  # drawn where the stage has run, and only there
    (folder / "summary.csv").write_text(
        "city,deployment,name,coverage_mean\nraleigh,fixed_flown,fixed,88\n"
    )
    assert make_cross_city(artifacts, tmp_path / "partial")[1].read_bytes() == without


def test_probing_table_is_copied(synthetic, tmp_path):
    paths = make_probing_table(synthetic, tmp_path)
    assert [p.name for p in paths] == ["probing_table.md", "probing_table.tex"]
    assert paths[0].read_text() == (synthetic / "eval/probing/tables.md").read_text()


@pytest.mark.parametrize(
    "name, command",
    [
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
    ],
)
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
        columns={"coverage": "coverage [%]", "coverage_gain": "coverage_gain [pp]"}
    )
    folder = tmp_path / "eval" / "horizon"
    folder.mkdir(parents=True)
    frame.to_parquet(folder / "episodes.parquet")
    assert {"coverage", "coverage_gain"} <= set(read_episodes(tmp_path, "horizon").columns)
    with pytest.raises(ArtifactError, match="lacks the column"):
        read_episodes(tmp_path, "horizon", ["cells_per_step"])


def test_summaries():
    frame = pd.DataFrame(
        {
            "city": ["a", "a", "b", "b"],
            "method": ["m"] * 4,
            "train_seed": -1,
            "coverage": [10.0, 20.0, 30.0, 50.0],
        }
    )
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
    assert [samples_label(n) for n in (100_000, 1_000_000, 10_000_000, 2_500_000)] == [
        "100k",
        "1M",
        "10M",
        "2.5M",
    ]


def test_cli_only(synthetic, tmp_path):
    out = tmp_path / "out"
    result = runner.invoke(
        app,
        [
            "figures",
            "--only",
            "budget",
            "--only",
            "horizon",
            "--artifacts",
            str(synthetic),
            "--out",
            str(out),
        ],
    )
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == [
        "budget.pdf",
        "budget.png",
        "horizon.pdf",
        "horizon.png",
    ]
    result = runner.invoke(
        app,
        ["figures", "--only", "horizon", "--artifacts", str(tmp_path / "none"), "--out", str(out)],
    )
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
    run = {
        "study": "cross-city",
        "city": "town",
        "variant": "default",
        "train_seed": -1,
        "params_hash": "test",
        "code_version": "test",
        "threshold_dbm": small.coverage.threshold_dbm,
        "percentile": float(small.reward.percentile),
        "rss_floor_dbm": -140.0,
        "load_users": "all",
        "half_size_m": town.half_size_m,
        "grid_size": small.probing.grid_size,
    }
    # A learned method's logs are named per training seed; Random stands in for
    # SparsePilot's policy here (the figure reads logs by name).
    names = {
        "static": "town__static__default",
        "greedy": "town__greedy__default",
        "random": "town__sparsepilot__default__seed-1",
    }
    for name, stem in names.items():
        method = METHODS[name]
        path = artifacts / "logs" / "cross-city" / f"{stem}.mcap"
        with EpisodeLogWriter(path, scene=town, run={**run, "method": name}) as log:
            for seed in (5, 6):
                record = run_episode(env, method, policy_for(method, None, -1), seed)
                log.write_episode(
                    record,
                    episode_metrics(
                        record,
                        run["threshold_dbm"],
                        run["percentile"],
                        floor_dbm=run["rss_floor_dbm"],
                        load_users=run["load_users"],
                    ),
                )
    return artifacts


def test_rss_maps_draw_the_initial_then_greedy_and_sparsepilot(logged, small):
    """Static's final deployment is its initial one, drawn once; SparsePilot's panel comes
    from its training seed's log (``__seed-<s>``), the seed in its title."""
    fig = draw_rss_maps(logged, small)
    titles = [ax.get_title().split("\n")[0] for ax in fig.axes if ax.get_title()]
    assert titles == [
        "initial deployment (Static's throughout)",
        "Greedy after T = 5",
        "SparsePilot (training seed 1) after T = 5",
    ]


def _logs_copy(logged: Path, artifacts: Path) -> Path:
    """``artifacts`` with ``logged``'s scene and radio caches (linked) and a copy of its
    cross-city logs, whose folder it returns."""
    artifacts.mkdir()
    for folder in ("scenes", "radiomaps", "uav-maps"):
        (artifacts / folder).symlink_to(logged / folder)
    shutil.copytree(logged / "logs", artifacts / "logs")
    return artifacts / "logs" / "cross-city"


def test_rss_maps_take_sparsepilots_lowest_training_seed(logged, small, tmp_path):
    """Of several training seeds' logs the lowest by number is drawn (seed 2, not seed 10,
    which sorts first as text), and its panel says so."""
    folder = _logs_copy(logged, tmp_path / "artifacts")
    (folder / "town__sparsepilot__default__seed-1.mcap").rename(
        folder / "town__sparsepilot__default__seed-10.mcap"
    )
    # Seed 2's log holds other episodes than seed 10's: Greedy's, whose deployments differ.
    shutil.copy(
        folder / "town__greedy__default.mcap", folder / "town__sparsepilot__default__seed-2.mcap"
    )
    fig = draw_rss_maps(folder.parents[1], small)
    ax = fig.axes[2]
    assert ax.get_title().startswith("SparsePilot (training seed 2) after T = 5\n")
    greedy = {int(r.seed): r for r, _ in read_log(folder / "town__greedy__default.mcap").episodes}
    drones = [c for c in ax.collections if isinstance(c, PathCollection)][-1]
    np.testing.assert_allclose(drones.get_offsets(), greedy[5].steps[-1].uavs[:, :2])


@pytest.mark.parametrize(
    "removed, named",
    [
        ("town__sparsepilot__default__seed-1.mcap", "town__sparsepilot__default__seed-<s>.mcap"),
        ("town__greedy__default.mcap", "town__greedy__default.mcap"),
    ],
)
def test_rss_maps_without_a_shown_methods_log_name_it(logged, small, tmp_path, removed, named):
    """A missing panel is an error naming its log and the command that writes it, not a
    figure with a panel fewer."""
    folder = _logs_copy(logged, tmp_path / "artifacts")
    (folder / removed).unlink()
    with pytest.raises(ArtifactError, match=re.escape(named)) as raised:
        draw_rss_maps(folder.parents[1], small)
    assert "run 'sparsepilot eval --study cross-city' first" in str(raised.value)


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

    with pytest.raises(
        ArtifactError, match="run 'sparsepilot eval --study belief-value-summary' first"
    ):
        make_belief_value(tmp_path, tmp_path / "out")
    rows = [
        {
            "config": c,
            "contrast": "x",
            "method": "sparsepilot",
            "reference": r,
            "mean_pp": m,
            "low_pp": m - 3,
            "high_pp": m + 3,
            "seeds": 2,
            "episodes": 20,
            "verdict": "within noise",
        }
        for c, m in (("default", -2.0), ("one-hotspot", 4.0))
        for r in ("sparsepilot-noinfo", "sparsepilot-blind")
    ]
    source = tmp_path / "eval" / "belief-value-summary"
    source.mkdir(parents=True)
    pd.DataFrame(rows).to_csv(source / "values.csv", index=False)
    paths = make_belief_value(tmp_path, tmp_path / "out")
    assert [p.name for p in paths] == ["belief_value.pdf", "belief_value.png"]
    assert all(p.stat().st_size > 1000 for p in paths)


def test_belief_value_axis_ignores_interval_ends_no_coverage_difference_can_reach():
    import pandas as pd

    from sparsepilot.figures.belief_value import axis_limit_pp

    values = pd.DataFrame(
        {"mean_pp": [2.0, -8.0], "low_pp": [-228.7, -12.8], "high_pp": [232.5, 40.0]}
    )
    assert axis_limit_pp(values) == pytest.approx(44.0)
    assert (
        axis_limit_pp(values.assign(high_pp=[1.0, 1.0], low_pp=[0.0, -1.0], mean_pp=[0.5, 0.0]))
        == 5.0
    )


# --- what each figure draws, read back from its artists ---------------------------------
#
# Each figure's bars (tops, error bars), curves (x and y data, error-bar extents), scatter
# offsets, images, panel titles and axis, tick and legend labels, compared with the values
# of the artifact table it is drawn from, computed here with plain pandas rather than with
# the figures' own summaries: a bar drawn from the wrong column, a curve from the wrong
# method or a value scaled wrongly fails. And the probing table's cells against the values
# of the episodes it summarises.

#: Each metric's axis label, as the paper prints it.
LABELS = {
    "coverage": "coverage [%]",
    "mean_rss_dbm": "mean RSS [dBm]",
    "fairness": "Jain's fairness [0-1]",
    "load_variance": "load variance [users²]",
    "measurements": "measurements [reports/episode]",
}
CITY_LABELS = {"raleigh": "Raleigh", "boston": "Boston"}
#: The maps' clip floor [dBm]: where bars of RSS start.
FLOOR_DBM = -140.0


def episode_table(artifacts: Path, study: str) -> pd.DataFrame:
    """A study's synthetic ``eval/<study>/episodes.parquet``."""
    return pd.read_parquet(artifacts / "eval" / study / "episodes.parquet")


# --- what is expected: the tables' values, computed here ----------------------------------


def per_city(frame: pd.DataFrame, keys: list[str], metric: str) -> pd.DataFrame:
    """Per ``keys``: mean and std (ddof 1) over every episode of every training seed."""
    return frame.groupby(keys)[metric].agg(["mean", "std"])


def average(frame: pd.DataFrame, keys: list[str], metric: str) -> pd.DataFrame:
    """Per ``keys``: the cross-city average (per training seed the mean over cities of the
    per-city means, then the mean over seeds) and the std across the per-city means."""
    by_seed = frame.groupby([*keys, "train_seed", "city"])[metric].mean()
    mean = by_seed.groupby([*keys, "train_seed"]).mean().groupby(keys).mean()
    std = frame.groupby([*keys, "city"])[metric].mean().groupby(keys).std(ddof=1)
    return pd.DataFrame({"mean": mean, "std": std})


# --- what is drawn: read back from the artists --------------------------------------------


def bars(ax) -> dict[str, pd.DataFrame]:
    """Per bar series (its legend label): each bar's centre, bottom, top, error-bar ends
    and face colour."""
    out = {}
    for container in ax.containers:
        if not isinstance(container, BarContainer):
            continue
        [segments] = [c.get_segments() for c in container.errorbar.lines[2]]
        out[container.get_label()] = pd.DataFrame(
            {
                "x": [p.get_x() + p.get_width() / 2 for p in container.patches],
                "bottom": [p.get_y() for p in container.patches],
                "top": [p.get_y() + p.get_height() for p in container.patches],
                "err_x": [s[0][0] for s in segments],
                "low": [s[0][1] for s in segments],
                "high": [s[1][1] for s in segments],
                "color": [rgba(p.get_facecolor()) for p in container.patches],
            }
        )
    return out


def series(ax) -> list[dict]:
    """Every error-bar line that is not a bar's: its label, colour, line style, data and
    the ends of its vertical (``ylow``, ``yhigh``) and horizontal (``xlow``, ``xhigh``)
    error bars, per point."""
    owned = {id(c.errorbar) for c in ax.containers if isinstance(c, BarContainer)}
    out = []
    for container in ax.containers:
        if not isinstance(container, ErrorbarContainer) or id(container) in owned:
            continue
        line, _, columns = container.lines
        item = {
            "label": container.get_label(),
            "color": line.get_color(),
            "linestyle": line.get_linestyle(),
            "x": np.asarray(line.get_xdata(), float),
            "y": np.asarray(line.get_ydata(), float),
        }
        # matplotlib draws the x error bars first, then the y ones.
        kinds = ["x"] * container.has_xerr + ["y"] * container.has_yerr
        for kind, column in zip(kinds, columns, strict=True):
            segments = np.asarray(column.get_segments())
            if kind == "y":
                item["yerr_x"] = segments[:, 0, 0]
                item["ylow"], item["yhigh"] = segments[:, 0, 1], segments[:, 1, 1]
            else:
                item["xerr_y"] = segments[:, 0, 1]
                item["xlow"], item["xhigh"] = segments[:, 0, 0], segments[:, 1, 0]
        out.append(item)
    return out


def plain_lines(ax) -> list:
    """The axes' lines that belong to no error-bar container (bounds, curves, markers)."""
    taken = set()
    for container in ax.containers:
        if isinstance(container, ErrorbarContainer):
            line, caps, _ = container.lines
            taken |= {id(line), *map(id, caps)}
    return [line for line in ax.lines if id(line) not in taken]


def ticklabels(ax, axis: str = "x") -> list[str]:
    return [t.get_text() for t in getattr(ax, f"get_{axis}ticklabels")()]


def legend_texts(fig) -> tuple[str, list[str]]:
    [legend] = fig.legends
    return legend.get_title().get_text(), [t.get_text() for t in legend.get_texts()]


def note(fig) -> str:
    """The caption note under the panels, its line breaks undone."""
    return " ".join(fig.get_supxlabel().split())


def rgba(color) -> tuple[float, ...]:
    return tuple(round(float(v), 6) for v in to_rgba(color))


def assert_series(item: dict, x, mean, std, metric: str | None = None) -> None:
    """A line of means at ``x`` with error bars of ``std`` either side, cut at ``metric``'s
    range (a coverage's [0, 100])."""
    from sparsepilot.figures.style import METRIC_RANGES

    mean, std = np.asarray(mean, float), np.asarray(std, float)
    lo, hi = METRIC_RANGES.get(metric or "", (-np.inf, np.inf))
    np.testing.assert_allclose(item["x"], x)
    np.testing.assert_allclose(item["y"], mean)
    np.testing.assert_allclose(item["yerr_x"], x)
    np.testing.assert_allclose(item["ylow"], np.maximum(mean - std, np.minimum(lo, mean)))
    np.testing.assert_allclose(item["yhigh"], np.minimum(mean + std, np.maximum(hi, mean)))


# --- grouped bars: motivation, cross-city, fairness ---------------------------------------


def assert_bar_panel(
    ax, frame: pd.DataFrame, metric: str, methods: list[str], cities: list[str], with_average: bool
) -> None:
    """One panel of bars: per method (legend label, colour) one bar per city (and the
    average) whose top is the table's mean and whose error bar spans its std."""
    assert ax.get_ylabel() == LABELS[metric]
    groups = [CITY_LABELS[c] for c in cities] + (["average"] if with_average else [])
    assert ticklabels(ax) == groups
    drawn = bars(ax)
    assert list(drawn) == [METHODS[m].label for m in methods]
    city = per_city(frame, ["city", "method"], metric)
    avg = average(frame, ["method"], metric)
    floor = FLOOR_DBM if metric.endswith("_dbm") else 0.0
    previous = None
    for method in methods:
        b = drawn[METHODS[method].label]
        expected = [city.loc[(c, method)] for c in cities] + (
            [avg.loc[method]] if with_average else []
        )
        mean = np.array([e["mean"] for e in expected])
        std = np.array([e["std"] for e in expected])
        np.testing.assert_allclose(b["top"], mean, rtol=1e-9)
        np.testing.assert_allclose(b["bottom"], floor)
        np.testing.assert_allclose(b["low"], mean - std, rtol=1e-9)
        np.testing.assert_allclose(b["high"], mean + std, rtol=1e-9)
        np.testing.assert_allclose(b["err_x"], b["x"])
        # Bar g of every method stands in group g, the methods in their order within it.
        np.testing.assert_array_equal(np.round(b["x"]), np.arange(len(groups)))
        if previous is not None:
            assert (b["x"].to_numpy() > previous).all()
        previous = b["x"].to_numpy()
        assert set(b["color"]) == {rgba(METHOD_COLORS[method])}


def test_motivation_bars_are_the_per_city_means(synthetic):
    frame = episode_table(synthetic, "motivation")
    fig = draw_motivation(synthetic)
    axes = fig.axes
    assert len(axes) == 2
    # Side by side: one row.
    assert axes[0].get_position().y0 == pytest.approx(axes[1].get_position().y0)
    for ax, metric in zip(axes, ("coverage", "mean_rss_dbm")):
        assert_bar_panel(
            ax, frame, metric, list(MOTIVATION_METHODS), ["raleigh", "boston"], with_average=False
        )
    assert legend_texts(fig) == (
        "Motivation: static vs open-loop vs closed-loop",
        ["Static", "Open-loop", "Closed-loop"],
    )
    assert note(fig) == ("Error bars: std across episodes (3 episodes per city and method).")


def test_cross_city_bars_and_the_best_fixed_deployment(synthetic, tmp_path):
    frame = episode_table(synthetic, "cross-city")
    fig = draw_cross_city(synthetic)
    for ax, metric in zip(fig.axes, ("coverage", "mean_rss_dbm")):
        assert_bar_panel(
            ax, frame, metric, list(MAIN_METHODS), ["raleigh", "boston"], with_average=True
        )
    title, labels = legend_texts(fig)
    assert title == "Cross-city evaluation (policies trained in Raleigh)"
    assert labels == [METHODS[m].label for m in MAIN_METHODS]
    assert "average: mean and std across the 2 city means" in note(fig)
    assert [c for c in fig.axes[0].collections if not _errorbar_owned(fig.axes[0], c)] == []

    artifacts = tmp_path / "artifacts"
    shutil.copytree(synthetic, artifacts)
    folder = artifacts / "eval" / "perfect-information"
    folder.mkdir(parents=True)
    pd.DataFrame(
        {
            "city": ["boston", "raleigh", "raleigh", "boston"],
            "deployment": ["fixed_flown", "fixed_flown", "oracle", "oracle"],
            "name": ["best fixed deployment, flown (blind)"] * 2 + ["oracle"] * 2,
            "coverage_mean": [84.2, 88.3, 98.4, 97.6],
        }
    ).to_csv(folder / "summary.csv", index=False)
    fig = draw_cross_city(artifacts)
    ax = fig.axes[0]
    # The bars are unchanged; over each group a dashed line at the deployment's coverage,
    # in the figure's group order (Raleigh, Boston, their mean), not the file's.
    assert_bar_panel(ax, frame, "coverage", list(MAIN_METHODS), ["raleigh", "boston"], True)
    lines = [c for c in ax.collections if not _errorbar_owned(ax, c)]
    segments = [s for c in lines for s in c.get_segments()]
    np.testing.assert_allclose(
        segments,
        [
            [[-0.45, 88.3], [0.45, 88.3]],
            [[0.55, 84.2], [1.45, 84.2]],
            [[1.55, 86.25], [2.45, 86.25]],
        ],
    )
    assert all(dashes is not None for c in lines for _, dashes in c.get_linestyle())
    [name] = ax.texts
    assert name.get_text() == "best fixed deployment, flown (blind)"
    assert name.xy == pytest.approx((-0.45, 88.3))
    assert ax.get_ylim()[1] >= 88.3 + 12
    assert all(_errorbar_owned(fig.axes[1], c) for c in fig.axes[1].collections)


#: Machado, Oliveira and Fernandes (2009): full deuteranopia and protanopia, on linear RGB.
_DICHROMACY = {
    "deuteranopia": np.array(
        [
            [0.367322, 0.860646, -0.227968],
            [0.280085, 0.672501, 0.047413],
            [-0.01182, 0.04294, 0.968881],
        ]
    ),
    "protanopia": np.array(
        [
            [0.152286, 1.052583, -0.204868],
            [0.114503, 0.786281, 0.099216],
            [-0.003882, -0.048116, 1.051998],
        ]
    ),
}


def _lab(color, seen_by: str | None = None) -> np.ndarray:
    """CIELAB (D65) of an sRGB colour, as a dichromat sees it where ``seen_by`` names one."""
    rgb = np.asarray(to_rgba(color)[:3])
    linear = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    if seen_by is not None:
        linear = np.clip(_DICHROMACY[seen_by] @ linear, 0.0, 1.0)
    xyz = (
        np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
        @ linear
        / np.array([0.95047, 1.0, 1.08883])
    )
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def test_every_method_has_a_colour_of_its_own_and_the_cross_city_ones_differ():
    """No method falls back to the default grey or shares a colour; the cross-city bars'
    colours lie at least 20 CIELAB units apart (SparsePilot without reports once had a
    light blue 16 units from eps-greedy's)."""
    assert set(METHOD_COLORS) == set(METHODS)
    assert len({rgba(c) for c in METHOD_COLORS.values()}) == len(METHOD_COLORS)
    for a, b in itertools.combinations(MAIN_METHODS, 2):
        distance = np.linalg.norm(_lab(METHOD_COLORS[a]) - _lab(METHOD_COLORS[b]))
        assert distance >= 20, (a, b, distance)
    assert np.linalg.norm(_lab("#8FB8D8") - _lab(METHOD_COLORS["sparsepilot-epsilon"])) < 20
    # The belief-value figure's twins, drawn side by side.
    twins = [METHOD_COLORS[m] for m in ("sparsepilot-noinfo", "sparsepilot-blind")]
    assert np.linalg.norm(_lab(twins[0]) - _lab(twins[1])) >= 20


@pytest.mark.parametrize("seen_by", sorted(_DICHROMACY))
def test_the_cross_city_colours_differ_for_a_red_green_colour_blind_reader(seen_by):
    """At least 10 CIELAB units apart under simulated deuteranopia and protanopia (Static's
    grey was once 7 units from Random's pink under both)."""
    for a, b in itertools.combinations(MAIN_METHODS, 2):
        ca, cb = METHOD_COLORS[a], METHOD_COLORS[b]
        distance = np.linalg.norm(_lab(ca, seen_by) - _lab(cb, seen_by))
        assert distance >= 10, (a, b, distance)


def _errorbar_owned(ax, collection) -> bool:
    return any(collection in c.lines[2] for c in ax.containers if isinstance(c, ErrorbarContainer))


def test_fairness_bars_are_jains_index_and_the_load_variance(synthetic):
    frame = episode_table(synthetic, "fairness")
    fig = draw_fairness(synthetic)
    assert len(fig.axes) == 2
    for ax, metric in zip(fig.axes, ("fairness", "load_variance")):
        assert_bar_panel(
            ax, frame, metric, list(MAIN_METHODS), ["raleigh", "boston"], with_average=True
        )
    assert legend_texts(fig)[0] == "Load balance over the serving transmitters"


# --- curves: horizon, budget, robustness, fidelity ----------------------------------------


def test_horizon_curves_are_the_average_and_two_cities(synthetic):
    frame = episode_table(synthetic, "horizon")
    fig = draw_horizon(synthetic)
    horizons = sorted(frame["horizon"].unique())
    for ax, metric in zip(fig.axes, ("coverage", "measurements")):
        assert ax.get_ylabel() == LABELS[metric]
        assert ax.get_xlabel() == "horizon T [steps]"
        np.testing.assert_allclose(ax.get_xticks(), horizons)
        drawn = series(ax)
        assert [s["label"] for s in drawn] == ["average of 2 cities", "Raleigh", "Boston"]
        avg = average(frame, ["horizon"], metric)
        assert_series(drawn[0], np.array(horizons) - 0.07, avg["mean"], avg["std"], metric)
        assert rgba(drawn[0]["color"]) == rgba("black")
        for item, city, shift in ((drawn[1], "raleigh", 0.0), (drawn[2], "boston", 0.07)):
            table = per_city(frame[frame["city"] == city], ["horizon"], metric)
            assert_series(item, np.array(horizons) + shift, table["mean"], table["std"], metric)
            assert item["linestyle"] == "--"
    assert legend_texts(fig) == (
        "Horizon: SparsePilot with T steps per episode",
        ["average of 2 cities", "Raleigh", "Boston"],
    )


def write_budget(artifacts: Path, budget: pd.DataFrame, cross: pd.DataFrame | None) -> Path:
    """The budget study's episodes and, unless ``None``, the cross-city study's (the
    zero-probe point's) under ``artifacts``."""
    for study, frame in (("budget", budget), ("cross-city", cross)):
        if frame is not None:
            (artifacts / "eval" / study).mkdir(parents=True)
            frame.to_parquet(artifacts / "eval" / study / "episodes.parquet")
    return artifacts


def varied_budget(synthetic: Path) -> pd.DataFrame:
    """The synthetic budget episodes with reports that vary between episodes, so that the x
    error bars have a length."""
    frame = episode_table(synthetic, "budget")
    frame["measurements"] += np.random.default_rng(5).integers(0, 4, len(frame))
    frame["measurement_share"] = frame["measurements"] / (N_USERS * HORIZON)
    return frame


#: The budget figure's panels, left to right.
BUDGET_METRICS = ("coverage", "mean_rss_dbm")
NO_REPORTS_LABEL = "no reports (belief held at the prior)"


def budget_series(ax) -> tuple[dict, dict]:
    """The budget points' error-bar line and the zero-probe point's."""
    drawn = {s["label"]: s for s in series(ax)}
    assert list(drawn) == ["SparsePilot, K_c×K_u probed per step", NO_REPORTS_LABEL]
    return drawn["SparsePilot, K_c×K_u probed per step"], drawn[NO_REPORTS_LABEL]


def test_budget_points_are_coverage_and_rss_against_measurements(synthetic, tmp_path):
    frame = varied_budget(synthetic)
    cross = episode_table(synthetic, "cross-city")
    fig = draw_budget(write_budget(tmp_path, frame, cross))
    assert len(fig.axes) == len(BUDGET_METRICS)
    keys = ["cells_per_step", "users_per_cell"]
    cost = per_city(frame, keys, "measurements")
    order = cost["mean"].sort_values(kind="stable").index  # joined in order of cost
    x = cost.loc[order, "mean"].to_numpy()
    # The zero-probe point: SparsePilot with no report, in the budget city, at its seeds
    # (here the synthetic studies' seeds are the same).
    blind = cross[(cross["method"] == "sparsepilot-blind") & (cross["city"] == "raleigh")]
    assert len(blind) == len(frame) / frame.groupby(keys).ngroups
    for ax, metric in zip(fig.axes, BUDGET_METRICS):
        values = per_city(frame, keys, metric)
        y = values.loc[order, "mean"].to_numpy()
        item, zero = budget_series(ax)
        # One point per budget variant, at its mean measurements and its mean metric.
        assert len(item["x"]) == frame["variant"].nunique()
        assert_series(item, x, y, values.loc[order, "std"], metric)
        np.testing.assert_allclose(item["xerr_y"], y)
        np.testing.assert_allclose(item["xlow"], x - cost.loc[order, "std"])
        np.testing.assert_allclose(item["xhigh"], x + cost.loc[order, "std"])
        assert rgba(item["color"]) == rgba(METHOD_COLORS["sparsepilot"])
        [joined] = plain_lines(ax)
        np.testing.assert_allclose(joined.get_xdata(), x)
        np.testing.assert_allclose(joined.get_ydata(), y)
        assert_series(zero, [0.0], [blind[metric].mean()], [blind[metric].std()], metric)
        assert "xlow" not in zero  # no report, none to vary
        [marker] = [c.lines[0] for c in ax.containers if c.get_label() == NO_REPORTS_LABEL]
        assert marker.get_marker() == "D"
        assert rgba(marker.get_markerfacecolor()) == rgba(METHOD_COLORS["sparsepilot-blind"])
        # Each point is labelled with its budget K_c x K_u, at the point.
        assert [t.get_text() for t in ax.texts] == [f"{kc}×{ku}" for kc, ku in order]
        np.testing.assert_allclose([t.xy for t in ax.texts], np.column_stack([x, y]))
        assert (ax.get_xlabel(), ax.get_ylabel()) == (LABELS["measurements"], LABELS[metric])
        # The top axis: the count in percent of every user's every-step report.
        [top] = ax.child_axes
        assert top.get_xlabel() == "share of all user reports [%]"
        fig.draw_without_rendering()
        scale = 100 / (N_USERS * HORIZON)
        np.testing.assert_allclose(top.get_xlim(), np.array(ax.get_xlim()) * scale)
    assert legend_texts(fig) == (
        "Probing budget: SparsePilot in Raleigh",
        ["SparsePilot, K_c×K_u probed per step", NO_REPORTS_LABEL],
    )
    assert "No reports: the same SparsePilot policy with its belief held at the prior" in note(fig)


def test_budget_zero_probe_point_is_the_blind_policy_at_the_budget_studys_seeds(
    synthetic, tmp_path
):
    """Of the cross-city study's episodes, only SparsePilot without reports in the budget
    city at the budget study's (training seed, episode seed) pairs make the zero-probe
    point: another city, another method, an episode seed or a training seed the budget
    study lacks are left out, however far off they lie."""
    frame = episode_table(synthetic, "budget")
    cross = episode_table(synthetic, "cross-city")
    blind = cross[(cross["method"] == "sparsepilot-blind") & (cross["city"] == "raleigh")]
    others = [
        blind.assign(seed=blind["seed"] + 100),
        blind.assign(train_seed=7),
        blind.assign(city="atlanta"),
        cross[cross["method"] == "sparsepilot"].assign(city="raleigh"),
    ]
    far = pd.concat(others).assign(coverage=0.0, mean_rss_dbm=-140.0)
    # The budget study ran one episode fewer: the last seed's blind episodes drop out too.
    kept = frame[frame["seed"] < frame["seed"].max()]
    fig = draw_budget(write_budget(tmp_path, kept, pd.concat([cross, far])))
    paired = blind[blind["seed"] < frame["seed"].max()]
    for ax, metric in zip(fig.axes, BUDGET_METRICS):
        _, zero = budget_series(ax)
        assert_series(zero, [0.0], [paired[metric].mean()], [paired[metric].std()], metric)
    assert f"({len(paired)} episodes per city)." in note(fig)


def test_budget_needs_the_blind_policys_cross_city_episodes(synthetic, tmp_path):
    frame = episode_table(synthetic, "budget")
    with pytest.raises(ArtifactError, match="run 'sparsepilot eval --study cross-city' first"):
        draw_budget(write_budget(tmp_path / "none", frame, None))
    cross = episode_table(synthetic, "cross-city")
    without = cross[~((cross["method"] == "sparsepilot-blind") & (cross["city"] == "raleigh"))]
    with pytest.raises(ArtifactError, match="no sparsepilot-blind episode .* in Raleigh: run"):
        draw_budget(write_budget(tmp_path / "other-city", frame, without))
    elsewhere = cross.assign(seed=cross["seed"] + 100)
    with pytest.raises(ArtifactError, match="sparsepilot eval --study cross-city"):
        draw_budget(write_budget(tmp_path / "other-seeds", frame, elsewhere))


def test_budget_coverage_bars_stay_inside_0_and_100(synthetic, tmp_path):
    """Coverage near 100 % and near 0 % whose ± std would leave [0, 100]: the error bars of
    the budget points and of the zero-probe point end at the bound."""
    keys = ["cells_per_step", "users_per_cell"]
    frame = episode_table(synthetic, "budget")
    last = frame["seed"] == frame["seed"].max()
    high = frame["cells_per_step"] * frame["users_per_cell"] > 12
    frame["coverage"] = np.where(high, np.where(last, 80.0, 100.0), np.where(last, 20.0, 0.0))
    cross = episode_table(synthetic, "cross-city")
    cross["coverage"] = np.where(cross["seed"] == cross["seed"].max(), 20.0, 0.0)
    fig = draw_budget(write_budget(tmp_path, frame, cross))
    item, zero = budget_series(fig.axes[0])
    cost = per_city(frame, keys, "measurements")["mean"].sort_values(kind="stable")
    coverage = per_city(frame, keys, "coverage").loc[cost.index]
    blind = cross[(cross["method"] == "sparsepilot-blind") & (cross["city"] == "raleigh")]
    blind = blind["coverage"].agg(["mean", "std"]).to_frame().T
    for drawn, x, table in ((item, cost, coverage), (zero, [0.0], blind)):
        mean, std = table["mean"].to_numpy(), table["std"].to_numpy()
        assert ((mean - std < 0) | (mean + std > 100)).all()  # the data reach past a bound
        assert_series(drawn, x, mean, std, "coverage")
        assert (drawn["ylow"] >= 0).all() and (drawn["yhigh"] <= 100).all()


def test_budget_labels_touch_no_point_bar_line_or_other_label(synthetic, tmp_path):
    """Each budget's label, drawn, lies inside its panel's axes clear of every other label,
    every point (its marker's radius around it; the zero-probe point's too), every error bar
    and the joining line: at the cheap end the budgets cost nearly alike, where labels once
    crowded."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.path import Path as MplPath

    frame = episode_table(synthetic, "budget")
    frame["measurements"] += np.random.default_rng(5).integers(0, 4, len(frame))
    fig = draw_budget(write_budget(tmp_path, frame, episode_table(synthetic, "cross-city")))
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw(renderer)
    for ax in fig.axes:
        boxes = [t.get_window_extent(renderer) for t in ax.texts]
        assert len(boxes) == frame.groupby(["cells_per_step", "users_per_cell"]).ngroups
        for a, b in itertools.combinations(boxes, 2):
            assert not a.overlaps(b)
        inside = ax.get_window_extent(renderer)
        assert all(inside.contains(*box.min) and inside.contains(*box.max) for box in boxes)
        item, zero = budget_series(ax)
        radius = 5.5 / 2 * fig.dpi / 72  # the larger markers' [px]
        points = ax.transData.transform(
            np.column_stack([np.r_[item["x"], zero["x"]], np.r_[item["y"], zero["y"]]])
        )
        segments = [
            s
            for container in ax.containers
            for column in container.lines[2]
            for s in column.get_segments()
        ]
        segments.append(np.column_stack([item["x"], item["y"]]))  # the joining line
        for box in boxes:
            assert not (
                (points[:, 0] > box.x0 - radius)
                & (points[:, 0] < box.x1 + radius)
                & (points[:, 1] > box.y0 - radius)
                & (points[:, 1] < box.y1 + radius)
            ).any()
            for segment in segments:
                path = MplPath(ax.transData.transform(np.asarray(segment)))
                assert not path.intersects_bbox(box, filled=False), box


def test_budget_draws_no_share_axis_where_the_share_is_not_a_fixed_multiple(synthetic, tmp_path):
    frame = episode_table(synthetic, "budget")
    frame["measurement_share"] *= np.linspace(1.0, 2.0, len(frame))
    fig = draw_budget(write_budget(tmp_path, frame, episode_table(synthetic, "cross-city")))
    assert [ax.child_axes for ax in fig.axes] == [[], []]


#: impairment -> (panel title, x label, axis units per study level)
IMPAIRMENTS = {
    "rss_noise_db": ("RSS noise", "RSS noise std [dB]", 1.0),
    "delay_steps": ("report delay", "report delay [steps]", 1.0),
    "localisation_error": ("localisation error", "users located in a neighbouring cell [%]", 100.0),
}


def test_robustness_curves_per_impairment_and_level(synthetic):
    frame = episode_table(synthetic, "robustness")
    fig = draw_robustness(synthetic)
    axes = np.array(fig.axes).reshape(2, 3)
    for column, (impairment, (title, xlabel, scale)) in enumerate(IMPAIRMENTS.items()):
        assert axes[0, column].get_title() == title
        assert axes[1, column].get_xlabel() == xlabel
        rows = frame[frame["impairment"] == impairment]
        for row, metric in enumerate(("coverage", "mean_rss_dbm")):
            ax = axes[row, column]
            table = per_city(rows, ["level"], metric)
            [item] = series(ax)
            assert item["label"] == "SparsePilot"
            levels = table.index.to_numpy(float) * scale
            assert_series(item, levels, table["mean"], table["std"], metric)
            np.testing.assert_allclose(ax.get_xticks(), levels)
            assert ax.get_ylabel() == (LABELS[metric] if column == 0 else "")
    assert fig.get_suptitle() == ("Robustness of SparsePilot to feedback imperfections, Raleigh")
    # Rows share their y axis.
    assert axes[0, 0].get_shared_y_axes().joined(axes[0, 0], axes[0, 2])
    assert not axes[0, 0].get_shared_y_axes().joined(axes[0, 0], axes[1, 0])


def test_robustness_marks_an_impairment_the_study_lacks(synthetic, tmp_path):
    frame = episode_table(synthetic, "robustness")
    (tmp_path / "eval" / "robustness").mkdir(parents=True)
    frame[frame["impairment"] != "delay_steps"].to_parquet(
        tmp_path / "eval" / "robustness" / "episodes.parquet"
    )
    axes = np.array(draw_robustness(tmp_path).axes).reshape(2, 3)
    for ax in axes[:, 1]:
        assert series(ax) == [] and [t.get_text() for t in ax.texts] == ["not in the study"]
    assert all(len(series(ax)) == 1 for ax in axes[:, [0, 2]].flat)


def test_fidelity_curves_per_method_against_the_map_fidelity(synthetic, tmp_path):
    """Per metric, paper mode on a log axis of its samples per transmitter (no tick but
    sample counts), the converged maps beside it on a categorical axis of their own,
    sharing the y axis, joined to no paper-mode point."""
    frame = episode_table(synthetic, "fidelity")
    fig = draw_fidelity(synthetic)
    samples = sorted(load_params().studies.fidelity_samples)
    labels = {100_000: "100k", 1_000_000: "1M", 10_000_000: "10M"}
    methods = list(MAIN_METHODS)
    assert len(fig.axes) == 4
    for (paper, converged), metric in zip(
        (fig.axes[:2], fig.axes[2:]), ("coverage", "mean_rss_dbm")
    ):
        assert paper.get_ylabel() == LABELS[metric]
        assert paper.get_xscale() == "log"
        assert paper.get_xlabel() == "samples per transmitter [-]"
        np.testing.assert_allclose(paper.get_xticks(), samples)
        assert ticklabels(paper) == [labels[n] for n in samples]
        assert ticklabels(converged) == ["converged"] and converged.get_xscale() == "linear"
        assert converged.get_shared_y_axes().joined(paper, converged)
        table = per_city(frame, ["method", "fidelity", "samples_per_tx"], metric)
        drawn = series(paper)
        assert [s["label"] for s in drawn] == [METHODS[m].label for m in methods]
        for k, (method, item) in enumerate(zip(methods, drawn)):
            expected = table.loc[[(method, "paper", n) for n in samples]]
            shift = 10 ** (0.015 * (k - (len(methods) - 1) / 2))
            assert_series(
                item, np.array(samples) * shift, expected["mean"], expected["std"], metric
            )
            assert rgba(item["color"]) == rgba(METHOD_COLORS[method])
        drawn = series(converged)
        assert [s["label"] for s in drawn] == [METHODS[m].label for m in methods]
        for k, (method, item) in enumerate(zip(methods, drawn)):
            expected = table.loc[[(method, "converged", 0)]]
            assert_series(
                item,
                [0.06 * (k - (len(methods) - 1) / 2)],
                expected["mean"],
                expected["std"],
                metric,
            )
            assert item["linestyle"] in ("", "None")
    title, texts = legend_texts(fig)
    assert title == "Twin fidelity: the methods under paper-mode and converged maps, Raleigh"
    assert texts == [METHODS[m].label for m in methods]
    assert "Converged maps have no sample count" in note(fig)
    # A table without the converged maps' episodes is an error, not a figure with a gap.
    (tmp_path / "eval" / "fidelity").mkdir(parents=True)
    frame[frame["fidelity"] == "paper"].to_parquet(
        tmp_path / "eval" / "fidelity" / "episodes.parquet"
    )
    with pytest.raises(ArtifactError, match="no episode on converged maps: run 'sparsepilot eval"):
        draw_fidelity(tmp_path)


# --- training curves ----------------------------------------------------------------------


def moving_average(y: np.ndarray, window: int = WINDOW) -> np.ndarray:
    """The mean of the last ``window`` values (of all so far, for the first ones)."""
    total = np.cumsum(np.asarray(y, float))
    out = total / np.arange(1, len(total) + 1)
    out[window:] = (total[window:] - total[:-window]) / window
    return out


def test_training_curves_are_each_seeds_moving_average_and_their_mean(synthetic):
    fig = draw_training(synthetic)
    axes = fig.axes
    assert [ax.get_ylabel() for ax in axes] == [
        "episode reward [-]",
        "actor loss [-]",
        "critic loss [-]",
    ]
    assert all(ax.get_xlabel() == "environment steps" for ax in axes)
    assert axes[2].get_yscale() == "log" and axes[0].get_yscale() == "linear"
    for ax, (file, column) in zip(
        axes,
        (("episodes", "episode_reward"), ("updates", "actor_loss"), ("updates", "critic_loss")),
    ):
        lines = ax.lines
        assert len(lines) == 2 * (len(TRAIN_SEEDS) + 1)
        for m, method in enumerate(("sparsepilot", "sparsepilot-random")):
            curves = [
                pd.read_csv(synthetic / "models" / method / f"seed-{seed}" / f"{file}.csv")
                for seed in TRAIN_SEEDS
            ]
            drawn = lines[m * (len(TRAIN_SEEDS) + 1) : (m + 1) * (len(TRAIN_SEEDS) + 1)]
            for line, curve in zip(drawn, curves):
                np.testing.assert_allclose(line.get_xdata(), curve["step"])
                np.testing.assert_allclose(line.get_ydata(), moving_average(curve[column]))
                assert line.get_alpha() == 0.35
            grid = np.linspace(
                max(c["step"].iloc[0] for c in curves), min(c["step"].iloc[-1] for c in curves), 200
            )
            mean = np.mean(
                [np.interp(grid, c["step"], moving_average(c[column])) for c in curves], axis=0
            )
            np.testing.assert_allclose(drawn[-1].get_xdata(), grid)
            np.testing.assert_allclose(drawn[-1].get_ydata(), mean)
            assert drawn[-1].get_alpha() is None
            assert {rgba(line.get_color()) for line in drawn} == {rgba(METHOD_COLORS[method])}
    assert legend_texts(fig) == (
        "Training: UCB against random probing",
        ["SparsePilot (UCB probing)", "SparsePilot w/o UCB (random probing)"],
    )
    assert "2 seed(s), 1200 episodes each (SparsePilot)" in note(fig)


# --- the theory study's figure ------------------------------------------------------------

STRATEGIES = {
    "ucb": "sparsepilot",
    "epsilon-greedy": "sparsepilot-epsilon",
    "random": "sparsepilot-random",
}


def theory_tables(folder: Path) -> dict[str, pd.DataFrame]:
    """Lemma 1, Lemma 2 and Theorem 1 tables shaped like the theory study's: three probing
    strategies, two training seeds, three episodes each, several cells per probe count."""
    rng = np.random.default_rng(3)
    lemma1, lemma2, theorem1 = [], [], []
    errors = ("err_q", "err_q_probed", "err_outage", "err_deficiency")
    for probing in STRATEGIES:
        for train_seed in (0, 1):
            for seed in (1, 2, 3):
                key = {"probing": probing, "train_seed": train_seed, "seed": seed}
                for belief in ("estimated", "ideal-probed"):
                    lemma1 += [
                        {
                            "belief": belief,
                            **key,
                            "n": n,
                            "cell": cell,
                            **{e: abs(rng.normal(0.5 / n, 0.1)) for e in errors},
                        }
                        for n in (1, 2, 3, 4)
                        for cell in range(3)
                    ]
                    lemma2 += [
                        {
                            "belief": belief,
                            **key,
                            "t": t,
                            "cumulative": t * rng.uniform(0.5, 2),
                            "bound_auer": 10 * np.log(t + 1) + rng.uniform(0, 1),
                            # ln t times sum 1 / Delta_m: 0 at t = 1, as the study's.
                            "bound_log": np.log(t) * rng.uniform(2, 4),
                            "oracle_cumulative": 2.0 * t + rng.uniform(0, 1),
                        }
                        for t in (1, 2, 3, 4, 5)
                    ]
    for belief in ("ideal-probed", "ideal-occupied"):
        theorem1 += [
            {
                "belief": belief,
                "train_seed": k,
                "seed": s,
                "distance": rng.uniform(0.01, 0.5),
                "coverage_gap": rng.normal(2, 3),
            }
            for k in (0, 1)
            for s in (1, 2, 3)
        ]
    folder.mkdir(parents=True, exist_ok=True)
    frames = {
        "lemma1": pd.DataFrame(lemma1),
        "lemma2": pd.DataFrame(lemma2),
        "theorem1": pd.DataFrame(theorem1),
    }
    for name, frame in frames.items():
        frame.to_parquet(folder / f"{name}.parquet")
    return frames


def t_band(rows: pd.DataFrame, column: str, by: str) -> pd.DataFrame:
    """Per ``by``: the mean over episodes of each episode's mean of ``column``, with the
    ends of its 95 % t interval (the low end clipped at 0)."""
    out = {}
    for value, group in rows.groupby(by):
        per_episode = group.groupby(["train_seed", "seed"])[column].mean().to_numpy()
        n = len(per_episode)
        radius = stats.t.ppf(0.975, n - 1) * per_episode.std(ddof=1) / np.sqrt(n)
        mean = per_episode.mean()
        out[value] = {"mean": mean, "low": max(mean - radius, 0.0), "high": mean + radius}
    return pd.DataFrame.from_dict(out, orient="index")


def assert_band(item: dict, x, table: pd.DataFrame) -> None:
    np.testing.assert_allclose(item["x"], x)
    np.testing.assert_allclose(item["y"], table["mean"])
    np.testing.assert_allclose(item["ylow"], table["low"])
    np.testing.assert_allclose(item["yhigh"], table["high"])


def test_theory_panels_are_the_studys_tables(tmp_path):
    frames = theory_tables(tmp_path / "theory")
    delta, cells = 0.05, 4
    fig = draw_theory(tmp_path, source=tmp_path / "theory", delta=delta, cells=cells)
    (a, b), (c, d) = np.array(fig.axes[:4]).reshape(2, 2)
    assert [ax.get_title(loc="left") for ax in (a, b, c, d)] == [
        "(a) Lemma 1: running score q_m",
        "(b) Lemma 1 on the belief channels",
        "(c) Lemma 2: probing regret vs the top-K_c oracle",
        "(d) Theorem 1: same policy, ideal vs estimated belief",
    ]
    lemma1 = frames["lemma1"][frames["lemma1"]["belief"] == "estimated"]
    n = np.arange(1, 5)
    for ax, columns in ((a, ("err_q", "err_q_probed")), (b, ("err_outage", "err_deficiency"))):
        drawn = iter(series(ax))
        for k, (probing, method) in enumerate(STRATEGIES.items()):
            rows = lemma1[lemma1["probing"] == probing]
            for column, style in zip(columns, ("-", ":")):
                item = next(drawn)
                assert_band(item, n + (k - 1) * 0.08, t_band(rows, column, "n"))
                assert rgba(item["color"]) == rgba(METHOD_COLORS[method])
                assert item["linestyle"] == style
        assert next(drawn, None) is None
        union, single = plain_lines(ax)
        np.testing.assert_allclose(union.get_xdata(), n)
        np.testing.assert_allclose(union.get_ydata(), np.sqrt(np.log(2 * cells / delta) / (2 * n)))
        np.testing.assert_allclose(single.get_ydata(), np.sqrt(np.log(2 / delta) / (2 * n)))
        assert (ax.get_xlabel(), ax.get_ylabel()) == (
            "probe count n_m of the cell [-]",
            "absolute error [0-1]",
        )
    lemma2 = frames["lemma2"][frames["lemma2"]["belief"] == "estimated"]
    t = np.arange(1, 6)
    drawn = series(c)
    assert len(drawn) == len(STRATEGIES)
    for k, (item, (probing, method)) in enumerate(zip(drawn, STRATEGIES.items())):
        assert_band(
            item,
            t + (k - 1) * 0.06,
            t_band(lemma2[lemma2["probing"] == probing], "cumulative", "t"),
        )
        assert rgba(item["color"]) == rgba(METHOD_COLORS[method])
    ucb = lemma2[lemma2["probing"] == "ucb"].groupby("t").mean(numeric_only=True)
    auer, rate, ceiling = plain_lines(c)
    assert [line.get_linestyle() for line in (auer, rate, ceiling)] == [":", "-.", "-"]
    for line, column in ((auer, "bound_auer"), (ceiling, "oracle_cumulative")):
        np.testing.assert_allclose(line.get_xdata(), t)
        np.testing.assert_allclose(line.get_ydata(), ucb[column])
    # Lemma 2's rate has no constant and is 0 at t = 1 (ln 1 = 0): it is no bound there,
    # nor drawn as one. From t = 2, times the least-squares constant of the UCB regret.
    constant = float(np.linalg.lstsq(ucb[["bound_log"]][1:], ucb["cumulative"][1:])[0][0])
    np.testing.assert_allclose(rate.get_xdata(), t[1:])
    np.testing.assert_allclose(rate.get_ydata(), constant * ucb["bound_log"][1:])
    # What is drawn as a bound lies above the measured regret from the first decision on.
    assert (auer.get_ydata() >= ucb["cumulative"].to_numpy()).all()
    assert c.get_ylabel() == "cumulative regret R_t [badness]"
    theorem1 = frames["theorem1"]
    scatters = [p for p in d.collections if isinstance(p, PathCollection)]
    assert len(scatters) == 2
    legend = [text.get_text() for text in d.get_legend().get_texts()]
    for scatter, text, (belief, color, label) in zip(
        scatters,
        legend,
        (
            ("ideal-probed", "#D55E00", "ideal B at the probed cells"),
            ("ideal-occupied", "#CC79A7", "ideal B at every occupied cell"),
        ),
    ):
        rows = theorem1[theorem1["belief"] == belief]
        np.testing.assert_allclose(scatter.get_offsets(), rows[["distance", "coverage_gap"]])
        assert rgba(scatter.get_facecolor()[0])[:3] == rgba(color)[:3]
        assert text.startswith(f"{label}:\nmean {rows['coverage_gap'].mean():+.1f} pp [")
    assert d.get_ylabel() == "coverage gap, ideal − estimated [pp]"
    _, texts = legend_texts(fig)
    assert texts[:3] == ["UCB probing", "ε-greedy probing", "random probing"]
    assert texts[3] == f"Lemma 1 bound (union over cells, δ = {delta:g})"
    assert texts[6] == f"Lemma 2's rate {constant:.2g} Σ ln t / Δ_m (fitted, not a bound)"
    assert texts[5] == "Lemma 2: UCB1 bound (Auer et al.)"


# --- the belief-value figure ----------------------------------------------------------------


def test_belief_value_rows_are_the_differences_and_their_intervals(tmp_path):
    # Two seeds: an interval on one degree of freedom may end past what a difference of
    # coverage shares can reach (the default configuration's low ends).
    rows = [
        {
            "config": config,
            "contrast": "x",
            "method": "sparsepilot",
            "reference": ref,
            "mean_pp": mean + shift,
            "low_pp": lows[k],
            "high_pp": mean + shift + 3,
            "seeds": 2,
            "episodes": 20,
            "verdict": "within noise",
        }
        for config, mean, lows in (
            ("default", -2.0, (-228.0, -150.4)),
            ("one-hotspot", 4.0, (1.0, 1.5)),
            ("paper-1m", 1.0, (-3.0, -2.5)),
        )
        for k, (shift, ref) in enumerate(((0.0, "sparsepilot-noinfo"), (0.5, "sparsepilot-blind")))
    ]
    values = pd.DataFrame(rows)
    source = tmp_path / "eval" / "belief-value-summary"
    source.mkdir(parents=True)
    values.to_csv(source / "values.csv", index=False)
    fig = draw_belief_value(tmp_path)
    ax = fig.axes[0]
    limit = 1.1 * 7.5  # the widest interval end a coverage difference can reach: +7.5 pp
    assert ax.get_xlim() == pytest.approx((-limit, limit))
    assert ticklabels(ax, "y") == ["default", "one hotspot", "1M-sample maps"]
    assert ax.get_xlabel() == "SparsePilot's coverage minus the twin's [pp]"
    assert fig.get_suptitle() == (
        "What the belief is worth: SparsePilot minus its no-information twins"
    )
    drawn = series(ax)
    assert [s["label"] for s in drawn] == [
        "against the policy trained without reports",
        "against its own policy given no reports",
    ]
    for item, (reference, offset, color) in zip(
        drawn,
        (
            ("sparsepilot-noinfo", -0.15, "sparsepilot-noinfo"),
            ("sparsepilot-blind", 0.15, "sparsepilot-blind"),
        ),
    ):
        part = values[values["reference"] == reference]
        np.testing.assert_allclose(item["x"], part["mean_pp"])
        np.testing.assert_allclose(item["y"], np.arange(3) + offset)
        np.testing.assert_allclose(item["xerr_y"], np.arange(3) + offset)
        np.testing.assert_allclose(item["xlow"], part["low_pp"].clip(-limit, limit))
        np.testing.assert_allclose(item["xhigh"], part["high_pp"])
        assert rgba(item["color"]) == rgba(METHOD_COLORS[color])
    # An end past the axis ends in an arrow at the left edge, in its row, its value printed.
    [zero] = [line for line in plain_lines(ax) if line.get_marker() in ("None", None, "")]
    np.testing.assert_allclose(zero.get_xdata(), [0.0, 0.0])
    arrows = [line for line in plain_lines(ax) if line is not zero]
    assert [line.get_marker() for line in arrows] == ["<", "<"]
    np.testing.assert_allclose(
        [(line.get_xdata()[0], line.get_ydata()[0]) for line in arrows],
        [(-limit, -0.15), (-limit, 0.15)],
    )
    assert [rgba(line.get_color()) for line in arrows] == [
        rgba(METHOD_COLORS["sparsepilot-noinfo"]),
        rgba(METHOD_COLORS["sparsepilot-blind"]),
    ]
    assert [t.get_text() for t in ax.texts] == ["-228", "-150"]
    np.testing.assert_allclose([t.xy for t in ax.texts], [(-limit, -0.15), (-limit, 0.15)])
    assert "(2 seeds x 20 episodes per configuration)" in note(fig)
    assert "an arrowhead at the edge: the interval goes on past the axis" in note(fig)
    # Every interval inside the axis: no arrowhead, and the note promises none.
    values.loc[values["config"] == "default", "low_pp"] = -5.0
    values.to_csv(source / "values.csv", index=False)
    fig = draw_belief_value(tmp_path)
    ax = fig.axes[0]
    assert [line.get_marker() for line in plain_lines(ax)] == ["None"] and not ax.texts
    assert "arrow" not in note(fig)


# --- the RSS maps, from real episode logs -------------------------------------------------


def test_rss_maps_show_the_logged_deployments_on_the_maps_the_users_heard(logged, small):
    fig = draw_rss_maps(logged, params=small, seed=6)
    folder = logged / "logs" / "cross-city"
    logs = {
        "greedy": read_log(folder / "town__greedy__default.mcap"),
        "sparsepilot": read_log(folder / "town__sparsepilot__default__seed-1.mcap"),
    }
    threshold = float(logs["greedy"].run["threshold_dbm"])
    records = {m: {int(r.seed): r for r, _ in log.episodes}[6] for m, log in logs.items()}
    first = records["greedy"]
    panels = [
        (
            "initial deployment (Static's throughout)",
            first.initial_uavs,
            first.initial_best_rss_dbm,
            first.initial_coverage,
        )
    ]
    trained = {"greedy": "", "sparsepilot": " (training seed 1)"}
    panels += [
        (
            f"{METHODS[m].label}{trained[m]} after T = {r.steps[-1].t}",
            r.steps[-1].uavs,
            r.steps[-1].best_rss_dbm,
            r.steps[-1].coverage,
        )
        for m, r in records.items()
    ]
    *maps, colorbar = fig.axes
    assert len(maps) == len(panels) == 3
    h = small.scene.region_half_size_m
    for ax, (title, uavs, rss, coverage) in zip(maps, panels):
        assert ax.get_title() == f"{title}\ncoverage {100 * coverage:.1f} %"
        [image] = ax.images
        assert image.get_extent() == pytest.approx((-h, h, -h, h))
        assert image.get_clim() == (-140.0, -40.0)
        covered, uncovered, drones = [c for c in ax.collections if isinstance(c, PathCollection)]
        assert len([c for c in ax.collections if isinstance(c, PolyCollection)]) == 1
        np.testing.assert_allclose(covered.get_offsets(), first.users[rss >= threshold])
        np.testing.assert_allclose(uncovered.get_offsets(), first.users[rss < threshold])
        np.testing.assert_allclose(drones.get_offsets(), uavs[:, :2])
        # The map is the one the users' RSS was read from: at each user's cell it holds
        # that user's best RSS; where no ray arrives (grey) the user had the floor.
        data = np.ma.filled(image.get_array().astype(float), np.nan)
        side = data.shape[0]
        cell = np.floor((first.users + h) / (2 * h / side)).astype(int)
        at_users = data[cell[:, 1], cell[:, 0]]
        reached = np.isfinite(at_users)
        assert reached.sum() >= 10 and (~reached).any()
        np.testing.assert_allclose(at_users[reached], rss[reached], atol=1e-4)
        np.testing.assert_allclose(rss[~reached], -140.0)
    [line] = colorbar.lines
    np.testing.assert_allclose(line.get_ydata(), [threshold, threshold])
    assert colorbar.get_ylabel() == "best RSS [dBm]"
    assert "seed 6" in note(fig)
    # The default episode is the first seed every log holds.
    assert note(draw_rss_maps(logged, params=small)).startswith("One episode (seed 5)")


# --- the probing table --------------------------------------------------------------------

_CELL = re.compile(r"^(-?[\d.]+) ± (-?[\d.]+)(?: \[(-?[\d.]+), (-?[\d.]+)\])?$")


def _close(text: str, value: float) -> bool:
    """``text`` is ``value`` rounded to the digits it shows."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    return abs(float(text) - value) <= 0.5 * 10**-decimals + 1e-9


def markdown_tables(text: str) -> list[list[list[str]]]:
    """Every Markdown table of ``text``, as rows of cells (the header first)."""
    tables, current = [], []
    for line in text.splitlines() + [""]:
        if line.startswith("|"):
            if not set(line) <= set("|- "):
                current.append([c.strip() for c in line.strip("|").split(" | ")])
        elif current:
            tables.append(current)
            current = []
    return tables


def test_probing_table_cells_are_the_episodes_cross_city_averages(synthetic, tmp_path):
    from sparsepilot.evaluation.stage import study_tables
    from sparsepilot.evaluation.studies import studies_from_params

    study = studies_from_params(load_params())["probing"]
    frame = episode_table(synthetic, "probing")
    frame = frame[frame["method"].isin(study.methods)].assign(
        distinct_cells=lambda f: f["measurements"] / 3 + np.arange(len(f)) % 5
    )
    tables = study_tables(study, frame)
    artifacts = tmp_path / "artifacts"
    (artifacts / "eval" / "probing").mkdir(parents=True)
    (artifacts / "eval" / "probing" / "tables.md").write_text(tables.markdown)
    (artifacts / "eval" / "probing" / "tables.tex").write_text(tables.latex)
    md, tex = make_probing_table(artifacts, tmp_path / "out")
    assert md.read_text() == tables.markdown and tex.read_text() == tables.latex

    main, *per_city_tables = markdown_tables(md.read_text())
    metrics = {
        "coverage [%]": "coverage",
        "mean RSS [dBm]": "mean_rss_dbm",
        "measurements": "measurements",
        "distinct cells": "distinct_cells",
    }
    header, *rows = main
    assert header[0] == "method" and len(header) == 1 + len(metrics)
    assert [r[0] for r in rows] == [METHODS[m].label for m in dict.fromkeys(frame["method"])]
    for row in rows:
        method = next(m for m in study.methods if METHODS[m].label == row[0])
        part = frame[frame["method"] == method]
        for name, cell in zip(header[1:], row[1:]):
            metric = next(v for k, v in metrics.items() if name.startswith(k))
            mean, std, low, high = _CELL.match(cell).groups()
            expected = average(part, ["method"], metric).loc[method]
            assert _close(mean, expected["mean"]) and _close(std, expected["std"]), (name, cell)
            # The interval across the training seeds' cross-city averages.
            seeds = (
                part.groupby(["train_seed", "city"])[metric]
                .mean()
                .groupby("train_seed")
                .mean()
                .to_numpy()
            )
            if len(seeds) > 1 and np.ptp(seeds) > 0:
                radius = (
                    stats.t.ppf(0.975, len(seeds) - 1) * seeds.std(ddof=1) / np.sqrt(len(seeds))
                )
                assert _close(low, seeds.mean() - radius) and _close(high, seeds.mean() + radius)
    # Per city: the coverage across episodes in each city, and the average.
    coverage = next(t for t in per_city_tables if "raleigh" in t[0])
    assert coverage[0] == ["method", "raleigh", "boston", "average"]
    for row in coverage[1:]:
        method = next(m for m in study.methods if METHODS[m].label == row[0])
        part = frame[frame["method"] == method]
        for city, cell in zip(("raleigh", "boston"), row[1:3]):
            rows_ = part[part["city"] == city]
            mean, std, *_ = _CELL.match(cell).groups()
            seed_means = rows_.groupby("train_seed")["coverage"].mean()
            seed_stds = rows_.groupby("train_seed")["coverage"].std(ddof=1)
            assert _close(mean, seed_means.mean()) and _close(std, seed_stds.mean())
    # The LaTeX copy holds the same cells.
    body = tex.read_text().split("\\midrule\n")[1].split("\\bottomrule")[0]
    latex_rows = [
        [c.strip().replace("$\\pm$", "±") for c in line.rstrip(" \\").split(" & ")]
        for line in body.splitlines()
    ]
    assert latex_rows == rows


# --- twin parity ----------------------------------------------------------------------------


def test_twin_parity_points_are_each_positions_differences(synthetic):
    frame = pd.read_parquet(synthetic / "eval" / "twin-parity" / "positions.parquet")
    fig = draw_twin_parity(synthetic)
    cities = ["raleigh", "boston"]
    assert len(fig.axes) == 2 * len(cities)
    for left, right, city in zip(fig.axes[::2], fig.axes[1::2], cities):
        rows = frame[frame["city"] == city]
        x = np.arange(rows["position"].nunique(), dtype=float)
        altitudes = rows.drop_duplicates("position").sort_values("position")["z_m"]
        assert ticklabels(left) == ticklabels(right) == [f"{z:.0f}" for z in altitudes]
        surfaces = "original" if city == "raleigh" else "extruded"
        assert (
            left.get_title(loc="left") == f"{CITY_LABELS[city]} ({surfaces} surfaces): paper mode"
        )
        assert (
            right.get_title(loc="left") == f"{CITY_LABELS[city]} ({surfaces} surfaces): converged"
        )
        points = {line.get_label(): line for line in left.lines}
        bands = {c.get_label(): c for c in left.collections}
        for k, name in enumerate(("paper 100k", "paper 1M")):
            part = rows[rows["map"] == name].sort_values("position")
            shift = (k - 0.5) * DODGE
            line = points[f"ours, {name}"]
            np.testing.assert_allclose(line.get_xdata(), x + shift)
            np.testing.assert_allclose(line.get_ydata(), part["reach_diff_pp"])
            assert rgba(line.get_color()) == rgba(PAPER_COLORS[k])
            segments = np.asarray(bands[f"Sionna ±1 std, {name}"].get_segments())
            np.testing.assert_allclose(segments[:, 0, 0], x + shift)
            np.testing.assert_allclose(segments[:, 0, 1], -100 * part["ref_reach_std"])
            np.testing.assert_allclose(segments[:, 1, 1], 100 * part["ref_reach_std"])
        converged = rows[rows["mode"] == "converged"].sort_values("position")
        [line] = [line for line in right.lines if line.get_label() == "ours, converged"]
        np.testing.assert_allclose(line.get_xdata(), x)
        np.testing.assert_allclose(line.get_ydata(), converged["coverage_diff_pp"])
        assert rgba(line.get_color()) == rgba(CONVERGED_COLOR)
        [band] = right.collections
        segments = np.asarray(band.get_segments())
        np.testing.assert_allclose(segments[:, 1, 1], 100 * converged["ref_coverage_std"])
        targets = sorted(
            line.get_ydata()[0] for line in right.lines if line.get_linestyle() == "--"
        )
        assert targets == [-3.0, 3.0]
        reach = sorted(line.get_ydata()[0] for line in left.lines if line.get_linestyle() == ":")
        assert reach == [-0.2, 0.2]
    title, texts = legend_texts(fig)
    assert title == "Twin parity: our maps against Sionna RT on the original scene XML"
    assert set(texts) == {
        "Sionna ±1 std, paper 100k",
        "ours, paper 100k",
        "Sionna ±1 std, paper 1M",
        "ours, paper 1M",
        "Sionna ±1 std, converged",
        "ours, converged",
        "coverage target ±3 pp",
        "reach target ±0.2 pp",
    }
    assert "mean of 10 Sionna maps at 10,000,000 samples" in note(fig)


def test_twin_parity_without_the_study_names_it(tmp_path):
    with pytest.raises(ArtifactError, match="run 'sparsepilot eval --study twin-parity"):
        FIGURES["twin_parity"](tmp_path / "artifacts", tmp_path / "out")


def test_experiments_panels_are_the_summary_s_values(synthetic):
    from sparsepilot.figures.experiments import draw_experiments

    fig = draw_experiments(synthetic)
    gap, reward, controller, planner = fig.axes[:4]
    values = pd.read_csv(synthetic / "eval" / "experiments-summary" / "values.csv")
    home = [c for c in gap.containers if c.get_label() == "training city"][0]
    np.testing.assert_allclose(np.asarray(home.lines[0].get_xdata(), float), values["home_mean"])
    paper = {line.get_label(): line.get_xdata()[0] for line in gap.lines}
    assert paper["the paper, training city"] == pytest.approx(89.6)
    assert paper["the paper, other cities"] == pytest.approx((7 * 63.08 - 89.6) / 6, abs=0.01)
    assert [t.get_text() for t in gap.get_yticklabels()] == ["paper", "default", "action-target"]
    labels = {c.get_label() for c in reward.containers}
    assert labels == {"SparsePilot", "Best fixed deployment", "Ring"}
    # The legend covers no point or interval end.
    legend = reward.get_legend().get_window_extent(fig._get_renderer())
    for container in reward.containers:
        x, y = container.lines[0].get_data()
        for v in container.lines[2][0].get_segments() if container.lines[2] else []:
            for point in reward.transData.transform(v):
                assert not legend.contains(*point), container.get_label()
        for point in reward.transData.transform(np.column_stack([x, y])):
            assert not legend.contains(*point), container.get_label()
    allc = [c for c in controller.containers if c.get_label() == "all cities"][0]
    np.testing.assert_allclose(np.asarray(allc.lines[0].get_xdata(), float), [-20.0, -10.0])
    bars = [c for c in planner.containers if c.get_label().startswith("reports (belief")][0]
    np.testing.assert_allclose([b.get_height() for b in bars], [1.0, 2.0, 3.0])
    # The learned controller's value of the reports, matched to the planner's cities.
    [learned] = [c for c in planner.containers if c.get_label().startswith("reports to")]
    assert "residual" in learned.get_label()
    np.testing.assert_allclose([b.get_height() for b in learned], [1.5, 1.0, 0.5])
    title = planner.get_title(loc="left")
    assert (
        "\nthe planner's share of perfect information, all cities:\nplanner 0.25 [0.00, 0.30]"
        in (title)
    )
    assert planner.get_ylim()[1] >= 1.5 * 14.0  # the legend's headroom over the tallest bar

    # A second experiment of the planners: its bars beside the first's, hatched, same cities.
    path = synthetic / "eval" / "experiments-summary" / "belief_share.csv"
    shares = pd.read_csv(path)
    other = shares.assign(
        experiment="planner-one-hotspot",
        **{k: shares[k] + 10.0 for k in ("value", "value_low", "value_high")},
        share=(shares["value"] + 10.0) / 12,
    )
    pd.concat([shares, other]).to_csv(path, index=False)
    planner = draw_experiments(synthetic).axes[3]
    reports = [c for c in planner.containers if c.get_label().startswith("reports (belief")]
    assert [c.get_label().rsplit(", ", 1)[1] for c in reports] == ["planner", "planner-one-hotspot"]
    np.testing.assert_allclose([b.get_height() for b in reports[1]], [11.0, 12.0, 13.0])
    assert reports[0][0].get_hatch() is None and reports[1][0].get_hatch()
    assert len(planner.get_xticklabels()) == 3  # each city once
    assert "\nplanner-one-hotspot 1.08 [0.00, 0.30]" in planner.get_title(loc="left")


def test_experiments_without_the_summary_names_it(tmp_path):
    with pytest.raises(ArtifactError, match="run 'sparsepilot eval --study experiments-summary"):
        FIGURES["experiments"](tmp_path / "artifacts", tmp_path / "out")


# --- every figure is read back ------------------------------------------------------------

READ_BACK = {
    "rss_maps": test_rss_maps_show_the_logged_deployments_on_the_maps_the_users_heard,
    "motivation": test_motivation_bars_are_the_per_city_means,
    "training": test_training_curves_are_each_seeds_moving_average_and_their_mean,
    "cross_city": test_cross_city_bars_and_the_best_fixed_deployment,
    "horizon": test_horizon_curves_are_the_average_and_two_cities,
    "budget": test_budget_points_are_coverage_and_rss_against_measurements,
    "robustness": test_robustness_curves_per_impairment_and_level,
    "fairness": test_fairness_bars_are_jains_index_and_the_load_variance,
    "fidelity": test_fidelity_curves_per_method_against_the_map_fidelity,
    "theory": test_theory_panels_are_the_studys_tables,
    "belief_value": test_belief_value_rows_are_the_differences_and_their_intervals,
    "probing_table": test_probing_table_cells_are_the_episodes_cross_city_averages,
    "twin_parity": test_twin_parity_points_are_each_positions_differences,
    "experiments": test_experiments_panels_are_the_summary_s_values,
}


def test_every_figure_is_read_back():
    assert list(READ_BACK) == list(FIGURES)


def test_error_bars_stay_inside_a_metrics_range():
    """A load variance's std bar would reach below zero: bars are cut at the metric's
    range; a metric without one keeps its symmetric bar."""
    from sparsepilot.figures.style import bounded_yerr

    yerr = bounded_yerr([1.0, 50.0], [5.0, 5.0], "load_variance")
    np.testing.assert_allclose(yerr, [[1.0, 5.0], [5.0, 5.0]])
    yerr = bounded_yerr([98.0, 2.0], [5.0, 5.0], "coverage")
    np.testing.assert_allclose(yerr, [[5.0, 2.0], [2.0, 5.0]])
    np.testing.assert_allclose(bounded_yerr([-3.0], [5.0], "coverage_gain"), [[5.0], [5.0]])


def test_the_fairness_figure_cuts_its_bars_at_the_metrics_ranges(synthetic, tmp_path):
    """Episodes whose ± std leaves the range, a load variance [users²] below 0 and Jain's
    index above 1: each such bar ends at the bound, every other spans its std, and the
    note says so."""
    rng = np.random.default_rng(0)
    rows = [
        {
            "city": city,
            "method": method,
            "seed": 1000 + e,
            "train_seed": -1,
            "fairness": rng.choice([1.0, 0.6], p=[0.8, 0.2]) if e else 0.6,
            "load_variance": rng.exponential(2.0) if e else 12.0,
        }
        for city in ("raleigh", "boston")
        for method in ("static", "greedy")
        for e in range(6)
    ]
    folder = tmp_path / "eval" / "fairness"
    folder.mkdir(parents=True)
    frame = pd.DataFrame(rows)
    frame.to_parquet(folder / "episodes.parquet", index=False)
    fig = draw_fairness(tmp_path)
    for ax, metric, (lo, hi) in zip(
        fig.axes, ("fairness", "load_variance"), ((0.0, 1.0), (0.0, np.inf))
    ):
        assert ax.get_ylabel() == LABELS[metric]
        stats_ = per_city(frame, ["method", "city"], metric)
        avg = average(frame, ["method"], metric)
        for method, drawn in zip(("static", "greedy"), bars(ax).values()):
            expected = [stats_.loc[(method, c)] for c in ("raleigh", "boston")] + [avg.loc[method]]
            mean = np.array([e["mean"] for e in expected])
            std = np.array([e["std"] for e in expected])
            # The data reach past the bound: the test sees the cut, not a bar inside anyway.
            assert ((mean - std < lo) | (mean + std > hi)).any()
            np.testing.assert_allclose(drawn["low"], np.maximum(mean - std, lo))
            np.testing.assert_allclose(drawn["high"], np.minimum(mean + std, hi))
            assert (drawn["low"] >= lo).all() and (drawn["high"] <= hi).all()
    assert "a bar that would leave its metric's range ends at the bound" in note(fig)
    # Where no bar is cut, the note does not say one is.
    assert "range" not in note(draw_fairness(synthetic))
