"""Horizon: coverage and probing cost against the episode length T (the paper's Sec. V-C)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd
from matplotlib.figure import Figure

from .style import (
    add_note,
    city_color,
    city_label,
    cross_city_mean_std,
    episodes_note,
    error_lines,
    mean_std,
    method_label,
    new_figure,
    read_episodes,
    savefig,
    single_method,
    styled,
    title_legend,
)

__all__ = ["make_horizon", "draw_horizon"]

#: The cities the paper draws besides the average.
SHOWN_CITIES = ("raleigh", "boston")


@styled
def draw_horizon(artifacts: Path) -> Figure:
    """Coverage [%] (left) and measurements per episode (right) against the horizon T, from
    ``eval/horizon/episodes.parquet`` (study ``horizon``, its one method): the cross-city
    average (std across the city means) and Raleigh and Boston (or the study's first two
    cities; mean and std across episodes), the series dodged apart along T."""
    frame, method = single_method(
        read_episodes(artifacts, "horizon", ["horizon", "coverage", "measurements"])
    )
    cities = list(dict.fromkeys(frame["city"]))
    # A study over other cities still shows two of them next to the average.
    shown = [c for c in SHOWN_CITIES if c in cities] or cities[:2]
    fig, axes = new_figure(1, 2, (7.4, 3.3))
    for ax, metric in zip(axes.flat, ("coverage", "measurements")):
        series: list[tuple[str, pd.DataFrame, dict[str, Any]]] = [
            (
                city_label(c),
                mean_std(frame[frame["city"] == c], ["horizon"], metric),
                {"color": city_color(c), "linestyle": "--"},
            )
            for c in shown
        ]
        if len(cities) > 1:
            series.insert(
                0,
                (
                    f"average of {len(cities)} cities",
                    cross_city_mean_std(frame, ["horizon"], metric),
                    {"color": "black", "linewidth": 2},
                ),
            )
        error_lines(ax, series, "horizon", metric, dodge=0.07)
        ax.set_xlabel("horizon T [steps]")
        ax.set_xticks(sorted(frame["horizon"].unique()))
    handles, _ = axes[0, 0].get_legend_handles_labels()
    title_legend(
        fig, handles, f"Horizon: {method_label(method)} with T steps per episode", ncol=len(handles)
    )
    add_note(
        fig,
        f"Error bars: std across episodes for one city "
        f"({episodes_note(frame, ['city', 'horizon'], 'city and T')}); "
        f"for the average, std across the city means.",
    )
    return fig


@styled
def make_horizon(artifacts: Path, out_dir: Path) -> list[Path]:
    """Write :func:`draw_horizon`'s figure.

    Returns
    -------
    list of Path
        ``<out_dir>/horizon.pdf`` and ``.png``.
    """
    return savefig(draw_horizon(artifacts), out_dir, "horizon")
