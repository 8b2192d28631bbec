"""REPRODUCTION.md: the paper's headline numbers beside the pipeline's, and the shape checks.

Everything here is read from artifacts (``artifacts/eval/<study>/``, the models'
manifests, the figures); the paper's numbers come in as data (``pipeline/paper.yaml``).
A shape check is a paired difference over episodes and training seeds with its 95 %
interval (:func:`~.evaluation.stats.crossed_interval`), judged by
:func:`~.evaluation.stats.verdict`.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .artifacts import (
    MANIFEST,
    ArtifactLayout,
    atomic_write_bytes,
    eval_command,
    train_command,
    verify_artifact,
)
from .errors import ArtifactError
from .evaluation.metrics import NO_SEED, city_average, city_spread, paired_differences
from .evaluation.stats import VERDICTS, Interval, crossed_interval, t_interval, verdict
from .methods import METHODS, PAPER_METHODS

__all__ = [
    "Check",
    "previous_values",
    "reproduction_report",
    "verify_report_inputs",
    "write_report",
]

_FIGURES = [  # file stem, caption
    ("rss_maps", "Dense RSS maps of one scene under different UAV deployments"),
    ("motivation", "Motivation: static vs open-loop vs closed-loop"),
    ("training", "Training curves, UCB vs random probing (Raleigh)"),
    ("cross_city", "Coverage and mean RSS per city, all methods"),
    ("horizon", "Horizon study: coverage and measurements against T"),
    ("budget", "Probing-budget study (Raleigh)"),
    ("robustness", "Robustness to RSS noise, report delay and localisation error"),
    ("fairness", "Jain's fairness and load variance"),
    ("fidelity", "Twin fidelity: coverage per method against the radio map's fidelity"),
    ("theory", "The paper's theory (Lemma 1, Lemma 2, Theorem 1) measured on rollouts"),
    ("belief_value", "The value of the belief per configuration"),
    ("twin_parity", "Twin parity: our maps against Sionna RT per UAV position"),
    ("experiments", "The experiments: training-city gap, reward, controller, the belief's worth"),
]
NOT_RUN = "not run"
# Weakest last: a reversed part sinks a claim, a part that could not be tested leaves it
# untested, and only then does noise in one part make the whole within noise.
_STRENGTH = ("reproduces", "within noise", NOT_RUN, "does not reproduce")
_EPISODE = ["city", "seed"]  # what pairs two methods' episodes (with the training seed)


@dataclass(frozen=True)
class Check:
    """One claim about the shape of the results and what the pipeline's numbers say.

    Attributes
    ----------
    claim
        The paper's claim, in words.
    verdict
        One of :data:`~.evaluation.stats.VERDICTS`, or ``"not run"`` (its study is missing).
    evidence
        The numbers the verdict rests on.
    """

    claim: str
    verdict: str
    evidence: str


def _episodes(artifacts: Path, study: str) -> pd.DataFrame | None:
    """A study's episodes, or None where it has not run."""
    path = ArtifactLayout(artifacts).episodes(study)
    if not path.is_file():
        return None
    frame = pd.read_parquet(path)
    # Tables written before models had seeds: every method then ran once, as one seed.
    return frame if "train_seed" in frame else frame.assign(train_seed=NO_SEED)


def _manifest(path: Path) -> dict[str, Any] | None:
    path = path / MANIFEST
    return json.loads(path.read_text()) if path.is_file() else None


def _models(artifacts: Path, method: str) -> list[tuple[int, dict[str, Any]]]:
    """``(training seed, manifest)`` of each trained model of ``method``, by seed."""
    layout = ArtifactLayout(artifacts)
    found = [(seed, _manifest(layout.model(method, seed))) for seed in layout.model_seeds(method)]
    return [(seed, manifest) for seed, manifest in found if manifest]


