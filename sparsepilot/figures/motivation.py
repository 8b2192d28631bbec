"""Motivation: static vs open-loop vs closed-loop deployment, per city (the paper's Sec. II)."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from .style import city_bar_panels, read_episodes, savefig, styled

__all__ = ["make_motivation", "draw_motivation"]


@styled
def draw_motivation(artifacts: Path) -> Figure:
    """Coverage [%] and mean RSS [dBm] per city, one bar per method (mean over the
    episodes, std error bars), side by side; from ``eval/motivation/episodes.parquet``
    (study ``motivation``)."""
    frame = read_episodes(artifacts, "motivation", ["coverage", "mean_rss_dbm"])
    return city_bar_panels(
        frame,
        ["coverage", "mean_rss_dbm"],
        "Motivation: static vs open-loop vs closed-loop",
        stacked=False,
    )


@styled
def make_motivation(artifacts: Path, out_dir: Path) -> list[Path]:
    """Write :func:`draw_motivation`'s figure.

    Returns
    -------
    list of Path
        ``<out_dir>/motivation.pdf`` and ``.png``.
    """
    return savefig(draw_motivation(artifacts), out_dir, "motivation")
