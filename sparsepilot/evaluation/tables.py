"""Summary tables as CSV, Markdown and LaTeX: "mean +- std" cells, rows and columns named."""

from __future__ import annotations

import pandas as pd

from .metrics import METRICS

__all__ = ["mean_std_frame", "markdown", "latex"]


def _cell(mean: float, std: float, low: float, high: float, fmt: str) -> str:
    """``mean ± std [low, high]``: the std across episodes (or cities), the interval across
    training seeds; each part only where it exists."""
    if pd.isna(mean):
        return "-"
    text = fmt.format(mean) if pd.isna(std) else f"{fmt.format(mean)} ± {fmt.format(std)}"
    return text if pd.isna(low) else f"{text} [{fmt.format(low)}, {fmt.format(high)}]"


def mean_std_frame(
    summary: pd.DataFrame, index: list[str], metrics, labels: dict[str, str] | None = None
) -> pd.DataFrame:
    """A display frame: ``index`` columns kept, each metric as one "mean ± std [CI]" column.

    ``summary`` has ``<metric>_mean``, ``<metric>_std`` and, where training seeds give one,
    ``<metric>_ci_low`` / ``_ci_high`` columns
    (:func:`~sparsepilot.evaluation.metrics.summary_table`). Coverage metrics are in
    percent already.
    """
    out = summary[index].copy()
    nan = pd.Series(float("nan"), index=summary.index)
    for metric in metrics:
        label, unit, fmt = METRICS[metric]
        name = f"{label} [{unit}]" if unit else label
        out[name] = [
            _cell(*values, fmt)
            for values in zip(
                summary[f"{metric}_mean"],
                summary[f"{metric}_std"],
                summary.get(f"{metric}_ci_low", nan),
                summary.get(f"{metric}_ci_high", nan),
            )
        ]
    if labels:
        out = out.rename(columns=labels)
    return out


def markdown(frame: pd.DataFrame, caption: str) -> str:
    """``frame`` as a Markdown table under a bold ``caption``."""
    header = "| " + " | ".join(map(str, frame.columns)) + " |"
    rule = "| " + " | ".join("---" for _ in frame.columns) + " |"
    rows = ["| " + " | ".join(map(str, row)) + " |" for row in frame.itertuples(index=False)]
    return "\n".join([f"**{caption}**", "", header, rule, *rows, ""])


def _tex(text: str) -> str:
    for a, b in (
        ("\\", r"\textbackslash{}"),
        ("&", r"\&"),
        ("%", r"\%"),
        ("_", r"\_"),
        ("#", r"\#"),
        ("±", r"$\pm$"),
    ):
        text = text.replace(a, b)
    return text


def latex(frame: pd.DataFrame, caption: str, label: str) -> str:
    """``frame`` as a LaTeX ``table`` (booktabs rules, left-aligned columns) with
    ``caption`` and ``label``; cells and headers are escaped."""
    spec = "l" * len(frame.columns)
    lines = [
        r"\begin{table}[t]",
        r"\centering",
        rf"\caption{{{_tex(caption)}}}",
        rf"\label{{{label}}}",
        rf"\begin{{tabular}}{{{spec}}}",
        r"\toprule",
        " & ".join(_tex(str(c)) for c in frame.columns) + r" \\",
        r"\midrule",
    ]
    lines += [
        " & ".join(_tex(str(v)) for v in row) + r" \\" for row in frame.itertuples(index=False)
    ]
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}", ""]
    return "\n".join(lines)
