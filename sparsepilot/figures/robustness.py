"""Robustness: coverage and mean RSS under imperfect probing feedback (the paper's Sec. V-D)."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from .style import (
    add_note,
    city_label,
    episodes_note,
    error_lines,
    method_color,
    method_label,
    new_figure,
    read_episodes,
    savefig,
    single_method,
    spread_summary,
    styled,
)

__all__ = ["make_robustness", "draw_robustness"]

#: impairment -> (panel title, x label, scale from the study's level to the axis)
IMPAIRMENTS = {
    "rss_noise_db": ("RSS noise", "RSS noise std [dB]", 1.0),
    "delay_steps": ("report delay", "report delay [steps]", 1.0),
    "localisation_error": ("localisation error", "users located in a neighbouring cell [%]", 100.0),
}


@styled
def draw_robustness(artifacts: Path) -> Figure:
    """Coverage [%] (top row) and mean RSS [dBm] (bottom row) against each impairment's
    level, one column per impairment of :data:`IMPAIRMENTS` (the level scaled to the axis's
    unit: the localisation error in percent), from ``eval/robustness/episodes.parquet``
    (study ``robustness``, its one method): mean and std error bars; rows share their y axis
    so the impairments compare, and an impairment the study lacks is marked so."""
    frame, method = single_method(
        read_episodes(artifacts, "robustness", ["impairment", "level", "coverage", "mean_rss_dbm"])
    )
    fig, axes = new_figure(2, 3, (9.0, 5.0), sharey="row")
    spread = "std across episodes"
    for column, (impairment, (title, xlabel, scale)) in enumerate(IMPAIRMENTS.items()):
        rows = frame[frame["impairment"] == impairment].assign(
            level=lambda f, s=scale: f["level"] * s
        )
        for row, metric in enumerate(("coverage", "mean_rss_dbm")):
            ax = axes[row, column]
            if rows.empty:
                ax.text(
                    0.5,
                    0.5,
                    "not in the study",
                    ha="center",
                    va="center",
                    transform=ax.transAxes,
                    color="#777777",
                )
                continue
            table, spread = spread_summary(rows, ["level"], metric)
            error_lines(
                ax,
                [(method_label(method), table, {"color": method_color(method)})],
                "level",
                metric,
            )
            ax.set_xticks(sorted(rows["level"].unique()))
            if column:
                ax.set_ylabel("")  # shared with the row's first panel
        axes[0, column].set_title(title)
        axes[1, column].set_xlabel(xlabel)
    cities = ", ".join(city_label(c) for c in dict.fromkeys(frame["city"]))
    fig.suptitle(f"Robustness of {method_label(method)} to feedback imperfections, {cities}")
    add_note(
        fig,
        f"Error bars: {spread} ({episodes_note(frame, ['city', 'impairment', 'level'], 'level')}).",
    )
    return fig


@styled
def make_robustness(artifacts: Path, out_dir: Path) -> list[Path]:
    """Write :func:`draw_robustness`'s figure.

    Returns
    -------
    list of Path
        ``<out_dir>/robustness.pdf`` and ``.png``.
    """
    return savefig(draw_robustness(artifacts), out_dir, "robustness")
