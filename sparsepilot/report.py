"""REPRODUCTION.md: the paper's headline numbers beside the pipeline's, and the shape checks.

Everything here is read from artifacts (``artifacts/eval/<study>/``, the models'
manifests, the figures); the paper's numbers come in as data (``pipeline/paper.yaml``).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .errors import ArtifactError
from .evaluation.methods import METHODS

__all__ = ["Check", "reproduction_report"]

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
]


@dataclass(frozen=True)
class Check:
    """One claim about the shape of the results, and whether the pipeline's numbers hold it."""

    claim: str
    holds: bool | None  # None: its study has not run
    evidence: str


def _episodes(artifacts: Path, study: str) -> pd.DataFrame | None:
    path = artifacts / "eval" / study / "episodes.parquet"
    return pd.read_parquet(path) if path.is_file() else None


def _manifest(path: Path) -> dict[str, Any] | None:
    path = path / "manifest.json"
    return json.loads(path.read_text()) if path.is_file() else None


def _city_average(frame: pd.DataFrame, keys: list[str], metric: str) -> pd.DataFrame:
    """Per ``keys``: the mean over cities of the per-city means, and their std."""
    per_city = frame.groupby(keys + ["city"])[metric].mean()
    grouped = per_city.groupby(keys)
    return pd.DataFrame({"mean": grouped.mean(), "std": grouped.std(ddof=1)})


def _fmt(mean: float, std: float | None = None, digits: int = 2) -> str:
    if mean is None or pd.isna(mean):
        return "not run"
    text = f"{mean:.{digits}f}"
    return text if std is None or pd.isna(std) else f"{text} ± {std:.{digits}f}"


def _headline(artifacts: Path, paper: dict[str, Any]) -> tuple[list[list[str]], list[Check]]:
    rows: list[list[str]] = []
    checks: list[Check] = []
    cross = _episodes(artifacts, "cross-city")
    if cross is not None:
        cov = _city_average(cross, ["method"], "coverage")
        for method, value in paper["cross_city_coverage_pct"].items():
            ours = cov.loc[method] if method in cov.index else None
            rows.append([f"cross-city coverage, {METHODS[method].label} [%]", f"{value:.2f}",
                         _fmt(*(ours.tolist() if ours is not None else [None]))])
        if "static" in cov.index:
            rows.append(["cross-city coverage, Static [%]", f"~{paper['static_coverage_pct']:g}",
                         _fmt(*cov.loc["static"].tolist())])
        sp = cross[cross["method"] == "sparsepilot"]
        if len(sp):
            gain = _city_average(sp, ["method"], "coverage_gain").iloc[0]
            meas = _city_average(sp, ["method"], "measurements").iloc[0]
            share = _city_average(sp, ["method"], "measurement_share").iloc[0]
            rows += [["coverage gain, SparsePilot [pp]", f"+{paper['coverage_gain_pp']:.2f}",
                      _fmt(*gain.tolist())],
                     ["measurements per episode, SparsePilot",
                      f"{paper['measurements_per_episode']:.2f}", _fmt(*meas.tolist())],
                     ["share of the full-observation budget [%]",
                      f"~{paper['full_observation_share_pct']:g}", _fmt(100 * share["mean"],
                                                                         100 * share["std"])]]
            checks.append(Check("about 3 % of the full-observation measurement budget",
                                1.0 <= 100 * share["mean"] <= 6.0,
                                f"{100 * share['mean']:.2f} % ({meas['mean']:.2f} reports "
                                f"per episode)"))
        if {"sparsepilot", "sparsepilot-blind"} <= set(cov.index):
            seen, blind = cov.loc["sparsepilot", "mean"], cov.loc["sparsepilot-blind", "mean"]
            checks.append(Check("the policy uses its belief map (ours: vs the same policy "
                                "with the belief held at its prior)", bool(seen - blind > 1.0),
                                f"{seen:.2f} % with reports, {blind:.2f} % without "
                                f"({seen - blind:+.2f} pp)"))
        order = ["sparsepilot", "sparsepilot-random", "raw-sac", "greedy"]
        if all(m in cov.index for m in order):
            values = [cov.loc[m, "mean"] for m in order]
            checks.append(Check("SparsePilot > w/o UCB > Raw SAC > Greedy (cross-city coverage)",
                                bool(np.all(np.diff(values) < 0)),
                                " > ".join(f"{METHODS[m].label} {v:.2f} %"
                                           for m, v in zip(order, values))))
        else:
            checks.append(Check("SparsePilot > w/o UCB > Raw SAC > Greedy (cross-city coverage)",
                                None, "methods missing from the cross-city run"))
    return rows, checks


