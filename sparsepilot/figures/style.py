"""What every figure shares: method colours and order, labels with units, the eval tables'
summaries (the cross-city average is :func:`~sparsepilot.evaluation.metrics.city_average`'s),
grouped bars and error-bar lines, the caption note, and an atomic save.

Figures are drawn on :class:`matplotlib.figure.Figure` objects directly (no pyplot), so that
building them never touches a global backend or leaks open figures.
"""

from __future__ import annotations

import functools
import textwrap
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any, ParamSpec, TypeVar

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.typing import RcKeyType

from ..artifacts import ArtifactLayout, atomic_file, eval_command, read_table
from ..cities import city_label, display_names
from ..errors import ArtifactError
from ..evaluation.metrics import METRICS, NO_SEED, city_average, city_spread
from ..methods import MAIN_METHODS, METHODS, MOTIVATION_METHODS

__all__ = [
    "METHOD_ORDER",
    "METHOD_COLORS",
    "RSS_FLOOR_DBM",
    "DPI",
    "RC",
    "method_label",
    "method_color",
    "city_label",
    "city_color",
    "axis_label",
    "read_episodes",
    "episodes_note",
    "mean_std",
    "cross_city_mean_std",
    "spread_summary",
    "single_method",
    "ordered",
    "styled",
    "new_figure",
    "METRIC_RANGES",
    "bounded_yerr",
    "grouped_bars",
    "error_lines",
    "title_legend",
    "method_legend",
    "add_note",
    "city_bar_panels",
    "savefig",
]

#: Every figure lists methods in this order: baselines first, SparsePilot last.
METHOD_ORDER = tuple(dict.fromkeys(MAIN_METHODS + MOTIVATION_METHODS + tuple(METHODS)))
#: Colour-blind safe colours (Okabe-Ito's, then Tol's), one per method, the same in every
#: figure.
METHOD_COLORS = {
    "static": "#777777",
    "random": "#CC79A7",
    "greedy": "#E69F00",
    "raw-sac": "#D55E00",
    "sparsepilot-random": "#009E73",
    "sparsepilot-epsilon": "#56B4E9",
    "sparsepilot": "#0072B2",
    "sparsepilot-blind": "#F0E442",
    "sparsepilot-noinfo": "#332288",
    "sparsepilot-tuned": "#DDCC77",
    "open-loop": "#A6761D",
    "closed-loop": "#6A3D9A",
    "fixed": "#333333",
    "ring": "#661100",
    "belief-planner": "#882255",
    "belief-planner-blind": "#D7A1C3",
    "oracle-reach": "#117733",
}
_CITY_PALETTE = ("#d62728", "#2ca02c", "#9467bd", "#8c564b", "#1f77b4", "#ff7f0e", "#17becf")
#: Bars of RSS start at the maps' clip floor [dBm], so their length is the RSS above it.
RSS_FLOOR_DBM = -140.0
DPI = 150
RC: dict[RcKeyType, Any] = {
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "axes.axisbelow": True,
    "grid.alpha": 0.3,
    "errorbar.capsize": 2.5,
    "pdf.fonttype": 42,
}
#: Units for the metrics METRICS leaves without one: every axis names its unit.
_UNITS = {"reward": "-", "fairness": "0-1", "measurements": "reports/episode"}
# The eval stage's columns may carry their unit ("coverage [%]"); figures use the bare key.
_UNIT_SUFFIX = r"\s*\[[^\]]*\]$"


def method_label(method: str) -> str:
    """The name a method is printed with (:data:`~sparsepilot.evaluation.methods.METHODS`)."""
    return METHODS[method].label if method in METHODS else method


def method_color(method: str) -> str:
    return METHOD_COLORS.get(method, "#333333")


def city_color(city: str) -> str:
    """A colour per city, fixed by its place in the registry."""
    names = list(display_names())
    index = names.index(city) if city in names else len(names) + sum(map(ord, city))
    return _CITY_PALETTE[index % len(_CITY_PALETTE)]


def axis_label(metric: str) -> str:
    """``"coverage [%]"``: the metric's label with its unit."""
    label, unit, _ = METRICS[metric]
    return f"{label} [{unit or _UNITS.get(metric, '-')}]"