def _average(frame: pd.DataFrame, key: str, metric: str) -> pd.DataFrame:
    """Per ``key``: the cross-city average (``mean``, over training seeds,
    :func:`~.evaluation.metrics.city_average`), the std across the per-city means (``std``,
    :func:`~.evaluation.metrics.city_spread`) and the 95 % interval across seeds (``low``,
    ``high``; NaN with one seed, e.g. a baseline)."""
    per_seed = city_average(frame, [key], [metric])
    intervals = {k: t_interval(g.to_numpy()) for k, g in per_seed.groupby(key)[metric]}
    out = pd.DataFrame(
        {k: [i.mean, i.low, i.high] for k, i in intervals.items()}, index=["mean", "low", "high"]
    ).T
    out["std"] = city_spread(frame, [key], [metric]).set_index(key)[metric]
    return out


def _fmt(stats: pd.Series | None, digits: int = 2, scale: float = 1.0) -> str:
    if stats is None or pd.isna(stats["mean"]):
        return NOT_RUN
    text = f"{scale * stats['mean']:.{digits}f}"
    if pd.notna(stats["std"]):
        text += f" ± {scale * stats['std']:.{digits}f}"
    if pd.notna(stats["low"]):
        text += f" [{scale * stats['low']:.{digits}f}, {scale * stats['high']:.{digits}f}]"
    return text


def _row(table: pd.DataFrame, key) -> pd.Series | None:
    return table.loc[key] if key in table.index else None


def _signed(interval: Interval, digits: int) -> str:
    return f"{interval.mean:+.{digits}f} [{interval.low:+.{digits}f}, {interval.high:+.{digits}f}]"


def _shape(interval: Interval, seeded: bool) -> str:
    seeds = f"{interval.seeds} seed{'s' * (interval.seeds != 1)} × " if seeded else ""
    return f"({seeds}{interval.episodes} episodes)"


def _compare(
    frame: pd.DataFrame, a, b, metric: str, name: str, unit: str = "pp", digits: int = 2
) -> tuple[str, str]:
    """Verdict and evidence on ``a - b > 0`` in ``metric``, paired per episode (city and
    episode seed) and training seed (:func:`~.evaluation.metrics.paired_differences`)."""
    table = paired_differences(frame, a, b, metric, _EPISODE)
    if table.size == 0:
        return NOT_RUN, f"{name}: no paired episodes"
    interval = _paired(table)
    unit = f" {unit}" if unit else ""
    return verdict(interval), (
        f"{name}: {_signed(interval, digits)}{unit} "
        f"{_shape(interval, bool((table.index != NO_SEED).any()))}"
    )


def _paired(table: pd.DataFrame) -> Interval:
    """The crossed interval of a table of paired differences ``[seeds, episodes]``."""
    return crossed_interval(table.to_numpy())


def _combine(claim: str, parts: list[tuple[str, str]]) -> Check:
    """The claim's verdict is its weakest part's."""
    worst = max((v for v, _ in parts), key=_STRENGTH.index)
    return Check(claim, worst, "; ".join(text for _, text in parts))


def _label(method: str) -> str:
    return METHODS[method].label


def _ordering(
    frame: pd.DataFrame | None, study: str, methods: list[str], metric: str, claim: str
) -> Check:
    """``methods[0] > methods[1] > ...`` in ``metric``, each adjacent pair paired."""
    if frame is None:
        return Check(claim, NOT_RUN, f"{study} study not run")
    missing = [m for m in methods if m not in set(frame["method"])]
    if missing:
        return Check(claim, NOT_RUN, f"missing from the {study} run: {', '.join(missing)}")
    return _combine(
        claim,
        [
            _compare(frame, a, b, metric, f"{_label(a)} − {_label(b)}")
            for a, b in zip(methods, methods[1:])
        ],
    )


#: The perfect-information stage's rows beside the methods (its average.csv names them):
#: the baseline the paper lacks, what five UAVs spread well buy without any information,
#: and the most information buys.
_DEPLOYMENTS = ("fixed_flown", "oracle_reach")