def _horizon(artifacts: Path, paper: dict[str, Any]) -> tuple[list[list[str]], list[Check]]:
    frame = _episodes(artifacts, "horizon")
    if frame is None:
        return [], [Check("coverage rises with the horizon T", None, "horizon study not run")]
    cov = _city_average(frame, ["horizon"], "coverage")
    meas = _city_average(frame, ["horizon"], "measurements")
    rows = []
    for t, (p_cov, p_meas) in paper["horizon"].items():
        t = int(t)
        if t in cov.index:
            rows += [[f"horizon T = {t}: coverage [%]", f"{p_cov:.2f}", _fmt(*cov.loc[t].tolist())],
                     [f"horizon T = {t}: measurements", f"{p_meas:.2f}",
                      _fmt(*meas.loc[t].tolist())]]
    series = cov["mean"].sort_index()
    rising = bool(len(series) > 1 and np.corrcoef(series.index, series.to_numpy())[0, 1] > 0
                  and series.iloc[-1] > series.iloc[0])
    return rows, [Check("coverage rises with the horizon T", rising,
                        ", ".join(f"T={t}: {v:.2f} %" for t, v in series.items()))]


def _budget(artifacts: Path, paper: dict[str, Any]) -> tuple[list[list[str]], list[Check]]:
    frame = _episodes(artifacts, "budget")
    if frame is None:
        return [], [Check("diminishing returns in the probing budget", None,
                          "budget study not run")]
    points = frame.groupby("variant")[["measurements", "coverage"]].mean().sort_values(
        "measurements")
    best = points["coverage"].idxmax()
    rows = [["budget study: best coverage [%]", f"{paper['budget']['best_coverage_pct']:.2f}",
             f"{points.loc[best, 'coverage']:.2f} ({best})"],
            ["budget study: measurements at the best", f"~{paper['budget']['probes_at_best']:g}",
             f"{points.loc[best, 'measurements']:.2f}"]]
    x, y = points["measurements"].to_numpy(), points["coverage"].to_numpy()
    half = len(x) // 2
    slope = lambda a, b: (y[b] - y[a]) / max(x[b] - x[a], 1e-9)  # noqa: E731
    low, high = slope(0, half), slope(half, len(x) - 1)
    return rows, [Check("diminishing returns in the probing budget", bool(high < low),
                        f"coverage per extra report: {low:.3f} pp below "
                        f"{x[half]:.1f} reports, {high:.3f} pp above")]