def read_episodes(artifacts: Path, study: str, columns: Iterable[str] = ()) -> pd.DataFrame:
    """A study's ``episodes.parquet``, with unit suffixes dropped from the column names
    (and a table written before models had seeds read as one seed each, as the report
    reads it).

    Raises
    ------
    ArtifactError
        If the file is missing or lacks one of ``columns``, naming the command that makes it.
    """
    path = ArtifactLayout(artifacts).require_eval(study)
    make = f"run '{eval_command(study)}' first"
    frame = read_table(path, f"run '{eval_command(study)}' again")
    frame.columns = frame.columns.str.replace(_UNIT_SUFFIX, "", regex=True)
    if "train_seed" not in frame:
        frame["train_seed"] = NO_SEED
    missing = [c for c in ("city", "method", "seed", *columns) if c not in frame.columns]
    if missing:
        raise ArtifactError(
            f"{str(path)!r} lacks the column(s) {', '.join(missing)}: "
            f"{make} (again, with this version)."
        )
    if frame.empty:
        raise ArtifactError(f"{str(path)!r} holds no episode: {make}.")
    return frame


def episodes_note(frame: pd.DataFrame, keys: Sequence[str], per: str | None = None) -> str:
    """``"20 episodes per city and method"`` (a range where the groups differ); ``per``
    names the group instead of the keys."""
    sizes = frame.groupby(list(keys), sort=False).size()
    count = f"{sizes.min()}" if sizes.min() == sizes.max() else f"{sizes.min()}-{sizes.max()}"
    names = [k.replace("_", " ") for k in keys]
    per = per or (names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1])
    return f"{count} episode{'s' if sizes.max() > 1 else ''} per {per}"


def mean_std(frame: pd.DataFrame, keys: Sequence[str], metric: str) -> pd.DataFrame:
    """``keys``, ``mean``, ``std`` (across episodes, 0 for a single one) and ``n``."""
    grouped = frame.groupby(list(keys), sort=False)[metric]
    out = pd.DataFrame({"mean": grouped.mean(), "std": grouped.std(ddof=1), "n": grouped.size()})
    return out.fillna({"std": 0.0}).reset_index()


def cross_city_mean_std(frame: pd.DataFrame, keys: Sequence[str], metric: str) -> pd.DataFrame:
    """:func:`mean_std` of the cross-city average: per ``keys`` group, ``mean`` (the
    eval tables' cross-city average, :func:`~sparsepilot.evaluation.metrics.city_average`,
    over training seeds), ``std`` across the city means (0 for one city,
    :func:`~sparsepilot.evaluation.metrics.city_spread`) and ``n`` (cities)."""
    keys = list(keys)
    mean = city_average(frame, keys, [metric]).groupby(keys, sort=False)[metric].mean()
    spread = city_spread(frame, keys, [metric]).set_index(keys)
    out = pd.DataFrame({"mean": mean, "std": spread[metric], "n": spread["cities"]})
    return out.fillna({"std": 0.0}).reset_index()


def spread_summary(
    frame: pd.DataFrame, keys: Sequence[str], metric: str
) -> tuple[pd.DataFrame, str]:
    """:func:`mean_std` for one city, :func:`cross_city_mean_std` for several; and what the
    std is across, for the figure's note."""
    cities = frame["city"].nunique()
    if cities > 1:
        return cross_city_mean_std(frame, keys, metric), f"std across the {cities} city means"
    return mean_std(frame, keys, metric), "std across episodes"


def single_method(frame: pd.DataFrame) -> tuple[pd.DataFrame, str]:
    """The rows of the study's one method: SparsePilot where it ran (the sweeps are of it),
    else the last in :data:`METHOD_ORDER`."""
    methods = ordered(frame["method"])
    method = "sparsepilot" if "sparsepilot" in methods else methods[-1]
    return frame[frame["method"] == method], method


def ordered(methods: Iterable[str]) -> list[str]:
    """The distinct ``methods`` in :data:`METHOD_ORDER` (unknown ones last)."""
    present = list(dict.fromkeys(methods))
    rank = {m: i for i, m in enumerate(METHOD_ORDER)}
    return sorted(present, key=lambda m: rank.get(m, len(rank)))


_P = ParamSpec("_P")
_R = TypeVar("_R")


