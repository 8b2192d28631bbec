"""The report's first screen: scope, the verdicts, the largest differences to the paper at
the same setting and what the experiments attribute them to, and the compute used.

Every number is read from the artifacts or ``pipeline/paper.yaml``; where an input has not
run, its line says so and names the stage that makes it.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..artifacts import MANIFEST, ArtifactLayout
from ..cities import city_label
from ..evaluation.gaps import PAPER_ROW, home_and_away, paper_gap
from ..evaluation.stats import VERDICTS, Interval, crossed_interval
from .claims import NOT_RUN, Check, _episodes

__all__ = ["summary_section"]


def _interval(i: Interval, unit: str = "%") -> str:
    return f"{i.mean:.2f} [{i.low:.2f}, {i.high:.2f}] {unit}".rstrip()


def _home(cross: pd.DataFrame, method: str, city: str) -> Interval | None:
    home, _ = home_and_away(cross[cross["method"] == method], city)
    return None if home.empty else crossed_interval(home.dropna(axis=1).to_numpy())


def _csv(artifacts: Path, study: str, name: str) -> pd.DataFrame | None:
    path = ArtifactLayout(artifacts).eval(study) / name
    return pd.read_csv(path) if path.is_file() else None


def _controller(artifacts: Path) -> str:
    table = _csv(artifacts, "experiments-summary", "controller.csv")
    if table is None:
        return (
            "SparsePilot against the best fixed deployment flown within the movement limits: "
            "not run (DVC stages `experiment@default`, `experiments-summary`)."
        )
    rows = table[
        (table["experiment"] == "default")
        & (table["a"] == "sparsepilot")
        & (table["b"] == "fixed")
        & (table["city"] == "all")
    ]
    if rows.empty:
        return "SparsePilot against the best fixed deployment: not in the default experiment."
    r = rows.iloc[0]
    best = table[(table["b"] == "fixed") & (table["city"] == "all")].sort_values("mean").iloc[-1]
    return (
        f"SparsePilot minus the best fixed deployment flown within the movement limits (a "
        f"blind baseline the paper lacks), over all cities: {r['mean']:+.2f} "
        f"[{r['low']:+.2f}, {r['high']:+.2f}] pp, at or above it in "
        f"{int(r['cities_at_or_above'])} of {int(r['cities'])} cities; the strongest "
        f"learned variant, `{best['a']}` of the experiment `{best['experiment']}`: "
        f"{best['mean']:+.2f} [{best['low']:+.2f}, {best['high']:+.2f}] pp, "
        f"{int(best['cities_at_or_above'])} of {int(best['cities'])}."
    )


def _closest(artifacts: Path, paper_home: float) -> str:
    values = _csv(artifacts, "experiments-summary", "values.csv")
    if values is None:
        return "The experiments have not run (DVC stage `experiments-summary`)."
    ours = values[values["experiment"] != PAPER_ROW].dropna(subset=["home_mean"])
    if ours.empty:
        return "The experiments hold no trained method."
    best = ours.loc[(ours["home_mean"] - paper_home).abs().idxmin()]
    text = (
        f"The experiment closest to the paper's {paper_home:.2f} % in the training city: "
        f"`{best['experiment']}` ({best['method']}), {best['home_mean']:.2f} "
        f"[{best['home_low']:.2f}, {best['home_high']:.2f}] %, training-city gap "
        f"{best['gap_mean']:+.2f} [{best['gap_low']:+.2f}, {best['gap_high']:+.2f}] pp"
    )
    return text + " (every experiment: docs/experiments.md and the section below)."


def _belief_share(artifacts: Path) -> str:
    table = _csv(artifacts, "experiments-summary", "belief_share.csv")
    if table is None or table.empty:
        return "The belief planner has not run (DVC stage `experiment@planner`)."
    rows = table[(table["blind"] == "belief-planner-blind") & (table["city"] == "all")]
    if rows.empty:
        return "The belief planner has no row over all cities."
    r = rows.iloc[0]
    return (
        f"With a planner as the controller, the reports are worth {r['value']:+.2f} "
        f"[{r['value_low']:+.2f}, {r['value_high']:+.2f}] pp over its prior-only twin, "
        f"perfect information {r['perfect']:+.2f} [{r['perfect_low']:+.2f}, "
        f"{r['perfect_high']:+.2f}] pp: a share of {r['share']:.2f} [{r['share_low']:.2f}, "
        f"{r['share_high']:.2f}] over all cities."
    )


def _fidelity(artifacts: Path, city: str) -> str:
    frame = _episodes(artifacts, "fidelity")
    if frame is None:
        return "The twin-fidelity study has not run (DVC stage `eval@fidelity`)."
    part = frame[(frame["method"] == "sparsepilot") & (frame["city"] == city)]
    if part.empty:
        return "The twin-fidelity study holds no SparsePilot episode in the training city."
    by = part.groupby("variant", sort=False)["coverage"].mean()
    points = ", ".join(f"{v} {c:.2f} %" for v, c in by.items())
    return (
        f"SparsePilot in {city_label(city)} by the radio maps it is trained and evaluated on "
        f"(`eval@fidelity`): {points}."
    )


def _seconds(manifests: list[Path]) -> tuple[int, float]:
    total, n = 0.0, 0
    for path in manifests:
        summary = json.loads(path.read_text()).get("summary", {})
        if "seconds" in summary:
            total += float(summary["seconds"])
            n += 1
    return n, total


def _compute(artifacts: Path) -> str:
    models = sorted((artifacts / "models").glob(f"*/seed-*/{MANIFEST}"))
    evals = sorted((artifacts / "eval").glob(f"**/{MANIFEST}"))
    extra = sorted((artifacts / "experiments").glob(f"*/models/*/seed-*/{MANIFEST}"))
    extra = [p for p in extra if not p.parent.is_symlink()]
    parts = []
    for what, paths in (
        ("trainings of the main run", models),
        ("evaluations", evals),
        ("trainings of the experiments and belief-value configurations", extra),
    ):
        n, seconds = _seconds(paths)
        if n:
            parts.append(f"{what}: {n}, {seconds / 3600:.1f} h")
    if not parts:
        return "**Compute.** No timed artifact."
    return (
        "**Compute** (each artifact's own wall time from its manifest, summed; "
        f"docs/performance.md: per stage and per machine): {'; '.join(parts)}."
    )


def summary_section(
    artifacts: Path,
    paper: dict[str, Any],
    params: dict[str, Any],
    checks: list[Check],
    setting: str,
) -> list[str]:
    """The summary's lines (Markdown), ``setting`` the report's one-sentence setting."""
    cross = _episodes(artifacts, "cross-city")
    city = str(params.get("sac", {}).get("train_city", "raleigh"))
    counts = Counter(c.verdict for c in checks)
    tally = "; ".join(f"*{v}* {counts[v]}" for v in (*VERDICTS, NOT_RUN) if counts[v])
    lines = [
        "## Summary",
        "",
        "**Scope.** The paper's sensing-estimation-control loop (a UCB bandit picks the "
        "cells to probe, their users' reports form a three-channel coverage belief, and a "
        "SAC policy moves five UAVs on it), in our twin of its seven cities. " + setting + " "
        "The cities' buildings are the shared Sionna scenes; the authors' user layouts, "
        "initial deployment and BS sites are unpublished, so ours are our own "
        "(`pipeline/differences.md`), and the twin's absolute numbers are not the paper's.",
        "",
        f"**Verdicts** on {len(checks)} claims: {tally}. *Underpowered*: the interval holds "
        "both zero and the paper's effect.",
        "",
        "| claim | verdict | the deciding numbers |",
        "| --- | --- | --- |",
        *(f"| {c.claim} | {c.verdict} | {c.key or c.evidence} |" for c in checks),
        "",
        "**The largest differences, at the paper's own setting:**",
        "",
    ]
    home = _home(cross, "sparsepilot", city) if cross is not None else None
    paper_home = paper_gap(paper)["home"]
    if home is not None and np.isfinite(home.mean):
        short = home.mean - paper_home
        lines.append(
            f"- SparsePilot in {city_label(city)} (the training city), the paper's default "
            f"setting (cross-city study): {_interval(home)}; the paper {paper_home:.2f} %, "
            f"{short:+.2f} [{home.low - paper_home:+.2f}, {home.high - paper_home:+.2f}] pp."
        )
    else:
        lines.append(f"- SparsePilot in {city_label(city)}: not run (DVC stage `eval@cross-city`).")
    lines += [
        f"- {_controller(artifacts)}",
        f"- {_closest(artifacts, paper_home)}",
        f"- {_belief_share(artifacts)}",
        f"- {_fidelity(artifacts, city)}",
        "",
        "What the experiments attribute each gap to, and what we chose where the paper is "
        "silent: `docs/experiments.md`, `pipeline/differences.md`.",
        "",
        _compute(artifacts),
        "",
    ]
    return lines
