"""Every evaluated experiment side by side (``sparsepilot eval --study
experiments-summary``): per experiment and learned method, its coverage in the training
city, its mean over the other cities and the training-city gap between them, each with its
95 % crossed interval, and each one's difference to the ``default`` experiment's, paired by
training seed and episode; beside them the paper's pattern at the default setting, derived
from its reported numbers (``pipeline/paper.yaml``: the training city's 89.60 % and the
seven-city mean 63.08 % give the six others' mean).

Beside the gap, each experiment's controller against the blind deployments and its
metrics over all cities, and the value of the reports: to a learned controller where an
experiment trains its no-report twin, to the belief planner in the planner experiment.

Writes ``eval/experiments-summary/``: ``values.csv`` (one row per experiment and method:
``home``, ``away`` and ``gap`` as mean / low / high, and ``home_vs_default`` and
``gap_vs_default`` likewise), ``controller.csv`` (every experiment's paired contrasts of a
learned method against a blind deployment, from its ``contrasts.csv``), ``belief.csv``
(likewise, SparsePilot against its no-report twin where an experiment trains both),
``metrics.csv``
(per experiment and method, each metric over all cities: coverage, episode return under
the experiment's own reward, mean RSS, Jain's index and load variance, mean and crossed
interval), ``belief_share.csv`` (the experiments' shares of perfect information's value the
reports recover, where one evaluates the planners), ``versus.csv`` (each experiment
against the one its ``experiment.versus`` names: every learned method both evaluate, its
coverage, and its episode return where both have the same reward, a - b in the training
city and over the cities both evaluate, paired by training seed and episode), ``table.md``
and a manifest. Of the parameters it reads only each experiment's profile, for
``experiment.versus`` and its reward (each experiment's training city is its evaluation's,
from its manifest); it runs no task.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from ..artifacts import (
    EPISODES_FILE,
    ArtifactLayout,
    atomic_directory,
    read_manifest,
    run_first,
    sha256_file,
    write_manifest,
)
from ..config import Params, default_params_path
from ..evaluation.gaps import PAPER_ROW, home_and_away, paper_gap
from ..evaluation.stats import Interval, crossed_interval
from ..evaluation.tables import markdown
from ..executor import Executor
from ..methods import METHODS
from .experiment_configs import DEFAULT, experiment_params, experiments
from .experiments import BLIND, LEARNED_PAIRS, city_gaps
from .result import StudyRequest, StudyResult

__all__ = ["run", "paper_pattern", "paired_experiments", "versus"]

_NAN = Interval(np.nan, np.nan, np.nan, 0, 0, 0)


def paper_pattern(paper_yaml: Path) -> dict[str, float]:
    """:func:`~sparsepilot.evaluation.gaps.paper_gap` of the paper's numbers in
    ``paper_yaml``."""
    return paper_gap(yaml.safe_load(paper_yaml.read_text(encoding="utf-8")))


def versus(
    frame: pd.DataFrame, default: pd.DataFrame, method: str, train_city: str
) -> tuple[Interval, Interval]:
    """``method``'s training-city coverage and gap minus the default experiment's, paired by
    training seed and episode index [pp]."""
    pairs = []
    for part in (frame, default):
        home, away = home_and_away(part[part["method"] == method], train_city)
        pairs.append((home, away))
    (home, away), (home0, away0) = pairs
    if home.empty or home0.empty:
        return _NAN, _NAN
    d_home = (home - home0).dropna(axis=0, how="all").dropna(axis=1)
    d_gap = ((home - away) - (home0 - away0)).dropna(axis=0, how="all").dropna(axis=1)
    return (
        crossed_interval(d_home.to_numpy()) if d_home.size else _NAN,
        crossed_interval(d_gap.to_numpy()) if d_gap.size and not away.empty else _NAN,
    )


#: The metrics ``versus.csv`` pairs between two experiments.
_VERSUS_METRICS = ("coverage", "reward")


def paired_experiments(
    frame: pd.DataFrame, other: pd.DataFrame, train_city: str, same_reward: bool = True
) -> list[dict[str, Any]]:
    """Every learned method that both experiments' episodes hold: its
    :data:`_VERSUS_METRICS` in ``frame`` minus in ``other``, paired by training seed and
    episode seed, in ``train_city`` and averaged over the cities both evaluate (``city``
    ``"all"``), each a crossed interval over the seeds both trained. Coverage in [pp]; the
    episode return in the rewards' units, NaN unless ``same_reward`` (two rewards' returns
    are not on one scale)."""
    metrics = _VERSUS_METRICS if same_reward else ("coverage",)
    rows: list[dict[str, Any]] = []
    shared = [
        m
        for m in frame["method"].unique()
        if m in METHODS and METHODS[m].learned and m in set(other["method"])
    ]
    for method in shared:
        a, b = frame[frame["method"] == method], other[other["method"] == method]
        both = sorted(set(a["city"]) & set(b["city"]))
        for city, keep in ((train_city, [train_city]), ("all", both)):
            if city == train_city and train_city not in both:
                continue
            row: dict[str, Any] = {"method": method, "city": city, "cities": len(keep)}
            row.update({f"reward_{p}": np.nan for p in ("mean", "low", "high")})
            for metric in metrics:
                ta, tb = (
                    part[part["city"].isin(keep)].pivot_table(
                        index="train_seed", columns="seed", values=metric, aggfunc="mean"
                    )
                    for part in (a, b)
                )
                d = (ta - tb).dropna(axis=0, how="all").dropna(axis=1)
                interval = crossed_interval(d.to_numpy()) if d.size else _NAN
                row.update(_cells(metric, interval))
                if metric == "coverage":
                    row.update(train_seeds=interval.seeds, episodes=interval.episodes)
            rows.append(row)
    return rows


_VERSUS_CAPTION = (
    "Each experiment against the one it changes (its experiment.versus): a learned method's "
    "coverage a - b [pp] and episode return a - b (where both have the same reward) in the "
    "training city and over the cities both evaluate, paired by training seed and episode, "
    "mean [95 % crossed interval]"
)


def _signed(r: pd.Series, prefix: str = "") -> str:
    """``r``'s ``<prefix>mean`` [``low``, ``high``] as signed differences; "-" where the mean
    is not finite."""
    mean, low, high = (float(r[f"{prefix}{k}"]) for k in ("mean", "low", "high"))
    return f"{mean:+.2f} [{low:+.2f}, {high:+.2f}]" if np.isfinite(mean) else "-"


def _versus_table(pairs: pd.DataFrame) -> pd.DataFrame:
    if pairs.empty:
        return pairs
    return pd.DataFrame(
        {
            "a - b": [f"{r.experiment} - {r.versus}" for r in pairs.itertuples()],
            "method": pairs["method"],
            "city": pairs["city"],
            "seeds": pairs["train_seeds"],
            "coverage [pp]": [_signed(r, "coverage_") for _, r in pairs.iterrows()],
            "return": [_signed(r, "reward_") for _, r in pairs.iterrows()],
        }
    )


#: The metrics ``metrics.csv`` gives over all cities.
_METRICS = ("coverage", "reward", "mean_rss_dbm", "fairness", "load_variance")


def metrics_over_cities(frame: pd.DataFrame) -> pd.DataFrame:
    """Per method of ``frame``, each metric of :data:`_METRICS` it holds averaged over its
    cities per training seed and episode, with its crossed interval."""
    rows = []
    for method, part in frame.groupby("method", sort=False):
        row: dict[str, Any] = {"method": method}
        for metric in _METRICS:
            if metric in part:
                table = part.pivot_table(
                    index="train_seed", columns="seed", values=metric, aggfunc="mean"
                )
                row.update(_cells(metric, crossed_interval(table.to_numpy())))
        rows.append(row)
    return pd.DataFrame(rows)


def _cells(prefix: str, interval: Interval) -> dict[str, float]:
    return {
        f"{prefix}_mean": interval.mean,
        f"{prefix}_low": interval.low,
        f"{prefix}_high": interval.high,
    }


_CONTROLLER_CAPTION = (
    "The controllers against the blind deployments fitted on training episodes: coverage "
    "a - b [pp] in the training city and over all cities, mean [95 % crossed interval], and "
    "the cities where a's mean is at least b's"
)


_BELIEF_CAPTION = (
    "The reports' value to a learned controller: SparsePilot minus its twin trained and "
    "flown without reports (the belief held at the prior), paired by training seed and "
    "episode: coverage a - b [pp] in the training city and over all cities, mean [95 % "
    "crossed interval], and the cities where a's mean is at least b's"
)


def _controller_table(controller: pd.DataFrame) -> pd.DataFrame:
    if controller.empty:
        return controller
    rows = []
    for (experiment, a, b), part in controller.groupby(["experiment", "a", "b"], sort=False):
        everywhere = part[part["city"] == "all"].iloc[0]
        home = part[part["city"] == part["train_city"]]
        rows.append(
            {
                "experiment": experiment,
                "a - b": f"{a} - {b}",
                "training city [pp]": _signed(home.iloc[0]) if len(home) else "-",
                "all cities [pp]": _signed(everywhere),
                "cities a >= b": (
                    f"{int(everywhere['cities_at_or_above'])} / {int(everywhere['cities'])}"
                ),
            }
        )
    return pd.DataFrame(rows)


def run(
    params: Params, layout: ArtifactLayout, executor: Executor, request: StudyRequest
) -> StudyResult:
    """Summarise every experiment evaluated (``eval/experiment/<name>/``).

    Raises
    ------
    ArtifactError
        If no experiment has been evaluated (naming the command that evaluates one).
    """
    frames: dict[str, pd.DataFrame] = {}
    inputs: dict[str, str] = {}
    cities: dict[str, str] = {}  # experiment -> its training city
    for name in experiments():
        source = layout.eval("experiment") / name / EPISODES_FILE
        if source.is_file():
            frames[name] = pd.read_parquet(source)
            inputs[name] = sha256_file(source)
            cities[name] = read_manifest(source.parent)["params"]["sac"]["train_city"]
    if not frames:
        raise run_first(
            f"no experiment is evaluated in {layout.eval('experiment')}",
            f"sparsepilot eval --study experiment --experiment {DEFAULT}",
        )
    rows: list[dict[str, Any]] = []
    for name, frame in frames.items():
        train_city = cities[name]
        for gap in city_gaps(frame, train_city):
            home_d, gap_d = (
                versus(frame, frames[DEFAULT], gap.method, train_city)
                if DEFAULT in frames and name != DEFAULT and cities[DEFAULT] == train_city
                else (_NAN, _NAN)
            )
            rows.append(
                {
                    "experiment": name,
                    "method": gap.method,
                    **_cells("home", gap.home),
                    **_cells("away", gap.away),
                    **_cells("gap", gap.gap),
                    **_cells("home_vs_default", home_d),
                    **_cells("gap_vs_default", gap_d),
                    "train_seeds": gap.home.seeds,
                    "episodes": gap.home.episodes,
                }
            )
    values = pd.DataFrame(rows)
    side: dict[str, list[pd.DataFrame]] = {
        "controller": [],
        "belief": [],
        "metrics": [],
        "belief_share": [],
        "versus": [],
    }
    for name, frame in frames.items():
        mine = experiment_params(params, name)
        other = mine.experiment.versus
        if other is not None and other in frames and cities[other] == cities[name]:
            same_reward = mine.reward == experiment_params(params, other).reward
            pairs = paired_experiments(frame, frames[other], cities[name], same_reward)
            side["versus"].append(pd.DataFrame(pairs).assign(experiment=name, versus=other))
    for name, frame in frames.items():
        folder = layout.eval("experiment") / name
        side["metrics"].append(metrics_over_cities(frame).assign(experiment=name))
        contrasts = folder / "contrasts.csv"
        if contrasts.is_file():
            c = pd.read_csv(contrasts)
            side["controller"].append(
                c[c["b"].isin(BLIND)].assign(experiment=name, train_city=cities[name])
            )
            learned = pd.Series(list(zip(c["a"], c["b"])), index=c.index).isin(LEARNED_PAIRS)
            side["belief"].append(c[learned].assign(experiment=name, train_city=cities[name]))
        shares = folder / "belief_share.csv"
        if shares.is_file():
            side["belief_share"].append(pd.read_csv(shares).assign(experiment=name))
    tables = {
        k: (pd.concat(v, ignore_index=True) if v else pd.DataFrame()) for k, v in side.items()
    }
    paper = paper_pattern(default_params_path().parent / "paper.yaml")

    def text(r: pd.Series, key: str) -> str:
        if not np.isfinite(r[f"{key}_mean"]):
            return "-"
        return f"{r[f'{key}_mean']:.2f} [{r[f'{key}_low']:.2f}, {r[f'{key}_high']:.2f}]"

    table = pd.DataFrame(
        {
            "experiment": [*values["experiment"], PAPER_ROW],
            "method": [*values["method"], "sparsepilot"],
            "training city": [*(cities[e] for e in values["experiment"]), "raleigh"],
            "training city [%]": [
                *(text(r, "home") for _, r in values.iterrows()),
                f"{paper['home']:.2f}",
            ],
            "other cities [%]": [
                *(text(r, "away") for _, r in values.iterrows()),
                f"{paper['away']:.2f}",
            ],
            "training-city gap [pp]": [
                *(text(r, "gap") for _, r in values.iterrows()),
                f"{paper['gap']:.2f}",
            ],
            "training city vs default [pp]": [
                *(text(r, "home_vs_default") for _, r in values.iterrows()),
                "-",
            ],
            "gap vs default [pp]": [
                *(text(r, "gap_vs_default") for _, r in values.iterrows()),
                "-",
            ],
        }
    )
    caption = (
        "The experiments: coverage in the training city and in the other cities, mean [95 % "
        "crossed interval over training seeds and episodes], and each minus the default "
        "experiment's, paired by training seed and episode; the paper's other-city mean is "
        "derived from its seven-city mean and its Raleigh (its training city)"
    )
    out = layout.eval("experiments-summary")
    with atomic_directory(out) as tmp:
        values.to_csv(tmp / "values.csv", index=False)
        for key, frame in tables.items():
            if not frame.empty:
                frame.to_csv(tmp / f"{key}.csv", index=False)
        text_out = markdown(table, caption)
        for key, side_caption in (
            ("controller", _CONTROLLER_CAPTION),
            ("belief", _BELIEF_CAPTION),
        ):
            side_table = _controller_table(tables[key])
            if not side_table.empty:
                text_out += "\n" + markdown(side_table, side_caption)
        versus_table = _versus_table(tables["versus"])
        if not versus_table.empty:
            text_out += "\n" + markdown(versus_table, _VERSUS_CAPTION)
        (tmp / "table.md").write_text(text_out, encoding="utf-8")
        write_manifest(
            tmp,
            stage="experiments-summary",
            inputs={"episodes": inputs},
            params={},
            summary={"experiments": list(frames), "paper": paper},
        )
    return StudyResult("experiments-summary", out, ((caption, table),))