def _deployments(artifacts: Path) -> list[list[str]]:
    """The cross-city rows of the perfect-information study (DVC stage
    ``perfect-information``), where it has run: mean ± std across the cities."""
    path = ArtifactLayout(artifacts).eval("perfect-information") / "average.csv"
    if not path.is_file():
        return []
    table = pd.read_csv(path).set_index("deployment")
    rows = []
    for key in _DEPLOYMENTS:
        if key in table.index:
            row = table.loc[key]
            spread = "" if pd.isna(row["coverage_std"]) else f" ± {row['coverage_std']:.2f}"
            rows.append(
                [
                    f"cross-city coverage, {row['name']} [%]",
                    "–",
                    f"{row['coverage_mean']:.2f}{spread}",
                ]
            )
    return rows


def _headline(artifacts: Path, paper: dict[str, Any]) -> tuple[list[list[str]], list[Check]]:
    rows: list[list[str]] = []
    cross = _episodes(artifacts, "cross-city")
    checks = [
        _ordering(
            cross,
            "cross-city",
            ["sparsepilot", "sparsepilot-random", "raw-sac", "greedy"],
            "coverage",
            "SparsePilot > w/o UCB > Raw SAC > Greedy (cross-city coverage)",
        ),
        _ordering(
            cross,
            "cross-city",
            ["sparsepilot", "sparsepilot-blind"],
            "coverage",
            "the policy uses its belief map (ours: vs the same policy with the "
            "belief held at its prior)",
        ),
    ]
    if cross is None:
        return rows, checks
    cov = _average(cross, "method", "coverage")
    for method, value in paper["cross_city_coverage_pct"].items():
        rows.append(
            [f"cross-city coverage, {_label(method)} [%]", f"{value:.2f}", _fmt(_row(cov, method))]
        )
    rows.append(
        [
            "cross-city coverage, Static [%]",
            f"~{paper['static_coverage_pct']:g}",
            _fmt(_row(cov, "static")),
        ]
    )
    rows += _deployments(artifacts)
    sp = cross[cross["method"] == "sparsepilot"]
    claim = "about 3 % of the full-observation measurement budget"
    if len(sp):
        gain = _average(sp, "method", "coverage_gain").iloc[0]
        meas = _average(sp, "method", "measurements").iloc[0]
        share = _average(sp, "method", "measurement_share").iloc[0]
        rows += [
            ["coverage gain, SparsePilot [pp]", f"+{paper['coverage_gain_pp']:.2f}", _fmt(gain)],
            [
                "measurements per episode, SparsePilot",
                f"{paper['measurements_per_episode']:.2f}",
                _fmt(meas),
            ],
            [
                "share of the full-observation budget [%]",
                f"~{paper['full_observation_share_pct']:g}",
                _fmt(share, scale=100),
            ],
        ]
        # A range, not a test: the paper's "about 3 %" has no spread to test against.
        inside = 1.0 <= 100 * share["mean"] <= 6.0
        checks.append(
            Check(
                claim,
                VERDICTS[0] if inside else VERDICTS[2],
                f"{100 * share['mean']:.2f} % ({meas['mean']:.2f} reports per "
                f"episode; range checked: 1-6 %)",
            )
        )
    else:
        checks.append(Check(claim, NOT_RUN, "SparsePilot missing from the cross-city run"))
    return rows, checks


def _horizon(artifacts: Path, paper: dict[str, Any]) -> tuple[list[list[str]], list[Check]]:
    claim = "coverage rises with the horizon T"
    frame = _episodes(artifacts, "horizon")
    if frame is None:
        return [], [Check(claim, NOT_RUN, "horizon study not run")]
    cov = _average(frame, "horizon", "coverage").sort_index()
    meas = _average(frame, "horizon", "measurements")
    rows = []
    for t, (p_cov, p_meas) in paper["horizon"].items():
        if int(t) in cov.index:
            rows += [
                [f"horizon T = {t}: coverage [%]", f"{p_cov:.2f}", _fmt(cov.loc[int(t)])],
                [f"horizon T = {t}: measurements", f"{p_meas:.2f}", _fmt(meas.loc[int(t)])],
            ]
    means = ", ".join(f"T={t}: {v:.2f} %" for t, v in cov["mean"].items())
    if len(cov) < 2:
        return rows, [Check(claim, NOT_RUN, f"one horizon only ({means})")]
    first, last = cov.index[0], cov.index[-1]
    # Each horizon runs the same episode seeds, so horizons pair like methods do.
    result, text = _compare(
        frame.assign(method=frame["horizon"]), last, first, "coverage", f"T={last} − T={first}"
    )
    return rows, [Check(claim, result, f"{means}; {text}")]


