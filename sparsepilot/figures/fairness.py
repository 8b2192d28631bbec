"""Fairness: Jain's index and load variance of the final deployments, per city (the paper's Sec. V-F)."""

from __future__ import annotations

from pathlib import Path

from .style import city_bar_panels, read_episodes, savefig, styled

__all__ = ["make_fairness"]


@styled
def make_fairness(artifacts: Path, out_dir: Path) -> list[Path]:
    """Jain's index and load variance per city and method (study ``fairness``).

    Returns
    -------
    list of Path
        ``<out_dir>/fairness.pdf`` and ``.png``.
    """
    frame = read_episodes(artifacts, "fairness", ["fairness", "load_variance"])
    fig = city_bar_panels(frame, ["fairness", "load_variance"],
                          "Load balance over the serving transmitters", average=True)
    return savefig(fig, out_dir, "fairness")
