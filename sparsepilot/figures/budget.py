"""Probing budget: coverage against the measurements it costs (the paper's Sec. V-C)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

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
)

__all__ = ["make_budget", "draw_budget"]

_KEYS = ["cells_per_step", "users_per_cell"]


@styled
def draw_budget(artifacts: Path) -> Figure:
    """Coverage [%] against measurements per episode, one point per budget K_c x K_u
    (labelled ``K_c×K_u`` below right of it, joined in order of cost), from
    ``eval/budget/episodes.parquet`` (study ``budget``, its one method): mean with std error
    bars on both axes (across episodes in one city, across the city means in several); a top
    axis in percent of all user reports where the table's ``measurement_share`` is a fixed
    multiple of the count."""
    frame, method = single_method(
        read_episodes(artifacts, "budget", [*_KEYS, "coverage", "measurements"])
    )
    coverage, spread = spread_summary(frame, _KEYS, "coverage")
    cost, _ = spread_summary(frame, _KEYS, "measurements")
    points = coverage.merge(cost, on=_KEYS, suffixes=("", "_x")).sort_values("mean_x")
    fig, axes = new_figure(1, 1, (5.6, 3.8))
    ax = axes[0, 0]
    color = method_color(method)
    ax.plot(points["mean_x"], points["mean"], color=color, alpha=0.35, linewidth=1)
    ax.errorbar(
        points["mean_x"],
        points["mean"],
        xerr=bounded_yerr(points["mean_x"], points["std_x"], "measurements"),
        yerr=bounded_yerr(points["mean"], points["std"], "coverage"),
        fmt="o",
        color=color,
        markersize=4.5,
        elinewidth=0.8,
    )
    for row in points.itertuples():
        # Below right of its point, every label alike: coverage rises with the cost, so the
        # curve and the next points lie above right, the previous ones below left, and the
        # point's own error bars run straight through it, clear of the label.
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
    # Room right of the costliest point for its label.
    ax.margins(x=0.08)
    ax.set_xlabel(axis_label("measurements"))
    ax.set_ylabel(axis_label("coverage"))
    _share_axis(ax, frame)
    cities = ", ".join(city_label(c) for c in dict.fromkeys(frame["city"]))
    ax.set_title(f"Probing budget: {method_label(method)} in {cities}")
    add_note(
        fig,
        f"Labels: K_c cells × K_u users probed per step. Error bars: {spread} on "
        f"both axes ({episodes_note(frame, ['city', *_KEYS], 'budget')}).",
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


def _share_axis(ax, frame) -> None:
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