def _budget(artifacts: Path, paper: dict[str, Any]) -> tuple[list[list[str]], list[Check]]:
    claim = "diminishing returns in the probing budget"
    frame = _episodes(artifacts, "budget")
    if frame is None:
        return [], [Check(claim, NOT_RUN, "budget study not run")]
    cov = _average(frame, "variant", "coverage")
    x = frame.groupby("variant")["measurements"].mean().sort_values()
    best = cov["mean"].idxmax()
    rows = [
        [
            "budget study: best coverage [%]",
            f"{paper['budget']['best_coverage_pct']:.2f}",
            f"{_fmt(cov.loc[best])} ({best})",
        ],
        [
            "budget study: measurements at the best",
            f"~{paper['budget']['probes_at_best']:g}",
            f"{x[best]:.2f}",
        ],
    ]
    if len(x) < 3:
        return rows, [Check(claim, NOT_RUN, f"{len(x)} budget point(s); two slopes need 3")]
    # Per episode (training seed, city, episode seed): coverage at each budget point, in
    # order of the points' mean report counts; the slopes share those counts.
    y = frame.pivot_table(index=["train_seed", *_EPISODE], columns="variant", values="coverage")[
        x.index
    ]
    mid, end = len(x) // 2, len(x) - 1
    low = (y.iloc[:, mid] - y.iloc[:, 0]) / max(x.iloc[mid] - x.iloc[0], 1e-9)
    high = (y.iloc[:, end] - y.iloc[:, mid]) / max(x.iloc[end] - x.iloc[mid], 1e-9)
    table = (low - high).unstack(_EPISODE).dropna(axis=1)
    interval = _paired(table)
    seeded = bool((table.index != NO_SEED).any())
    return rows, [
        Check(
            claim,
            verdict(interval),
            f"coverage per extra report: {low.mean():.3f} pp from {x.iloc[0]:.1f} "
            f"to {x.iloc[mid]:.1f} reports, {high.mean():.3f} pp from there to "
            f"{x.iloc[end]:.1f}; lower − upper slope: {_signed(interval, 3)} pp per "
            f"report {_shape(interval, seeded)}",
        )
    ]


def _robustness(artifacts: Path, paper: dict[str, Any]) -> tuple[list[list[str]], list[Check]]:
    claim = "RSS noise barely matters; delay costs more"
    frame = _episodes(artifacts, "robustness")
    if frame is None:
        return [], [Check(claim, NOT_RUN, "robustness study not run")]
    # One name per impairment and level, so the points pair like methods do.
    frame = frame.assign(method=frame["impairment"] + "=" + frame["level"].map("{:g}".format))
    levels = frame.groupby("impairment")["level"].max()
    clean = "rss_noise_db=0"
    noise = f"rss_noise_db={levels.get('rss_noise_db', 0):g}"
    delay = f"delay_steps={levels.get('delay_steps', 0):g}"
    cov = _average(frame, "method", "coverage")
    rss = _average(frame, "method", "mean_rss_dbm")
    drop = (
        rss.loc["delay_steps=0", "mean"] - rss.loc[delay, "mean"]
        if {"delay_steps=0", delay} <= set(rss.index)
        else np.nan
    )
    r = paper["robustness"]
    rows = [
        [
            "robustness: clean coverage [%]",
            f"{r['clean_coverage_pct']:.2f}",
            _fmt(_row(cov, clean)),
        ],
        [
            "robustness: 6 dB RSS noise [%]",
            f"{r['noise_6db_coverage_pct']:.2f}",
            _fmt(_row(cov, noise)),
        ],
        [
            "robustness: 2-step delay [%]",
            f"{r['delay_2_coverage_pct']:.2f}",
            _fmt(_row(cov, delay)),
        ],
        [
            "robustness: mean-RSS drop with 2-step delay [dB]",
            f"{r['delay_2_rss_drop_db']:.2f}",
            NOT_RUN if pd.isna(drop) else f"{drop:.2f}",
        ],
    ]
    run = {clean, noise, delay} <= set(cov.index)
    if not run or noise == clean or delay == "delay_steps=0":
        return rows, [Check(claim, NOT_RUN, "the clean, noisy and delayed points are not all run")]
    n, d = f"{levels['rss_noise_db']:g} dB noise", f"{levels['delay_steps']:g}-step delay"
    noise_drop = _compare(frame, clean, noise, "coverage", f"clean − {n}")
    delay_drop = _compare(frame, clean, delay, "coverage", f"clean − {d}")
    # (clean - delay) - (clean - noise) per paired episode: the clean run cancels.
    result, text = _compare(frame, noise, delay, "coverage", f"(clean − {d}) − (clean − {n})")
    return rows, [Check(claim, result, f"{noise_drop[1]}; {delay_drop[1]}; {text}")]


