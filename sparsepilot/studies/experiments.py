"""Experiments: named configurations of the parameters, each trained and evaluated apart,
to find out which choice makes a gap to the paper.

An experiment ``<name>`` is the profile ``pipeline/profiles/experiment-<name>.yaml`` laid
over the parameters (:mod:`.profiles`); ``default`` has no overrides. Its ``experiment``
section says what it trains and evaluates: every method of ``experiment.trained`` for each
seed of ``experiment.seeds`` (its ``sac.seeds``), in ``sac.train_city``, into its own root
``experiments/experiment-<name>/`` (``sparsepilot train --experiment NAME``); then
``experiment.methods`` on the same paired episodes in ``experiment.cities`` (default
``eval.cities``), with its own parameters (``sparsepilot eval --study experiment
--experiment NAME``), into ``eval/experiment/<name>/`` of the main root:

- ``episodes.parquet``: one row per method, city, training seed and episode;
- ``summary.csv``: per method and city, each metric's mean with its 95 % crossed interval
  over training seeds and episodes (``<metric>``, ``<metric>_low``, ``<metric>_high``);
- ``gap.csv``: per learned method, the training-city gap: its coverage in
  ``sac.train_city`` minus its mean over the other cities evaluated, per training seed and
  episode index, with the crossed interval (NaN where the experiment evaluates no other
  city);
- ``contrasts.csv``: each paired contrast of :func:`contrast_pairs` whose two methods it
  evaluates (a learned method against the blind deployments fitted on training episodes;
  SparsePilot against its no-report twin, paired by training seed; the belief planner
  against its prior-only twin and the best fixed deployment): per city
  and over all cities, coverage a - b per training seed and episode (a blind method's
  episodes stand for every seed), with the crossed interval, and in how many cities a's
  mean is at least b's;
- ``belief_share.csv`` where it evaluates the belief planner, its blind twin and the
  reachable oracle: :func:`belief_shares`;
- ``table.md`` and a manifest.
"""

from __future__ import annotations

import shutil
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..artifacts import MANIFEST, ArtifactLayout, atomic_directory, read_manifest, write_manifest
from ..config import Params
from ..errors import ConfigError
from ..evaluation.gaps import home_and_away, training_city_gap
from ..evaluation.metrics import METRICS, NO_SEED
from ..evaluation.stage import evaluate_study
from ..evaluation.stats import Interval, crossed_interval
from ..evaluation.studies import Study
from ..evaluation.tables import markdown
from ..executor import Executor
from .experiment_configs import EXPERIMENTS, experiment_params, experiments, train_command
from .result import StudyRequest, StudyResult, params_read

__all__ = [
    "SECTIONS",
    "CityGap",
    "city_gaps",
    "belief_shares",
    "contrast_pairs",
    "contrasts",
    "run",
    "summary_rows",
]

#: The sections an evaluation reads, recorded in its manifest.
SECTIONS = (
    "episode",
    "probing",
    "belief",
    "reward",
    "radio",
    "coverage",
    "sac",
    "eval",
    "experiment",
    "perfect_information",
    "planning",
)
#: The metrics an experiment's tables show, in order.
_METRICS = ("coverage", "reward", "mean_rss_dbm", "fairness", "load_variance")


def _table(frame: pd.DataFrame) -> np.ndarray:
    """``[training seeds, episodes]`` of one method's values in one city."""
    return frame.pivot_table(index="train_seed", columns="seed", values="value").to_numpy()


def summary_rows(frame: pd.DataFrame) -> pd.DataFrame:
    """Per method and city, each metric of :data:`_METRICS` the episodes hold: the mean and
    its 95 % crossed interval over training seeds and episodes."""
    rows = []
    for (method, city), part in frame.groupby(["method", "city"], sort=False):
        row: dict[str, object] = {"method": method, "city": city}
        for metric in _METRICS:
            if metric not in part:
                continue
            i = crossed_interval(_table(part.assign(value=part[metric])))
            row.update({metric: i.mean, f"{metric}_low": i.low, f"{metric}_high": i.high})
        row["train_seeds"] = int(part["train_seed"].nunique())
        row["episodes"] = int(part["seed"].nunique())
        rows.append(row)
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class CityGap:
    """One learned method's coverage in the training city (``home``), over the other cities
    (``away``) and the gap between them, each a crossed interval [%, pp]."""

    method: str
    home: Interval
    away: Interval
    gap: Interval