def styled(make: Callable[_P, _R]) -> Callable[_P, _R]:
    """Run a figure function under :data:`RC`: matplotlib reads most settings when an
    artist is made or saved, so the whole function (drawing, and saving where it saves)
    runs inside it."""

    @functools.wraps(make)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        with matplotlib.rc_context(RC):
            return make(*args, **kwargs)

    return wrapper


def new_figure(
    nrows: int = 1, ncols: int = 1, size: tuple[float, float] = (6.4, 3.6), **kwargs
) -> tuple[Figure, np.ndarray]:
    """A figure (in the caller's style context, see :func:`styled`) and its axes, always as
    a 2-d array."""
    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.subplots(nrows, ncols, squeeze=False, **kwargs)


#: The range a metric cannot leave; its error bars are cut there.
METRIC_RANGES = {
    "coverage": (0.0, 100.0),
    "fairness": (0.0, 1.0),
    "load_variance": (0.0, np.inf),
    "measurements": (0.0, np.inf),
    "distinct_cells": (0.0, np.inf),
}


def bounded_yerr(mean, std, metric: str) -> np.ndarray:  # [2, n]
    """Asymmetric error bars of ±``std`` about ``mean``, cut at ``metric``'s range
    (:data:`METRIC_RANGES`; none for a metric without one), so that a coverage bar stays in
    [0, 100] and a variance's above 0."""
    mean = np.asarray(mean, float)
    std = np.asarray(std, float)
    lo, hi = METRIC_RANGES.get(metric, (-np.inf, np.inf))
    below = np.minimum(std, np.maximum(mean - lo, 0.0))
    above = np.minimum(std, np.maximum(hi - mean, 0.0))
    return np.vstack([below, above])


def grouped_bars(
    ax: Axes,
    table: pd.DataFrame,
    group: str,
    groups: Sequence,
    methods: Sequence[str],
    metric: str,
    group_labels: Sequence[str] | None = None,
    separate_last: bool = False,
) -> bool:
    """Bars of ``table`` (columns ``group``, ``method``, ``mean``, ``std``): one cluster per
    group, one bar per method, std error bars cut at the metric's range
    (:func:`bounded_yerr`).

    Parameters
    ----------
    separate_last
        Set the last group (a cross-city average) apart with a rule and a tint.

    Returns
    -------
    bool
        Whether an error bar was cut (its ± std would have left the metric's range).
    """
    width = 0.8 / max(len(methods), 1)
    index = table.set_index([group, "method"])
    base = RSS_FLOOR_DBM if metric.endswith("_dbm") else 0.0
    cut = False
    for k, method in enumerate(methods):
        rows = index.reindex([(g, method) for g in groups])
        x = np.arange(len(groups)) + (k - (len(methods) - 1) / 2) * width
        yerr = bounded_yerr(rows["mean"], rows["std"], metric)
        cut |= bool(np.any(yerr < rows["std"].to_numpy(float)))
        ax.bar(
            x,
            rows["mean"] - base,
            width * 0.92,
            bottom=base,
            yerr=yerr,
            color=method_color(method),
            label=method_label(method),
            error_kw={"elinewidth": 0.8, "capsize": 2, "ecolor": "#222222"},
        )
    ax.set_xticks(np.arange(len(groups)), group_labels or [str(g) for g in groups])
    ax.set_xlim(-0.5, len(groups) - 0.5)
    ax.set_ylabel(axis_label(metric))
    ax.grid(False, axis="x")
    if base:
        ax.set_ylim(bottom=base)
    if separate_last and len(groups) > 1:
        ax.axvline(len(groups) - 1.5, color="#555555", linewidth=0.8, linestyle=":")
        ax.axvspan(len(groups) - 1.5, len(groups) - 0.5, color="#f0f0f0", zorder=0)
    return cut


def error_lines(
    ax: Axes,
    series: Sequence[tuple[str, pd.DataFrame, dict]],
    x: str,
    metric: str,
    dodge: float = 0.0,
) -> None:
    """One line with std error bars (cut at the metric's range, :func:`bounded_yerr`) per
    ``(label, table, style)``; ``table`` has columns ``x``, ``mean`` and ``std``. ``dodge``
    shifts the series apart along x (in x units) so that their error bars stay readable."""
    for k, (label, table, style) in enumerate(series):
        table = table.sort_values(x)
        shift = (k - (len(series) - 1) / 2) * dodge
        ax.errorbar(
            table[x].to_numpy(float) + shift,
            table["mean"],
            yerr=bounded_yerr(table["mean"], table["std"], metric),
            label=label,
            **{"marker": "o", "markersize": 4, "linewidth": 1.4, **style},
        )
    ax.set_ylabel(axis_label(metric))


