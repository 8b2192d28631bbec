"""The report's detail sections: the twin's fidelity, the studies' own tables, Table I, the
run times and an earlier report's values, each read from the artifacts."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from ..artifacts import MANIFEST, ArtifactLayout
from ..evaluation.metrics import paired_differences
from ..evaluation.stats import crossed_interval
from .claims import _EPISODE, _episodes, _label, _signed

__all__ = [
    "NUMBERS_HEADING",
    "fidelity_section",
    "models",
    "own_table",
    "previous_values",
    "table_1",
    "timings",
]


#: The heading of the report's table of the paper's numbers beside ours.
NUMBERS_HEADING = "## The paper's numbers beside ours, at the same setting"


def _manifest(path: Path) -> dict[str, Any] | None:
    path = path / MANIFEST
    return json.loads(path.read_text()) if path.is_file() else None


def models(artifacts: Path, method: str) -> list[tuple[int, dict[str, Any]]]:
    """``(training seed, manifest)`` of each trained model of ``method``, by seed."""
    layout = ArtifactLayout(artifacts)
    found = [(seed, _manifest(layout.model(method, seed))) for seed in layout.model_seeds(method)]
    return [(seed, manifest) for seed, manifest in found if manifest]


def _param(params: dict[str, Any], dotted: str) -> Any:
    section, name = dotted.split(".", 1)
    return params.get(section, {}).get(name, "not set")


def table_1(paper: dict[str, Any], params: dict[str, Any]) -> list[str]:
    """The paper's Table I beside the parameters that set ours (their values as the
    cross-city study ran with them)."""
    lines = ["| parameter | the paper | ours |", "| --- | --- | --- |"]
    for name, value, keys in paper.get("table_1", []):
        ours = "; ".join(f"`{k}` = {_param(params, k)}" for k in keys) or "the same (fixed)"
        lines.append(f"| {name} | {value} | {ours} |")
    return lines


def fidelity_section(artifacts: Path) -> list[str]:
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
                _signed(
                    crossed_interval(
                        paired_differences(rows, a, b, "coverage", _EPISODE).to_numpy()
                    ),
                    2,
                )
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


def timings(artifacts: Path) -> list[str]:
    layout = ArtifactLayout(artifacts)
    lines = ["| stage | wall time | notes |", "| --- | --- | --- |"]
    for method in layout.trained_methods():
        for seed, m in models(artifacts, method):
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


def own_table(artifacts: Path, folder: str, what: str, command: str) -> list[str]:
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
    values: dict[str, str] = {}
    for title in (NUMBERS_HEADING, "## The paper's headline numbers beside ours"):
        if title in markdown:
            section = markdown.split(title, 1)[1].split("\n## ", 1)[0]
            break
    else:
        return label, values
    ours = None
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells[0] == "quantity":
            # The column headed "ours ...": the third in reports without a setting column.
            ours = next(i for i, c in enumerate(cells) if c.startswith("ours"))
        elif ours is not None and len(cells) > ours and cells[0] != "---":
            values[cells[0]] = cells[ours]
    return label, values
