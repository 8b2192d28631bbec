"""Motivation: static vs open-loop vs closed-loop deployment, per city (the paper's Sec. II)."""

from __future__ import annotations

from pathlib import Path

from .style import city_bar_panels, read_episodes, savefig, styled

__all__ = ["make_motivation"]


@styled
def make_motivation(artifacts: Path, out_dir: Path) -> list[Path]:
    """Coverage and mean RSS per city, one bar per method (study ``motivation``).

    Returns
    -------
    list of Path
        ``<out_dir>/motivation.pdf`` and ``.png``.
    """
    frame = read_episodes(artifacts, "motivation", ["coverage", "mean_rss_dbm"])
    fig = city_bar_panels(frame, ["coverage", "mean_rss_dbm"],
                          "Motivation: static vs open-loop vs closed-loop", stacked=False)
    return savefig(fig, out_dir, "motivation")