def _probing(artifacts: Path, paper: dict[str, Any]) -> tuple[list[list[str]], list[Check]]:
    frame = _episodes(artifacts, "probing")
    rows = []
    if frame is not None:
        cov = _average(frame, "method", "coverage")
        rss = _average(frame, "method", "mean_rss_dbm")
        for method, (p_cov, p_rss) in paper["probing_table"].items():
            if method in cov.index:
                rows.append(
                    [
                        f"probing table, {_label(method)}: coverage [%] / mean RSS [dBm]",
                        f"{p_cov:.2f} / {p_rss:.2f}",
                        f"{_fmt(cov.loc[method])} / {_fmt(rss.loc[method])}",
                    ]
                )
    return rows, [
        _ordering(
            frame,
            "probing",
            ["sparsepilot", "sparsepilot-epsilon", "sparsepilot-random"],
            "coverage",
            "UCB > epsilon-greedy > random probing (probing study coverage)",
        )
    ]


def _other_checks(artifacts: Path) -> list[Check]:
    checks = [
        _ordering(
            _episodes(artifacts, "motivation"),
            "motivation",
            ["closed-loop", "open-loop", "static"],
            "coverage",
            "closed-loop > open-loop > static (motivation)",
        )
    ]
    claim = "SparsePilot best on Jain's index and lowest load variance"
    fairness = _episodes(artifacts, "fairness")
    if fairness is None or "sparsepilot" not in set(fairness["method"]):
        return checks + [Check(claim, NOT_RUN, "fairness study not run")]
    # The paper's methods only: the belief-less diagnostic is ours, not part of its claim.
    others = [m for m in PAPER_METHODS if m != "sparsepilot" and m in set(fairness["method"])]
    parts = [
        _compare(
            fairness,
            "sparsepilot",
            m,
            "fairness",
            f"Jain: SparsePilot − {_label(m)}",
            unit="",
            digits=3,
        )
        for m in others
    ]
    parts += [
        _compare(
            fairness,
            m,
            "sparsepilot",
            "load_variance",
            f"load variance: {_label(m)} − SparsePilot",
            unit="users²",
            digits=1,
        )
        for m in others
    ]
    return checks + [_combine(claim, parts)]


