"""Twin fidelity: the methods under radio maps of different fidelity (docs/design.md)."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.ticker import NullLocator

from ..artifacts import ArtifactLayout, eval_command, run_first
from .style import (
    add_note,
    city_label,
    episodes_note,
    error_lines,
    method_color,
    method_label,
    method_legend,
    ordered,
    read_episodes,
    savefig,
    spread_summary,
    styled,
)

__all__ = ["make_fidelity", "draw_fidelity", "samples_label"]


def samples_label(samples_per_tx: int) -> str:
    """``"100k"``, ``"1M"``, ``"10M"``: a paper-mode map's samples per transmitter."""
    for scale, suffix in ((1_000_000_000, "G"), (1_000_000, "M"), (1_000, "k")):
        if samples_per_tx >= scale and samples_per_tx % (scale // 10) == 0:
            return f"{samples_per_tx / scale:g}{suffix}"
    return f"{samples_per_tx:,}"


@styled
def draw_fidelity(artifacts: Path) -> Figure:
    """Coverage [%] (left) and mean RSS [dBm] (right) per method under radio maps of each
    fidelity, from ``eval/fidelity/episodes.parquet`` (study ``fidelity``). Per metric two
    panels sharing the y axis: paper mode against its samples per transmitter (a log axis,
    ticks :func:`samples_label`, the methods joined in order of samples and dodged apart),
    and beside it the converged maps, which have no sample count: one categorical slot, a
    point per method, joined to nothing. Mean and std error bars.

    Raises
    ------
    ArtifactError
        If the table lacks the paper-mode or the converged maps' episodes.
    """
    frame = read_episodes(
        artifacts, "fidelity", ["fidelity", "samples_per_tx", "coverage", "mean_rss_dbm"]
    )
    paper = frame[frame["fidelity"] == "paper"]
    converged = frame[frame["fidelity"] == "converged"]
    for part, name in ((paper, "paper-mode"), (converged, "converged")):
        if part.empty:
            path = ArtifactLayout(artifacts).eval("fidelity") / "episodes.parquet"
            raise run_first(f"{path} holds no episode on {name} maps", eval_command("fidelity"))
    samples = sorted(paper["samples_per_tx"].unique())
    methods = ordered(frame["method"])
    fig = Figure(figsize=(9.6, 3.8), layout="constrained")
    spread = "std across episodes"
    grid = fig.add_gridspec(1, 2, wspace=0.04)
    for column, metric in enumerate(("coverage", "mean_rss_dbm")):
        sub = fig.add_subfigure(grid[0, column])
        left, right = sub.subplots(1, 2, sharey=True, width_ratios=(3.2, 1.0))
        paper_series, converged_series = [], []
        for k, method in enumerate(methods):
            style = {"color": method_color(method)}
            shift = k - (len(methods) - 1) / 2
            table, spread = spread_summary(
                paper[paper["method"] == method], ["samples_per_tx"], metric
            )
            # Dodged by a factor on the log axis: 1.5 % of a decade per method.
            table["x"] = table["samples_per_tx"] * 10 ** (0.015 * shift)
            paper_series.append((method_label(method), table, style))
            table, _ = spread_summary(
                converged[converged["method"] == method], ["fidelity"], metric
            )
            converged_series.append(
                (method_label(method), table.assign(x=0.06 * shift), {**style, "linestyle": ""})
            )
        error_lines(left, paper_series, "x", metric)
        left.set_xscale("log")
        left.set_xticks(samples, [samples_label(int(n)) for n in samples])
        left.xaxis.set_minor_locator(NullLocator())
        left.set_xlim(samples[0] / 10**0.25, samples[-1] * 10**0.25)
        left.set_xlabel("samples per transmitter [-]")
        left.set_title("paper mode", loc="left")
        error_lines(right, converged_series, "x", metric)
        right.set_xticks([0.0], ["converged"])
        right.set_xlim(-0.5, 0.5)
        right.set_ylabel("")
        right.tick_params(axis="y", labelleft=False)
        right.grid(False, axis="x")
    cities = ", ".join(city_label(c) for c in dict.fromkeys(frame["city"]))
    method_legend(
        fig,
        methods,
        f"Twin fidelity: the methods under paper-mode and converged maps, {cities}",
        lines=True,
    )
    keys = ["city", "method", "fidelity", "samples_per_tx"]
    add_note(
        fig,
        f"Error bars: {spread} ({episodes_note(frame, keys, 'method and map')}). Converged "
        f"maps have no sample count: they stand beside the paper-mode axis, not on it.",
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
