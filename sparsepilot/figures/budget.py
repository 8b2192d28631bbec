"""Probing budget: coverage and mean RSS against the measurements they cost (the paper's
Sec. V-C, its Fig. 7), from no report at all to the largest budget."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..artifacts import ArtifactLayout, eval_command
from ..errors import ArtifactError
from .style import (
    add_note,
    axis_label,
    bounded_yerr,
    city_label,
    episodes_note,
    method_color,
    method_label,
    new_figure,
    read_episodes,
    savefig,
    single_method,
    spread_summary,
    styled,
    title_legend,
)

__all__ = ["make_budget", "draw_budget"]

_KEYS = ["cells_per_step", "users_per_cell"]
#: The panels, left to right.
_METRICS = ("coverage", "mean_rss_dbm")
#: The zero-probe point: the SparsePilot policy with its belief held at the prior (no report
#: at all), which the cross-city study evaluates in every city.
_NO_REPORTS = "sparsepilot-blind"
_NO_REPORTS_LABEL = "no reports (belief held at the prior)"
#: A budget episode and a no-report one pair up where they share the trained policy and the
#: episode (its users and start).
_PAIR = ["city", "train_seed", "seed"]


@styled
def draw_budget(artifacts: Path) -> Figure:
    """Coverage [%] (left) and mean RSS [dBm] (right) against measurements per episode
    [reports/episode], one point per budget K_c x K_u (labelled ``K_c×K_u`` below right of
    it, joined in order of cost), and the zero-probe point at 0 reports.

    The budget points are ``eval/budget/episodes.parquet``'s (study ``budget``, its one
    method): mean with std error bars on both axes (across episodes in one city, across the
    city means in several), cut at the metric's range. The zero-probe point is
    ``sparsepilot-blind``'s mean and std from ``eval/cross-city/episodes.parquet``, in the
    budget study's cities at its pairs of training seed and episode seed
    (:func:`_no_report_episodes`). A top axis gives percent of all user reports where the
    budget table's ``measurement_share`` is a fixed multiple of the count.

    Raises
    ------
    ArtifactError
        If either table is missing, or the cross-city one holds no ``sparsepilot-blind``
        episode at the budget study's seeds in one of its cities, naming the command that
        makes it.
    """
    frame, method = single_method(
        read_episodes(artifacts, "budget", [*_KEYS, *_METRICS, "measurements"])
    )
    blind = _no_report_episodes(artifacts, frame)
    fig, axes = new_figure(1, len(_METRICS), (9.4, 3.9))
    spread = ""
    for ax, metric in zip(axes.flat, _METRICS):
        spread = _budget_points(ax, frame, method, metric)
        table, _ = spread_summary(blind, ["method"], metric)
        ax.errorbar(
            [0.0],
            table["mean"],
            yerr=bounded_yerr(table["mean"], table["std"], metric),
            fmt="D",
            color=method_color(method),
            markerfacecolor=method_color(_NO_REPORTS),
            markersize=5.5,
            elinewidth=0.8,
            label=_NO_REPORTS_LABEL,
        )
        # Room right of the costliest point and below the cheapest for their labels.
        ax.margins(x=0.08, y=0.12)
        ax.set_xlabel(axis_label("measurements"))
        ax.set_ylabel(axis_label(metric))
        _share_axis(ax, frame)
    handles, _ = axes[0, 0].get_legend_handles_labels()
    cities = ", ".join(city_label(c) for c in dict.fromkeys(frame["city"]))
    title_legend(
        fig, handles, f"Probing budget: {method_label(method)} in {cities}", ncol=len(handles)
    )
    add_note(
        fig,
        f"Labels: K_c cells × K_u users probed per step. Error bars: {spread} on both axes "
        f"({episodes_note(frame, ['city', *_KEYS], 'budget')}). No reports: the same "
        f"{method_label(method)} policy with its belief held at the prior "
        f"({method_label(_NO_REPORTS)!r}), in the cross-city study's episodes of the same "
        f"training and episode seeds ({episodes_note(blind, ['city'], 'city')}).",
    )
    return fig


@styled
def make_budget(artifacts: Path, out_dir: Path) -> list[Path]:
    """Write :func:`draw_budget`'s figure.

    Returns
    -------
    list of Path
        ``<out_dir>/budget.pdf`` and ``.png``.
    """
    return savefig(draw_budget(artifacts), out_dir, "budget")


def _budget_points(ax: Axes, frame: pd.DataFrame, method: str, metric: str) -> str:
    """One panel's budget points: ``metric``'s mean against the mean measurements per
    episode [reports/episode], std error bars on both axes, joined in order of cost and
    labelled ``K_c×K_u``.

    Returns
    -------
    str
        What the std is across, for the note (:func:`~.style.spread_summary`).
    """
    values, spread = spread_summary(frame, _KEYS, metric)
    cost, _ = spread_summary(frame, _KEYS, "measurements")
    points = values.merge(cost, on=_KEYS, suffixes=("", "_x")).sort_values("mean_x")
    color = method_color(method)
    ax.plot(points["mean_x"], points["mean"], color=color, alpha=0.35, linewidth=1)
    ax.errorbar(
        points["mean_x"],
        points["mean"],
        xerr=bounded_yerr(points["mean_x"], points["std_x"], "measurements"),
        yerr=bounded_yerr(points["mean"], points["std"], metric),
        fmt="o",
        color=color,
        markersize=4.5,
        elinewidth=0.8,
        label=f"{method_label(method)}, K_c×K_u probed per step",
    )
    for row in points.itertuples():
        # Below right of its point, every label alike: coverage (and with it the RSS) rises
        # with the cost, so the curve and the next points lie above right, the previous ones
        # below left, and the point's own error bars run straight through it, clear of the
        # label.
        ax.annotate(
            f"{row.cells_per_step}×{row.users_per_cell}",
            (row.mean_x, row.mean),
            xytext=(5, -5),
            textcoords="offset points",
            ha="left",
            va="top",
            fontsize=7.5,
            bbox={"boxstyle": "square,pad=0.1", "facecolor": "white", "edgecolor": "none"},
        )
    return spread


def _no_report_episodes(artifacts: Path, budget: pd.DataFrame) -> pd.DataFrame:
    """The cross-city study's ``sparsepilot-blind`` episodes that pair with ``budget``'s: in its
    cities, at its pairs of training seed and episode seed (those both studies ran).

    Raises
    ------
    ArtifactError
        If ``eval/cross-city/episodes.parquet`` is missing, or holds no such episode in one
        of the budget study's cities, naming the command that makes it.
    """
    cross = read_episodes(artifacts, "cross-city", _METRICS)
    pairs = budget[_PAIR].drop_duplicates()
    blind = cross[cross["method"] == _NO_REPORTS].merge(pairs, on=_PAIR)
    missing = [c for c in dict.fromkeys(budget["city"]) if c not in set(blind["city"])]
    if missing:
        path = ArtifactLayout(artifacts).episodes("cross-city")
        raise ArtifactError(
            f"{str(path)!r} holds no {_NO_REPORTS} episode at the budget study's training and "
            f"episode seeds in {', '.join(city_label(c) for c in missing)}: run "
            f"'{eval_command('cross-city')}' (again, with the budget study's seeds)."
        )
    return blind


def _share_axis(ax: Axes, frame: pd.DataFrame) -> None:
    """A top axis in percent of every user's every-step report, the paper's ~3 % budget;
    drawn where the share is a fixed multiple of the count (one user count and horizon)."""
    if "measurement_share" not in frame.columns:
        return
    probed = frame[frame["measurements"] > 0]
    ratios = (probed["measurement_share"] / probed["measurements"]).to_numpy()
    if len(ratios) == 0 or not np.allclose(ratios, ratios[0], rtol=1e-6):
        return
    scale = 100 * ratios[0]
    top = ax.secondary_xaxis("top", functions=(lambda m: m * scale, lambda s: s / scale))
    top.set_xlabel("share of all user reports [%]")