def city_gaps(frame: pd.DataFrame, train_city: str) -> list[CityGap]:
    """:class:`CityGap` of every learned method of ``frame``, in its order."""
    out = []
    for method in frame.loc[frame["train_seed"] != NO_SEED, "method"].unique():
        home, away = home_and_away(frame[frame["method"] == method], train_city)
        none = Interval(np.nan, np.nan, np.nan, 0, 0, 0)
        out.append(
            CityGap(
                str(method),
                crossed_interval(home.to_numpy()) if not home.empty else none,
                crossed_interval(away.to_numpy()) if not away.empty else none,
                training_city_gap(frame, method, train_city),
            )
        )
    return out


#: The blind deployments a learned method is held against (sparsepilot.planning.fitted).
BLIND = ("fixed", "ring")
#: The planners' contrasts: the value of the reports to the belief planner, of perfect
#: information (the reachable oracle), each against the planner's prior-only twin and the
#: best fixed deployment.
PLANNER_PAIRS = (
    ("belief-planner", "belief-planner-blind"),
    ("oracle-reach", "belief-planner-blind"),
    ("belief-planner", "fixed"),
    ("oracle-reach", "fixed"),
    ("belief-planner-blind", "fixed"),
)
#: The learned contrasts: the value of the belief's reports to the controller (the same
#: training without reports, its belief held at the prior).
LEARNED_PAIRS = (("sparsepilot", "sparsepilot-noinfo"),)
#: The share of the value of perfect information the reports recover:
#: (planner - blind) / (oracle - blind), with each blind reference.
SHARES = (
    ("belief-planner", "oracle-reach", "belief-planner-blind"),
    ("belief-planner", "oracle-reach", "fixed"),
)


def _episode_table(frame: pd.DataFrame, method: str) -> pd.DataFrame:
    """A blind method's coverage [%] as a ``[city, episode seed]`` table."""
    part = frame[frame["method"] == method]
    return part.pivot_table(index="city", columns="seed", values="coverage", aggfunc="mean")


def belief_shares(frame: pd.DataFrame, resamples: int = 4000, seed: int = 0) -> pd.DataFrame:
    """For each ``(planner, oracle, blind)`` of :data:`SHARES` that ``frame`` holds: per city
    and over all cities, the value of the reports (planner - blind), of perfect information
    (oracle - blind), both [pp] with their paired t intervals, and their ratio with a 95 %
    percentile interval from resampling the episodes (within each city; the same episodes
    for both values, so the ratio keeps their pairing)."""
    methods = set(frame["method"])
    rng = np.random.default_rng(seed)
    rows = []
    for planner, perfect, blind in SHARES:
        if not {planner, perfect, blind} <= methods:
            continue
        base = _episode_table(frame, blind)
        value = (_episode_table(frame, planner) - base).to_numpy()  # [cities, episodes]
        full = (_episode_table(frame, perfect) - base).to_numpy()
        cities = list(base.index)
        for k, city in enumerate([*cities, "all"]):
            v = value if city == "all" else value[k : k + 1]
            f = full if city == "all" else full[k : k + 1]
            pick = rng.integers(0, v.shape[1], size=(resamples, v.shape[0], v.shape[1]))
            rows_ = np.arange(v.shape[0])[None, :, None]
            ratio = v[rows_, pick].mean(axis=(1, 2)) / f[rows_, pick].mean(axis=(1, 2))
            vi, fi = crossed_interval(v.mean(axis=0)[None]), crossed_interval(f.mean(axis=0)[None])
            rows.append(
                {
                    "planner": planner,
                    "oracle": perfect,
                    "blind": blind,
                    "city": city,
                    "value": vi.mean,
                    "value_low": vi.low,
                    "value_high": vi.high,
                    "perfect": fi.mean,
                    "perfect_low": fi.low,
                    "perfect_high": fi.high,
                    "share": float(v.mean() / f.mean()),
                    "share_low": float(np.quantile(ratio, 0.025)),
                    "share_high": float(np.quantile(ratio, 0.975)),
                    "episodes": v.shape[1],
                }
            )
    return pd.DataFrame(rows)


def contrast_pairs(frame: pd.DataFrame) -> list[tuple[str, str]]:
    """The contrasts ``(a, b)`` whose two methods ``frame`` holds: every learned method
    against each of :data:`BLIND`, then :data:`LEARNED_PAIRS` and :data:`PLANNER_PAIRS`."""
    methods = list(frame["method"].unique())
    learned = list(frame.loc[frame["train_seed"] != NO_SEED, "method"].unique())
    pairs = [(a, b) for a in learned for b in BLIND] + list(LEARNED_PAIRS) + list(PLANNER_PAIRS)
    return [(a, b) for a, b in pairs if a in methods and b in methods]


