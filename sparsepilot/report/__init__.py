"""REPRODUCTION.md: a one-screen summary, the paper's claims judged on the pipeline's
episodes, its numbers beside ours at the same setting, then the details.

Everything is read from artifacts (``artifacts/eval/<study>/``, the models' manifests, the
figures); the paper's numbers come in as data (``pipeline/paper.yaml``). No prose with
numbers is pasted in: hand-written reasoning lives in ``docs/`` and
``pipeline/differences.md``, which the report links to.
"""

from __future__ import annotations

import json
import os
import subprocess
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from ..artifacts import (
    MANIFEST,
    ArtifactLayout,
    atomic_write_bytes,
    eval_command,
    train_command,
    verify_artifact,
)
from ..cities import city_label
from ..errors import ArtifactError
from ..evaluation.stats import VERDICTS
from .claims import NOT_RUN, Check, Row, _episodes, claims_and_rows
from .sections import (
    NUMBERS_HEADING,
    fidelity_section,
    models,
    own_table,
    previous_values,
    table_1,
    timings,
)
from .summary import summary_section

__all__ = [
    "Check",
    "Row",
    "previous_values",
    "reproduction_report",
    "verify_report_inputs",
    "write_report",
]

#: file stem, caption, the DVC stages whose artifacts it is drawn from
FIGURES = [
    ("rss_maps", "Dense RSS maps of one scene under different UAV deployments", "eval@cross-city"),
    ("motivation", "Motivation: static vs open-loop vs closed-loop", "eval@motivation"),
    ("training", "Training curves, UCB vs random probing (Raleigh)", "train"),
    ("cross_city", "Coverage and mean RSS per city, all methods", "eval@cross-city"),
    ("horizon", "Horizon study: coverage and measurements against T", "eval@horizon"),
    ("budget", "Probing-budget study (Raleigh)", "eval@budget"),
    (
        "robustness",
        "Robustness to RSS noise, report delay and localisation error",
        "eval@robustness",
    ),
    ("fairness", "Jain's fairness and load variance", "table@fairness"),
    (
        "fidelity",
        "Twin fidelity: coverage per method against the radio map's fidelity",
        "eval@fidelity",
    ),
    (
        "theory",
        "The paper's theory (Lemma 1, Lemma 2, Theorem 1) measured on rollouts",
        "theory",
    ),
    ("belief_value", "The value of the belief per configuration", "belief-value-summary"),
    ("twin_parity", "Twin parity: our maps against Sionna RT per UAV position", "twin-parity"),
    (
        "experiments",
        "The experiments: training-city gap, reward, controller, the belief's worth",
        "experiments-summary",
    ),
]

_LEGEND = (
    "Each ordering is a paired difference over the same episodes (and, for two learned "
    "methods, the same training seed), with its 95 % interval over training seeds and "
    "episodes, beside the paper's own difference where it reports one: *reproduces* where "
    "the interval lies on the paper's side of zero; *does not reproduce* where it lies on "
    "the other side; *underpowered* where it holds both zero and the paper's effect (the "
    "evidence then says how many training seeds would resolve it, from the seed and "
    "episode variance components); *within noise* where it holds zero but not the paper's "
    "effect, or the paper gives no effect. A claim of no effect is tested for equivalence "
    "within its stated margin (two one-sided tests at 5 % each). A claim of several "
    "comparisons takes its weakest one's verdict."
)


def _git(root: Path, *args: str) -> str:
    return subprocess.run(
        ["git", *args], cwd=root, capture_output=True, text=True, check=True
    ).stdout.strip()


