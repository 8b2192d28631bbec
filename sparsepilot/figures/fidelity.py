"""Twin fidelity: the methods under radio maps of different fidelity (docs/design.md)."""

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
    method_legend,
    new_figure,
    ordered,
    read_episodes,
    savefig,
    spread_summary,
    styled,
)

__all__ = ["make_fidelity", "draw_fidelity", "fidelity_label"]


def fidelity_label(fidelity: str, samples_per_tx: int) -> str:
    """``"100k"``, ``"1M"``, ``"10M"``: the sample count of a paper-mode map; or the mode."""
    if fidelity != "paper":
        return fidelity
    for scale, suffix in ((1_000_000_000, "G"), (1_000_000, "M"), (1_000, "k")):
        if samples_per_tx >= scale and samples_per_tx % (scale // 10) == 0:
            return f"{samples_per_tx / scale:g}{suffix}"
    return f"{samples_per_tx:,}"


@styled
def draw_fidelity(artifacts: Path) -> Figure:
    """Coverage [%] (left) and mean RSS [dBm] (right) per method against the radio-map
    fidelity, from ``eval/fidelity/episodes.parquet`` (study ``fidelity``): paper mode at
    each sample count (ascending), then converged, one tick each (:func:`fidelity_label`);
    mean and std error bars, the methods dodged apart along x."""
    frame = read_episodes(
        artifacts, "fidelity", ["fidelity", "samples_per_tx", "coverage", "mean_rss_dbm"]
    )
    # Paper mode by increasing samples, converged last: the x axis runs towards exactness.
    points = (
        frame[["fidelity", "samples_per_tx"]]
        .drop_duplicates()
        .assign(converged=lambda f: f["fidelity"] != "paper")
        .sort_values(["converged", "samples_per_tx"])
        .reset_index(drop=True)
    )
    points["x"] = points.index.astype(float)
    frame = frame.merge(
        points[["fidelity", "samples_per_tx", "x"]], on=["fidelity", "samples_per_tx"]
    )
    methods = ordered(frame["method"])
    fig, axes = new_figure(1, 2, (8.4, 3.6))
    spread = "std across episodes"
    for ax, metric in zip(axes.flat, ("coverage", "mean_rss_dbm")):
        series = []
        for method in methods:
            table, spread = spread_summary(frame[frame["method"] == method], ["x"], metric)
            series.append((method_label(method), table, {"color": method_color(method)}))
        error_lines(ax, series, "x", metric, dodge=0.05)
        ax.set_xticks(
            points["x"],
            [
                fidelity_label(f, int(n))
                for f, n in zip(points["fidelity"], points["samples_per_tx"])
            ],
        )
        ax.set_xlabel("radio-map fidelity [samples per transmitter]")
        ax.set_xlim(-0.4, len(points) - 0.6)
    cities = ", ".join(city_label(c) for c in dict.fromkeys(frame["city"]))
    method_legend(
        fig,
        methods,
        f"Twin fidelity: the methods under paper-mode and converged maps, {cities}",
        lines=True,
    )
    add_note(
        fig,
        f"Error bars: {spread} "
        f"({episodes_note(frame, ['city', 'method', 'x'], 'method and fidelity')}).",
    )
    return fig


@styled
def make_fidelity(artifacts: Path, out_dir: Path) -> list[Path]:
    """Write :func:`draw_fidelity`'s figure.

    Returns
    -------
    list of Path
        ``<out_dir>/fidelity.pdf`` and ``.png``.
    """
    return savefig(draw_fidelity(artifacts), out_dir, "fidelity")