def _seed_table(
    frame: pd.DataFrame, method: str, city: str | None, metric: str = "coverage"
) -> pd.DataFrame:
    """``method``'s ``metric`` as a ``[training seed, episode seed]`` table in ``city``
    (None: the mean over the cities of ``frame``)."""
    part = frame[frame["method"] == method]
    if city is not None:
        part = part[part["city"] == city]
    return part.pivot_table(index="train_seed", columns="seed", values=metric, aggfunc="mean")


def _difference(a: pd.DataFrame, b: pd.DataFrame) -> np.ndarray:
    """``a - b`` per training seed and episode; a one-row table (a blind method's) stands
    for every training seed of the other."""
    episodes = a.columns.intersection(b.columns)
    a, b = a[episodes], b[episodes]
    if len(a) == 1 or len(b) == 1:
        return a.to_numpy() - b.to_numpy()
    seeds = a.index.intersection(b.index)
    return a.loc[seeds].to_numpy() - b.loc[seeds].to_numpy()


def contrasts(frame: pd.DataFrame) -> pd.DataFrame:
    """Every pair of :func:`contrast_pairs`: per city of ``frame`` and over all of them
    (``city`` "all"), coverage a - b [pp] and the episode return's a - b (``reward_*``,
    under the experiment's own reward), each with its crossed interval, and the cities
    where a's mean coverage is at least b's."""
    rows = []
    cities = list(frame["city"].unique())
    for a, b in contrast_pairs(frame):
        won = 0
        for city in [*cities, None]:
            d = _difference(_seed_table(frame, a, city), _seed_table(frame, b, city))
            i = crossed_interval(d)
            r = crossed_interval(
                _difference(
                    _seed_table(frame, a, city, "reward"), _seed_table(frame, b, city, "reward")
                )
            )
            won += city is not None and i.mean >= 0
            rows.append(
                {
                    "a": a,
                    "b": b,
                    "city": city or "all",
                    "mean": i.mean,
                    "low": i.low,
                    "high": i.high,
                    "reward_mean": r.mean,
                    "reward_low": r.low,
                    "reward_high": r.high,
                    "train_seeds": i.seeds,
                    "episodes": i.episodes,
                    "cities_at_or_above": won if city is None else int(i.mean >= 0),
                    "cities": len(cities) if city is None else 1,
                }
            )
    return pd.DataFrame(
        rows,
        columns=[
            "a",
            "b",
            "city",
            "mean",
            "low",
            "high",
            "reward_mean",
            "reward_low",
            "reward_high",
            "train_seeds",
            "episodes",
            "cities_at_or_above",
            "cities",
        ],
    )


_SHARE_CAPTION = (
    "The value of the reports to the belief planner (planner - blind) and of perfect "
    "information (reachable oracle - blind), coverage [pp] with paired t intervals over "
    "episodes, and their ratio, the share of that value sparse probing recovers (95 % "
    "interval from resampled episodes)"
)


def _share_table(shares: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "blind": shares["blind"],
            "city": shares["city"],
            "reports' value [pp]": [
                f"{r.value:+.2f} [{r.value_low:+.2f}, {r.value_high:+.2f}]"
                for r in shares.itertuples()
            ],
            "perfect information's [pp]": [
                f"{r.perfect:+.2f} [{r.perfect_low:+.2f}, {r.perfect_high:+.2f}]"
                for r in shares.itertuples()
            ],
            "share": [
                f"{r.share:.3f} [{r.share_low:.3f}, {r.share_high:.3f}]"
                for r in shares.itertuples()
            ],
        }
    )