def _robustness(artifacts: Path, paper: dict[str, Any]) -> tuple[list[list[str]], list[Check]]:
    frame = _episodes(artifacts, "robustness")
    if frame is None:
        return [], [Check("RSS noise barely matters; delay costs more", None,
                          "robustness study not run")]
    mean = frame.groupby(["impairment", "level"])[["coverage", "mean_rss_dbm"]].mean()
    get = lambda kind, level, col: (mean.loc[(kind, level), col]  # noqa: E731
                                    if (kind, level) in mean.index else np.nan)
    clean = get("rss_noise_db", 0.0, "coverage")
    noise = get("rss_noise_db", max(frame.loc[frame.impairment == "rss_noise_db", "level"]),
                "coverage")
    delay_level = max(frame.loc[frame.impairment == "delay_steps", "level"])
    delay = get("delay_steps", delay_level, "coverage")
    drop = get("delay_steps", 0.0, "mean_rss_dbm") - get("delay_steps", delay_level,
                                                          "mean_rss_dbm")
    r = paper["robustness"]
    rows = [["robustness: clean coverage [%]", f"{r['clean_coverage_pct']:.2f}", _fmt(clean)],
            ["robustness: 6 dB RSS noise [%]", f"{r['noise_6db_coverage_pct']:.2f}", _fmt(noise)],
            ["robustness: 2-step delay [%]", f"{r['delay_2_coverage_pct']:.2f}", _fmt(delay)],
            ["robustness: mean-RSS drop with 2-step delay [dB]",
             f"{r['delay_2_rss_drop_db']:.2f}", _fmt(drop)]]
    return rows, [Check("RSS noise barely matters; delay costs more", bool(
        abs(clean - noise) < 2.0 and (clean - delay) >= (clean - noise)),
        f"noise: {noise - clean:+.2f} pp, delay: {delay - clean:+.2f} pp")]


def _probing(artifacts: Path, paper: dict[str, Any]) -> list[list[str]]:
    frame = _episodes(artifacts, "probing")
    if frame is None:
        return []
    cov = _city_average(frame, ["method"], "coverage")
    rss = _city_average(frame, ["method"], "mean_rss_dbm")
    rows = []
    for method, (p_cov, p_rss) in paper["probing_table"].items():
        if method in cov.index:
            rows.append([f"probing table, {METHODS[method].label}: coverage [%] / mean RSS [dBm]",
                         f"{p_cov:.2f} / {p_rss:.2f}",
                         f"{_fmt(*cov.loc[method].tolist())} / {_fmt(*rss.loc[method].tolist())}"])
    return rows


def _other_checks(artifacts: Path) -> list[Check]:
    checks = []
    motivation = _episodes(artifacts, "motivation")
    if motivation is not None:
        cov = motivation.groupby("method")["coverage"].mean()
        order = [m for m in ("closed-loop", "open-loop", "static") if m in cov.index]
        checks.append(Check("closed-loop > open-loop > static (motivation)",
                            bool(len(order) == 3 and np.all(np.diff(cov[order]) < 0)),
                            ", ".join(f"{METHODS[m].label} {cov[m]:.2f} %" for m in order)))
    fairness = _episodes(artifacts, "fairness")
    if fairness is not None:
        jain = _city_average(fairness, ["method"], "fairness")["mean"]
        var = _city_average(fairness, ["method"], "load_variance")["mean"]
        checks.append(Check("SparsePilot best on Jain's index and load variance",
                            bool(jain.idxmax() == "sparsepilot" and var.idxmin() == "sparsepilot"),
                            f"highest Jain: {METHODS[jain.idxmax()].label} ({jain.max():.3f}); "
                            f"lowest load variance: {METHODS[var.idxmin()].label} "
                            f"({var.min():.4f})"))
    return checks


def _fidelity(artifacts: Path) -> list[str]:
    frame = _episodes(artifacts, "fidelity")
    if frame is None:
        return ["The twin-fidelity study has not run."]
    cov = frame.groupby(["variant", "method"], sort=False)["coverage"].mean().unstack("method")
    cov = cov.loc[list(dict.fromkeys(frame["variant"])), list(dict.fromkeys(frame["method"]))]
    lines = ["| radio maps | " + " | ".join(METHODS[m].label for m in cov.columns) + " |",
             "| --- |" + " --- |" * len(cov.columns)]
    for variant, row in cov.iterrows():
        lines.append(f"| {variant} | " + " | ".join(f"{v:.2f}" for v in row) + " |")
    ranks = cov.rank(axis=1, ascending=False)
    same = all((ranks.iloc[i] == ranks.iloc[0]).all() for i in range(len(ranks)))
    episodes = frame.groupby(["variant", "method"]).size().max()
    lines += ["", f"Mean coverage [%] per method ({episodes} episodes each, "
              f"{', '.join(sorted(frame['city'].unique()))}). The ranking of the "
              f"methods is {'the same' if same else 'not the same'} at every fidelity."]
    return lines


