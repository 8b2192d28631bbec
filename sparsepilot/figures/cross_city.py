"""Cross-city evaluation: every method in every city, trained in Raleigh (the paper's Sec. V-B)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from ..artifacts import ArtifactLayout
from .style import city_bar_panels, read_episodes, savefig, styled

__all__ = ["make_cross_city", "draw_cross_city"]

#: The perfect-information stage's deployment drawn over the bars (its summary.csv names
#: it): the baseline the paper lacks, what five UAVs spread well buy knowing nothing.
_BASELINE = "fixed_flown"


def _baseline(artifacts: Path, cities: list[str]) -> tuple[str, list[float]] | None:
    """Its name and its coverage [%] per city and averaged over them, in the figure's group
    order; ``None`` where the stage has not run for every city."""
    folder = ArtifactLayout(artifacts).eval("perfect-information")
    if not (folder / "summary.csv").is_file():
        return None
    summary = pd.read_csv(folder / "summary.csv")
    rows = summary[summary["deployment"] == _BASELINE].set_index("city")
    if not set(cities) <= set(rows.index):
        return None
    values = [float(rows.loc[c, "coverage_mean"]) for c in cities]
    return (
        str(rows["name"].iloc[0]),
        values + ([sum(values) / len(values)] if len(cities) > 1 else []),
    )


@styled
def draw_cross_city(artifacts: Path) -> Figure:
    """Coverage [%] (top) and mean RSS [dBm] (bottom) per city and method, and their
    cross-city average (mean over the episodes, std error bars; the average's std is across
    the city means), from ``eval/cross-city/episodes.parquet`` (study ``cross-city``). Where
    the perfect-information study (``sparsepilot eval --study perfect-information``) has run
    in every city, its best fixed deployment flown within the limits (its ``summary.csv``'s
    ``coverage_mean``) is a dashed line over each group of the coverage panel."""
    frame = read_episodes(artifacts, "cross-city", ["coverage", "mean_rss_dbm"])
    fig = city_bar_panels(
        frame,
        ["coverage", "mean_rss_dbm"],
        "Cross-city evaluation (policies trained in Raleigh)",
        average=True,
    )
    found = _baseline(artifacts, list(dict.fromkeys(frame["city"])))
    if found is not None:
        label, baseline = found
        ax = fig.axes[0]
        for i, value in enumerate(baseline):
            ax.hlines(
                value,
                i - 0.45,
                i + 0.45,
                colors="#111111",
                linestyles="--",
                linewidth=1.1,
                zorder=5,
            )
        # Labelled on the first line itself: the method legend above holds bars only.
        ax.annotate(
            label,
            (-0.45, baseline[0]),
            xytext=(0, 3),
            textcoords="offset points",
            fontsize="small",
            va="bottom",
        )
        ax.set_ylim(top=max(ax.get_ylim()[1], max(baseline) + 12))
    return fig


@styled
def make_cross_city(artifacts: Path, out_dir: Path) -> list[Path]:
    """Write :func:`draw_cross_city`'s figure.

    Returns
    -------
    list of Path
        ``<out_dir>/cross_city.pdf`` and ``.png``.
    """
    return savefig(draw_cross_city(artifacts), out_dir, "cross_city")