def _fidelity(artifacts: Path) -> list[str]:
    frame = _episodes(artifacts, "fidelity")
    if frame is None:
        return ["The twin-fidelity study has not run."]
    cov = frame.groupby(["variant", "method"], sort=False)["coverage"].mean().unstack("method")
    cov = cov.loc[list(dict.fromkeys(frame["variant"])), list(dict.fromkeys(frame["method"]))]
    lines = [
        "| radio maps | " + " | ".join(_label(m) for m in cov.columns) + " |",
        "| --- |" + " --- |" * len(cov.columns),
    ]
    for variant, row in cov.iterrows():
        lines.append(f"| {variant} | " + " | ".join(f"{v:.2f}" for v in row) + " |")
    ranks = cov.rank(axis=1, ascending=False)
    same = all((ranks.iloc[i] == ranks.iloc[0]).all() for i in range(len(ranks)))
    episodes = frame.groupby(["variant", "method", "train_seed"]).size().max()
    lines += [
        "",
        f"Mean coverage [%] per method ({episodes} episodes per training seed, "
        f"{', '.join(sorted(frame['city'].unique()))}). The ranking of the "
        f"methods is {'the same' if same else 'not the same'} at every fidelity.",
    ]
    pairs = [(a, b) for a, b in _FIDELITY_PAIRS if {a, b} <= set(cov.columns)]
    if pairs:
        lines += [
            "",
            "| radio maps | " + " | ".join(f"{_label(a)} − {_label(b)}" for a, b in pairs) + " |",
            "| --- |" + " --- |" * len(pairs),
        ]
        for variant in cov.index:
            rows = frame[frame["variant"] == variant]
            cells = [
                _signed(_paired(paired_differences(rows, a, b, "coverage", _EPISODE)), 2)
                for a, b in pairs
            ]
            lines.append(f"| {variant} | " + " | ".join(cells) + " |")
        lines += [
            "",
            "Paired coverage differences [pp] with their 95 % intervals over "
            "training seeds and episodes.",
        ]
    return lines


#: The fidelity study's contrasts: what learning buys over the heuristics, and what the
#: probing strategy buys, at each fidelity of the maps.
_FIDELITY_PAIRS = (
    ("sparsepilot", "raw-sac"),
    ("sparsepilot", "sparsepilot-random"),
    ("sparsepilot", "greedy"),
    ("sparsepilot", "static"),
)


def _timings(artifacts: Path) -> list[str]:
    layout = ArtifactLayout(artifacts)
    lines = ["| stage | wall time | notes |", "| --- | --- | --- |"]
    for method in layout.trained_methods():
        for seed, m in _models(artifacts, method):
            s = m["summary"]
            resumed = s.get("resumed_from_step", 0)
            rate = f"{s['steps_per_second']:.1f} steps/s" if s.get("steps_per_second") else ""
            if not resumed:
                note = f"{s['steps']:,} steps, {rate}"
            elif resumed >= s["steps"]:
                note = f"{s['steps']:,} steps, read back from its final checkpoint"
            else:
                note = (
                    f"resumed at step {resumed:,} of {s['steps']:,}: this time and "
                    f"{rate} are the rest's"
                )
            lines.append(f"| train {method} (seed {seed}) | {s['seconds'] / 60:.1f} min | {note} |")
    for study in layout.studies():
        manifest = _manifest(layout.eval(study))
        if manifest and "seconds" in manifest["summary"]:
            s = manifest["summary"]
            cities = s.get("cities", manifest.get("inputs", {}).get("cities", []))
            workers = s.get("executor", {}).get("workers", 1)
            notes = ([f"{s['episodes']} episodes"] if "episodes" in s else []) + [
                f"{len(cities)} cities",
                f"{workers} worker{'s' * (workers != 1)}",
            ]
            lines.append(f"| eval {study} | {s['seconds'] / 60:.1f} min | {', '.join(notes)} |")
    return lines


def _own_table(artifacts: Path, folder: str, what: str, command: str) -> list[str]:
    """A study's own Markdown table (``eval/<folder>/table.md``), as the study wrote it."""
    path = ArtifactLayout(artifacts).eval(folder) / "table.md"
    if not path.is_file():
        return [f"The {what} has not run (`{command}`)."]
    return path.read_text(encoding="utf-8").rstrip().splitlines()


def previous_values(markdown: str) -> tuple[str, dict[str, str]]:
    """The headline numbers of an earlier report this module wrote.

    Parameters
    ----------
    markdown
        That report's text (e.g. ``pipeline/previous/REPRODUCTION.md``).

    Returns
    -------
    label, values
        The date it was generated on (from its first paragraph; "an earlier run" where it
        gives none) and its "ours" column by quantity. A report without a headline table
        gives no values.
    """
    head = markdown.split("## ", 1)[0]
    date = re.search(r"\((\d{4}-\d{2}-\d{2}),", head)
    label = date.group(1) if date else "an earlier run"
    section = markdown.split("## The paper's headline numbers beside ours", 1)
    values: dict[str, str] = {}
    if len(section) == 2:
        for line in section[1].split("\n## ", 1)[0].splitlines():
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) >= 3 and cells[0] not in ("quantity", "---"):
                values[cells[0]] = cells[2]
    return label, values