def _timings(artifacts: Path) -> list[str]:
    lines = ["| stage | wall time | notes |", "| --- | --- | --- |"]
    for model in sorted((artifacts / "models").glob("*")) if (artifacts / "models").is_dir() \
            else []:
        m = _manifest(model)
        if m:
            s = m["summary"]
            lines.append(f"| train {model.name} | {s['seconds'] / 60:.1f} min | {s['steps']} "
                         f"steps, {s['steps_per_second']:.1f} steps/s |")
    for study in sorted((artifacts / "eval").glob("*")) if (artifacts / "eval").is_dir() else []:
        m = _manifest(study)
        if m and "seconds" in m["summary"]:
            s = m["summary"]
            lines.append(f"| eval {study.name} | {s['seconds'] / 60:.1f} min | {s['episodes']} "
                         f"episodes, {len(s['cities'])} cities, {s.get('jobs', 1)} job(s) |")
    return lines


def _table(rows: list[list[str]]) -> list[str]:
    return ["| quantity | paper | ours (mean ± std) |", "| --- | --- | --- |",
            *(f"| {' | '.join(r)} |" for r in rows)]


def reproduction_report(artifacts: Path, figures_dir: Path, paper: dict[str, Any],
                        out_dir: Path, notes: str = "") -> str:
    """The report's Markdown. Links to figures are relative to ``out_dir``."""
    cross = _manifest(artifacts / "eval" / "cross-city")
    if cross is None:
        raise ArtifactError(f"no cross-city evaluation in {artifacts / 'eval'}: run "
                            f"'sparsepilot eval --all-cities' first.")
    rows, checks = _headline(artifacts, paper)
    for part in (_horizon, _budget, _robustness):
        more_rows, more_checks = part(artifacts, paper)
        rows += more_rows
        checks += more_checks
    rows += _probing(artifacts, paper)
    checks += _other_checks(artifacts)
    p = cross["params"]
    model = _manifest(artifacts / "models" / "sparsepilot")
    trained = (f"policies trained in Raleigh for {model['summary']['steps']:,} SAC steps"
               if model else "no trained SparsePilot model")
    per_run = int(_episodes(artifacts, "cross-city").groupby(["city", "method"]).size().max())
    mark = {True: "reproduces", False: "**does not reproduce**", None: "not run"}
    lines = [
        "# Reproduction report",
        "",
        f"Generated by `sparsepilot report` from the pipeline's artifacts "
        f"({datetime.now(UTC):%Y-%m-%d}, sparsepilot {cross['package_version']}); do not edit "
        f"by hand. Setting: {per_run} episodes per city and method "
        f"(seeds from {p['eval']['seed']}), cities {', '.join(cross['summary']['cities'])}; "
        f"{trained}; radio maps "
        f"`{p['radio']['fidelity']}` at {p['radio']['samples_per_tx']:,} samples per "
        f"transmitter.",
        "",
        "## The paper's headline numbers beside ours",
        "",
        "Our twin is not the authors' (their meshes, user layouts and BS sites are "
        "unpublished), so absolute numbers differ; SPEC section 7 asks for the shape.",
        "",
        *_table(rows),
        "",
        "## The shape",
        "",
        "| claim | result | ours |",
        "| --- | --- | --- |",
        *(f"| {c.claim} | {mark[c.holds]} | {c.evidence} |" for c in checks),
        "",
        "## Twin fidelity (SPEC section 8)",
        "",
        *_fidelity(artifacts),
        "",
        "## Figures",
        "",
    ]
    for stem, caption in _FIGURES:
        png = figures_dir / f"{stem}.png"
        if png.is_file():
            lines += [f"**{caption}**", "", f"![{caption}]({os.path.relpath(png, out_dir)})", ""]
    lines += ["## Run times on this machine", "", *_timings(artifacts), ""]
    if notes:
        lines += ["## What differs and why", "", notes.strip(), ""]
    return "\n".join(lines)
