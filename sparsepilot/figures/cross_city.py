"""Cross-city evaluation: every method in every city, trained in Raleigh (SPEC 7)."""

from __future__ import annotations

from pathlib import Path

from .style import city_bar_panels, read_episodes, savefig, styled

__all__ = ["make_cross_city"]


@styled
def make_cross_city(artifacts: Path, out_dir: Path) -> list[Path]:
    """Coverage and mean RSS per city and the cross-city average (study ``cross-city``).

    Returns
    -------
    list of Path
        ``<out_dir>/cross_city.pdf`` and ``.png``.
    """
    frame = read_episodes(artifacts, "cross-city", ["coverage", "mean_rss_dbm"])
    fig = city_bar_panels(frame, ["coverage", "mean_rss_dbm"],
                          "Cross-city evaluation (policies trained in Raleigh)", average=True)
    return savefig(fig, out_dir, "cross_city")