def _table(rows: list[list[str]], previous: tuple[str, dict[str, str]] | None) -> list[str]:
    header = "| quantity | paper | ours (mean ± std across cities [95 % CI across seeds]) |"
    if previous is None:
        return [header, "| --- | --- | --- |", *(f"| {' | '.join(r)} |" for r in rows)]
    label, values = previous
    return [
        f"{header} previously ({label}) |",
        "| --- | --- | --- | --- |",
        *(f"| {' | '.join(r)} | {values.get(r[0], '–')} |" for r in rows),
    ]


def _trained(artifacts: Path) -> str:
    models = _models(artifacts, "sparsepilot")
    if not models:
        return "no trained SparsePilot model"
    first = models[0][1]
    city = str(first.get("inputs", {}).get("city", "raleigh")).replace("_", " ").title()
    seeds = ", ".join(str(seed) for seed, _ in models)
    return (
        f"policies trained in {city} for {first['summary']['steps']:,} SAC steps, "
        f"{len(models)} training seed{'s' * (len(models) != 1)} ({seeds})"
    )


def reproduction_report(
    artifacts: Path,
    figures_dir: Path,
    paper: dict[str, Any],
    out_dir: Path,
    notes: str = "",
    previous: tuple[str, dict[str, str]] | None = None,
) -> str:
    """The report's Markdown.

    Parameters
    ----------
    artifacts
        The pipeline's artifacts folder (``eval/<study>/``, ``models/<method>/seed-<s>/``).
    figures_dir
        Where ``sparsepilot figures`` wrote the PNGs; links are relative to ``out_dir``.
    paper
        The paper's numbers (``pipeline/paper.yaml``).
    out_dir
        The folder the report is written to.
    notes
        Prose on what differs from the paper (its own section where given).
    previous
        An earlier report's headline numbers (:func:`previous_values`), shown beside
        today's so that a reader sees what changed; ``None``: no such column.
    """
    cross = json.loads(
        ArtifactLayout(artifacts)
        .require_eval("cross-city", MANIFEST, needed_by="the report")
        .read_text()
    )
    rows, checks = _headline(artifacts, paper)
    for part in (_horizon, _budget, _robustness, _probing):
        more_rows, more_checks = part(artifacts, paper)
        rows += more_rows
        checks += more_checks
    checks += _other_checks(artifacts)
    p = cross["params"]
    episodes = _episodes(artifacts, "cross-city")
    per_run = (
        int(episodes.groupby(["city", "method", "train_seed"]).size().max())
        if episodes is not None
        else 0
    )
    mark = {v: v for v in (*VERDICTS, NOT_RUN)} | {VERDICTS[2]: f"**{VERDICTS[2]}**"}
    lines = [
        "# Reproduction report",
        "",
        f"Generated by `sparsepilot report` from the pipeline's artifacts "
        f"({datetime.now(UTC):%Y-%m-%d}, sparsepilot {cross['package_version']}); do not edit "
        f"by hand. Setting: {per_run} episodes per city, method and training seed "
        f"(seeds from {p['eval']['seed']}), cities {', '.join(cross['summary']['cities'])}; "
        f"{_trained(artifacts)}; radio maps "
        f"`{p['radio']['fidelity']}` at {p['radio']['samples_per_tx']:,} samples per "
        f"transmitter.",
        "",
        "## The paper's headline numbers beside ours",
        "",
        "Our twin traces the cities' shared Sionna scenes, but the authors' user layouts, "
        "start and BS sites are unpublished and ours differ, so absolute numbers differ; the "
        "report judges the paper's shape."
        + (
            ""
            if previous is None
            else f" The last column is the earlier report's (`--previous`, generated on "
            f"{previous[0]}; docs/pipeline.md: what it was run with), so that what changed "
            f"shows."
        ),
        "",
        *_table(rows, previous),
        "",
        "## The shape",
        "",
        "Each ordering is a paired difference over the same episodes (and, for two learned "
        "methods, the same training seed), with its 95 % interval over training seeds and "
        "episodes: *reproduces* where the interval lies on the paper's side of zero, *within "
        "noise* where it holds zero, *does not reproduce* where it lies on the other side. A "
        "claim of several comparisons takes its weakest one's verdict.",
        "",
        "| claim | result | ours |",
        "| --- | --- | --- |",
        *(f"| {c.claim} | {mark[c.verdict]} | {c.evidence} |" for c in checks),
        "",
        "## Twin fidelity",
        "",
        *_fidelity(artifacts),
        "",
        "## Twin parity with Sionna RT",
        "",
        "Our UAV maps against Sionna RT on the original scene XML, per city (DVC stage "
        "`twin-parity`, docs/twin-parity.md).",
        "",
        *_own_table(artifacts, "twin-parity", "twin-parity study", eval_command("twin-parity")),
        "",
        "## The paper's theory, measured",
        "",
        *_own_table(artifacts, "theory", "theory study", eval_command("theory")),
        "",
        "## What a belief can be worth",
        "",
        "The value of perfect information: the best blind deployments and the per-episode "
        "oracles, in every evaluated city (DVC stage `perfect-information`).",
        "",
        *_own_table(
            artifacts,
            "perfect-information",
            "perfect-information stage",
            eval_command("perfect-information"),
        ),
        "",
        "The value of the belief: SparsePilot against its twin trained and evaluated without "
        "reports, per configuration (DVC stages `belief-value`, `belief-value-summary`).",
        "",
        *_own_table(
            artifacts,
            "belief-value-summary",
            "belief-value study",
            eval_command("belief-value-summary"),
        ),
        "",
        "## Figures",
        "",
    ]
    for stem, caption in _FIGURES:
        png = figures_dir / f"{stem}.png"
        if png.is_file():
            lines += [f"**{caption}**", "", f"![{caption}]({os.path.relpath(png, out_dir)})", ""]
    lines += [
        "## Run times on this machine",
        "",
        "Each artifact's own time, from its manifest: that of the run that wrote it. An "
        "evaluation run again on filled UAV-map caches takes a fraction of its first "
        "run; the full run's time per stage, from its logs, is in docs/performance.md.",
        "",
        *_timings(artifacts),
        "",
    ]
    if notes:
        lines += ["## What differs and why", "", notes.strip(), ""]
    return "\n".join(lines)