def run(
    params: Params, layout: ArtifactLayout, executor: Executor, request: StudyRequest
) -> StudyResult:
    """Evaluate the experiment ``request.experiment`` (``request.episodes`` paired episodes
    from ``request.seed``, default ``eval.*``).

    Raises
    ------
    ConfigError
        If the request names no experiment, or the experiment is ill-formed.
    ArtifactError
        If the experiment lacks a model (naming the command that trains it).
    """
    name = request.experiment
    if name is None:
        raise ConfigError(
            f"the experiment study evaluates one experiment; name one of "
            f"{', '.join(experiments())} with --experiment."
        )
    params = experiment_params(params, name)
    x = params.experiment
    EXPERIMENTS.require_models(layout, name, x.trained, x.seeds, train_command(name))
    own = EXPERIMENTS.layout(layout, name)
    cities = tuple(x.cities or params.eval.cities)
    study = Study(
        "experiment", f"Experiment {name}", x.methods, cities, metrics=("coverage", *_METRICS[1:])
    )
    start = time.perf_counter()
    result = evaluate_study(
        study,
        params,
        own.root,
        episodes=request.episodes,
        seed=request.seed,
        executor=executor,
        logs=False,
        progress=request.progress,
    )
    frame = result.episodes
    summary = summary_rows(frame)
    train_city = params.sac.train_city
    gaps = city_gaps(frame, train_city)
    gap_frame = pd.DataFrame(
        [
            {
                "method": g.method,
                "train_city": train_city,
                **{
                    f"{k}_{p}": getattr(getattr(g, k), p)
                    for k in ("home", "away", "gap")
                    for p in ("mean", "low", "high")
                },
                "train_seeds": g.gap.seeds,
                "episodes": g.gap.episodes,
            }
            for g in gaps
        ]
    )
    paired = contrasts(frame)
    shares = belief_shares(frame)
    out = layout.eval("experiment") / name
    table = pd.DataFrame(
        {
            "method": summary["method"],
            "city": summary["city"],
            **{
                f"{METRICS[m][0]} [{METRICS[m][1]}]".replace(" []", ""): [
                    f"{r[m]:.2f} [{r[m + '_low']:.2f}, {r[m + '_high']:.2f}]"
                    for _, r in summary.iterrows()
                ]
                for m in _METRICS
                if m in summary
            },
        }
    )
    gap_table = pd.DataFrame(
        {
            "method": [g.method for g in gaps],
            f"{train_city} [%]": [
                f"{g.home.mean:.2f} [{g.home.low:.2f}, {g.home.high:.2f}]" for g in gaps
            ],
            "other cities [%]": [
                f"{g.away.mean:.2f} [{g.away.low:.2f}, {g.away.high:.2f}]" for g in gaps
            ],
            "training-city gap [pp]": [str(g.gap) for g in gaps],
        }
    )
    contrast_table = pd.DataFrame(
        {
            "a - b": [f"{r.a} - {r.b}" for r in paired.itertuples()],
            "city": paired["city"],
            "coverage [pp]": [
                f"{r.mean:+.2f} [{r.low:+.2f}, {r.high:+.2f}]" for r in paired.itertuples()
            ],
            "cities a >= b": [f"{r.cities_at_or_above} / {r.cities}" for r in paired.itertuples()],
        }
    )
    contrast_caption = (
        f"Experiment {name}: paired contrasts, coverage a - b per training seed and episode "
        f"(a blind method's episodes stand for every seed); mean [95 % crossed interval]"
    )
    caption = (
        f"Experiment {name}: {len(frame['seed'].unique())} paired episodes per city, "
        f"training seeds {', '.join(map(str, x.seeds))}; mean [95 % crossed interval]"
    )
    gap_caption = (
        f"Experiment {name}: coverage in the training city ({train_city}) against the other "
        f"cities evaluated, paired by training seed and episode"
    )
    with atomic_directory(out) as tmp:
        shutil.copytree(
            result.directory, tmp, dirs_exist_ok=True, ignore=shutil.ignore_patterns(MANIFEST)
        )
        summary.to_csv(tmp / "summary.csv", index=False)
        gap_frame.to_csv(tmp / "gap.csv", index=False)
        paired.to_csv(tmp / "contrasts.csv", index=False)
        if not shares.empty:
            shares.to_csv(tmp / "belief_share.csv", index=False)
        (tmp / "table.md").write_text(
            markdown(table, caption)
            + "\n"
            + markdown(gap_table, gap_caption)
            + "\n"
            + markdown(contrast_table, contrast_caption)
            + ("" if shares.empty else "\n" + markdown(_share_table(shares), _SHARE_CAPTION)),
            encoding="utf-8",
        )
        write_manifest(
            tmp,
            stage="experiment",
            inputs={"experiment": name, **read_manifest(result.directory)["inputs"]},
            params=params_read(params, SECTIONS),
            summary={
                "experiment": name,
                "episodes": len(frame),
                "cities": list(cities),
                "methods": list(x.methods),
                "train_seeds": list(x.seeds),
                "executor": executor.describe(),
                "seconds": round(time.perf_counter() - start, 1),
            },
        )
    return StudyResult(
        "experiment",
        out,
        ((caption, table), (gap_caption, gap_table), (contrast_caption, contrast_table)),
        result.warnings,
    )