def title_legend(fig: Figure, handles: Sequence, title: str, ncol: int) -> None:
    """The figure's title with a legend under it, above every panel, so it never covers
    data. (A suptitle and an outside legend would overlap in constrained layout: both
    claim the top edge; as the legend's title they stack.)"""
    fig.legend(
        handles=handles,
        loc="outside upper center",
        ncol=ncol,
        frameon=False,
        title=title,
        title_fontproperties={"size": RC["axes.titlesize"] + 1},
    )


def method_legend(
    fig: Figure,
    methods: Sequence[str],
    title: str,
    ncol: int | None = None,
    lines: bool = False,
    labels: Sequence[str] | None = None,
) -> None:
    """:func:`title_legend` of the method colours, as patches (bars) or ``lines``."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    labels = labels or [method_label(m) for m in methods]
    handles = [
        Line2D(
            [], [], color=method_color(m), marker="o" if lines else None, markersize=4, label=label
        )
        if lines
        else Patch(color=method_color(m), label=label)
        for m, label in zip(methods, labels)
    ]
    title_legend(fig, handles, title, ncol or min(len(methods), 4))


def add_note(fig: Figure, text: str) -> None:
    """A caption-like note under the panels: what the error bars are, how many episodes.
    As the figure's x label it gets its own room in the layout."""
    width = int(fig.get_figwidth() * 17)  # characters per line at 7.5 pt
    fig.supxlabel(textwrap.fill(text, width), fontsize=7.5, color="#444444")


def savefig(fig: Figure, out_dir: Path, name: str) -> list[Path]:
    """Write ``<out_dir>/<name>.pdf`` and ``.png`` (dpi :data:`DPI`), each atomically
    (:func:`~sparsepilot.artifacts.atomic_file`); without timestamps, so that an unchanged
    figure gives unchanged files."""
    paths = []
    for fmt, meta in (("pdf", {"CreationDate": None}), ("png", {"Software": None})):
        path = Path(out_dir) / f"{name}.{fmt}"
        with atomic_file(path) as fh:
            fig.savefig(
                fh, format=fmt, dpi=DPI, metadata=meta, bbox_inches="tight", pad_inches=0.08
            )
        paths.append(path)
    return paths


def city_bar_panels(
    frame: pd.DataFrame,
    metrics: Sequence[str],
    title: str,
    average: bool = False,
    stacked: bool = True,
) -> Figure:
    """Grouped bars per city (and the cross-city average), one panel per metric, with the
    method legend above and the error-bar note below.

    Parameters
    ----------
    frame
        Episodes (:func:`read_episodes`).
    average
        Add the "average" group: the mean over cities of the city means, std across them.
    stacked
        Panels one above the other (wide clusters) rather than side by side.
    """
    methods = ordered(frame["method"])
    cities = list(dict.fromkeys(frame["city"]))
    average = average and len(cities) > 1
    groups = cities + (["average"] if average else [])
    labels = [city_label(c) for c in cities] + (["average"] if average else [])
    width = max(6.4, 0.16 * len(groups) * len(methods) + 1.5)
    fig, axes = (
        new_figure(len(metrics), 1, (width, 2.5 * len(metrics) + 0.8))
        if stacked
        else new_figure(1, len(metrics), (max(width, 3.4 * len(metrics)), 3.3))
    )
    cut = False
    for ax, metric in zip(axes.flat, metrics):
        table = mean_std(frame, ["city", "method"], metric)
        if average:
            table = pd.concat(
                [table, cross_city_mean_std(frame, ["method"], metric).assign(city="average")]
            )
        cut |= grouped_bars(
            ax, table, "city", groups, methods, metric, labels, separate_last=average
        )
    method_legend(fig, methods, title, ncol=min(len(methods), 4 if stacked else len(methods)))
    note = f"Error bars: std across episodes ({episodes_note(frame, ['city', 'method'])})"
    if average:
        note += f"; average: mean and std across the {len(cities)} city means"
    if cut:
        note += "; a bar that would leave its metric's range ends at the bound"
    add_note(fig, note + ".")
    return fig
