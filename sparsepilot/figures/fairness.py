"""Fairness: Jain's index and load variance of the final deployments, per city (the paper's
Sec. V-F)."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from .style import city_bar_panels, read_episodes, savefig, styled

__all__ = ["make_fairness", "draw_fairness"]


@styled
def draw_fairness(artifacts: Path) -> Figure:
    """Jain's index [0-1] (top) and the load variance [users²] (bottom) of the final
    deployment per city and method, and their cross-city average (mean over the episodes,
    std error bars cut at the metric's range; the average's std is across the city means);
    from ``eval/fairness/episodes.parquet`` (study ``fairness``)."""
    frame = read_episodes(artifacts, "fairness", ["fairness", "load_variance"])
    # The error bars are cut at the metrics' ranges (style.METRIC_RANGES): Jain's index in
    # [0, 1], a variance >= 0; a bar that ± std would take past a bound ends at it, and
    # the note under the panels says so where one does.
    return city_bar_panels(
        frame,
        ["fairness", "load_variance"],
        "Load balance over the serving transmitters",
        average=True,
    )


@styled
def make_fairness(artifacts: Path, out_dir: Path) -> list[Path]:
    """Write :func:`draw_fairness`'s figure.

    Returns
    -------
    list of Path
        ``<out_dir>/fairness.pdf`` and ``.png``.
    """
    return savefig(draw_fairness(artifacts), out_dir, "fairness")