def _commit(root: Path) -> str:
    """The git commit of ``root``'s checkout, marked where the tree has changes."""
    try:
        sha = _git(root, "rev-parse", "--short=12", "HEAD")
        dirty = _git(root, "status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.CalledProcessError):
        return "an unknown commit (no git checkout)"
    return f"commit `{sha}`" + (" with uncommitted changes" if dirty else "")


def _trained(artifacts: Path) -> str:
    found = models(artifacts, "sparsepilot")
    if not found:
        return "no trained SparsePilot model"
    first = found[0][1]
    city = city_label(str(first.get("inputs", {}).get("city", "raleigh")))
    seeds = ", ".join(str(seed) for seed, _ in found)
    return (
        f"policies trained in {city} for {first['summary']['steps']:,} SAC steps, "
        f"{len(found)} training seed{'s' * (len(found) != 1)} ({seeds})"
    )


def _numbers(rows: list[Row], previous: tuple[str, dict[str, str]] | None) -> list[str]:
    header = (
        "| quantity | setting | paper | ours (mean ± std across cities [95 % CI across seeds]) |"
    )
    body = [f"| {r.quantity} | {r.setting} | {r.paper} | {r.ours} |" for r in rows]
    if previous is None:
        return [header, "| --- | --- | --- | --- |", *body]
    label, values = previous
    return [
        f"{header} previously ({label}) |",
        "| --- | --- | --- | --- | --- |",
        *(f"{line} {values.get(r.quantity, '–')} |" for line, r in zip(body, rows)),
    ]


def reproduction_report(
    artifacts: Path,
    figures_dir: Path,
    paper: dict[str, Any],
    out_dir: Path,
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
    previous
        An earlier report's numbers (:func:`previous_values`), shown beside today's so
        that a reader sees what changed; ``None``: no such column.
    """
    cross = json.loads(
        ArtifactLayout(artifacts)
        .require_eval("cross-city", MANIFEST, needed_by="the report")
        .read_text()
    )
    params = cross["params"]
    checks, rows = claims_and_rows(artifacts, paper, params)
    episodes = _episodes(artifacts, "cross-city")
    per_run = (
        int(episodes.groupby(["city", "method", "train_seed"]).size().max())
        if episodes is not None
        else 0
    )
    setting = (
        f"Setting: {per_run} episodes per city, method and training seed (seeds from "
        f"{params['eval']['seed']}), cities {', '.join(cross['summary']['cities'])}; "
        f"{_trained(artifacts)}; radio maps `{params['radio']['fidelity']}` at "
        f"{params['radio']['samples_per_tx']:,} samples per transmitter."
    )
    mark = {v: v for v in (*VERDICTS, NOT_RUN)} | {VERDICTS[-1]: f"**{VERDICTS[-1]}**"}
    made = _commit(Path(__file__).resolve().parents[2])
    lines = [
        "# Reproduction report",
        "",
        f"Generated by `sparsepilot report` from the pipeline's artifacts "
        f"({datetime.now(UTC):%Y-%m-%d}, sparsepilot {cross['package_version']}, {made}); "
        "do not edit by hand.",
        "",
        *summary_section(artifacts, paper, params, checks, setting),
        "## The claims",
        "",
        _LEGEND,
        "",
        "| claim | result | ours |",
        "| --- | --- | --- |",
        *(f"| {c.claim} | {mark[c.verdict]} | {c.evidence} |" for c in checks),
        "",
        NUMBERS_HEADING,
        "",
        "Each paper number beside ours where both are measured at the same setting and "
        'scope; a quantity the paper does not report shows "–".'
        + (
            ""
            if previous is None
            else f" The last column is the earlier report's (`--previous`, generated on "
            f"{previous[0]}), so that what changed shows."
        ),
        "",
        *_numbers(rows, previous),
        "",
        "## Table I: the wireless and ray-tracing configuration",
        "",
        *table_1(paper, params),
        "",
        "## Twin fidelity",
        "",
        *fidelity_section(artifacts),
        "",
        "## Twin parity with Sionna RT",
        "",
        "Our UAV maps against Sionna RT on the original scene XML, per city (DVC stage "
        "`twin-parity`, docs/twin-parity.md).",
        "",
        *own_table(artifacts, "twin-parity", "twin-parity study", eval_command("twin-parity")),
        "",
        "## The paper's theory, measured",
        "",
        *own_table(artifacts, "theory", "theory study", eval_command("theory")),
        "",
        "## What a belief can be worth",
        "",
        "The value of perfect information: the best blind deployments and the per-episode "
        "oracles, in every evaluated city (DVC stage `perfect-information`).",
        "",
        *own_table(
            artifacts,
            "perfect-information",
            "perfect-information stage",
            eval_command("perfect-information"),
        ),
        "",
        "The value of the belief: SparsePilot against its twin trained and evaluated without "
        "reports, per configuration (DVC stages `belief-value`, `belief-value-summary`).",
        "",
        *own_table(
            artifacts,
            "belief-value-summary",
            "belief-value study",
            eval_command("belief-value-summary"),
        ),
        "",
        "## The experiments",
        "",
        "Each experiment changes one choice and trains again (docs/experiments.md; DVC "
        "stages `experiment@<name>`, `experiments-summary`).",
        "",
        *own_table(
            artifacts,
            "experiments-summary",
            "experiments summary",
            eval_command("experiments-summary"),
        ),
        "",
        "## Figures",
        "",
    ]
    for stem, caption, stage in FIGURES:
        png = figures_dir / f"{stem}.png"
        if png.is_file():
            lines += [
                f"**{caption}** (DVC stage `figures`, from `{stage}`; {made})",
                "",
                f"![{caption}]({os.path.relpath(png, out_dir)})",
                "",
            ]
    lines += [
        "## Run times on this machine",
        "",
        "Each artifact's own time, from its manifest: that of the run that wrote it. An "
        "evaluation run again on filled UAV-map caches takes a fraction of its first "
        "run; the full run's time per stage, from its logs, is in docs/performance.md.",
        "",
        *timings(artifacts),
        "",
    ]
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
    previous: str | None = None,
) -> None:
    """Write the report to ``out`` (whole or not at all): its inputs checked
    (:func:`verify_report_inputs`), then :func:`reproduction_report`, beside the numbers of
    ``previous`` (an earlier report's Markdown) where given."""
    verify_report_inputs(artifacts)
    earlier = previous_values(previous) if previous is not None else None
    markdown = reproduction_report(artifacts, figures_dir, paper, out.resolve().parent, earlier)
    atomic_write_bytes(out, markdown.encode("utf-8"))