def verify_report_inputs(artifacts: Path) -> None:
    """Check every evaluation and trained model the report reads against its manifest.

    Raises
    ------
    ArtifactError
        For a damaged one: naming it and the command that makes it again (an absent one
        the report skips).
    """
    layout = ArtifactLayout(artifacts)
    remake = [(layout.eval(study), eval_command(study)) for study in layout.studies()]
    remake += [
        (layout.model(method, seed), train_command(method, seed))
        for method in layout.trained_methods()
        for seed in layout.model_seeds(method)
    ]
    for directory, command in remake:
        if not (directory / MANIFEST).is_file():
            continue
        try:
            verify_artifact(directory)
        except ArtifactError as exc:
            raise ArtifactError(f"{str(exc).rstrip('.')}: {command}.") from None


def write_report(
    out: Path,
    artifacts: Path,
    figures_dir: Path,
    paper: dict[str, Any],
    notes: str = "",
    previous: str | None = None,
) -> None:
    """Write the report to ``out`` (whole or not at all): its inputs checked
    (:func:`verify_report_inputs`), then :func:`reproduction_report`, beside the headline
    numbers of ``previous`` (an earlier report's Markdown) where given."""
    verify_report_inputs(artifacts)
    earlier = previous_values(previous) if previous is not None else None
    markdown = reproduction_report(
        artifacts, figures_dir, paper, out.resolve().parent, notes, earlier
    )
    atomic_write_bytes(out, markdown.encode("utf-8"))
