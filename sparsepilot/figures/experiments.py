"""The experiments side by side: what makes each gap to the paper.

Reads ``artifacts/eval/experiments-summary/`` (``sparsepilot eval --study
experiments-summary``), never runs an episode. One panel per question:

(a) the training-city gap: each experiment's training city against its other cities, beside
    the paper's pattern;
(b) the reward: each experiment's episode return under its own reward, the learned policy
    beside the best fixed deployment;
(c) the controller: the learned policy minus the best fixed deployment, in the training
    city and over all cities;
(d) what the reports are worth: to the belief planner, and the value of perfect information
    within the limits, per city; beside them, where an experiment trains SparsePilot's twin
    without reports, the reports' value to that learned controller.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..artifacts import ArtifactLayout, eval_command, run_first
from .style import add_note, city_label, method_color, method_label, new_figure, savefig, styled

__all__ = ["make_experiments", "draw_experiments"]


def _read(folder: Path, name: str) -> pd.DataFrame:
    path = folder / f"{name}.csv"
    return pd.read_csv(path) if path.is_file() else pd.DataFrame()


def _errors(mean, low, high) -> np.ndarray:  # [2, n]
    mean, low, high = (np.asarray(v, float) for v in (mean, low, high))
    return np.vstack([mean - low, high - mean])


def _empty(ax: Axes, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=8)
    ax.set_xticks([])
    ax.set_yticks([])


def _gap_panel(ax: Axes, values: pd.DataFrame, paper: dict[str, float]) -> None:
    rows = values[values["method"] == "sparsepilot"].reset_index(drop=True)
    y = np.arange(len(rows))
    for key, offset, label, marker in (
        ("home", -0.15, "training city", "o"),
        ("away", 0.15, "other cities' mean", "s"),
    ):
        ax.errorbar(
            rows[f"{key}_mean"],
            y + offset,
            xerr=_errors(rows[f"{key}_mean"], rows[f"{key}_low"], rows[f"{key}_high"]),
            fmt=marker,
            color=method_color("sparsepilot") if key == "home" else "#8FB8D8",
            label=label,
        )
    ax.plot([paper["home"]], [-1], "o", color="#D55E00", label="the paper, training city")
    ax.plot([paper["away"]], [-1], "s", color="#D55E00", label="the paper, other cities")
    ax.set_yticks([-1, *y], ["paper", *rows["experiment"]])
    ax.invert_yaxis()
    ax.set_xlim(0, 100)
    ax.set_xlabel("SparsePilot's coverage [%]")
    ax.set_title("(a) training city against the other cities", loc="left")
    ax.legend(fontsize=7, loc="lower left")


#: The methods whose episode return panel (b) draws, where an experiment evaluates them.
_RETURNED = (
    "sparsepilot",
    "fixed",
    "ring",
    "belief-planner-blind",
    "belief-planner",
    "oracle-reach",
)


def _reward_panel(ax: Axes, metrics: pd.DataFrame) -> None:
    if metrics.empty or "reward_mean" not in metrics:
        _empty(ax, "no experiment evaluated")
        return
    experiments = list(dict.fromkeys(metrics["experiment"]))
    y = np.arange(len(experiments))
    methods = [m for m in _RETURNED if m in set(metrics["method"])]
    offsets = np.linspace(-0.3, 0.3, len(methods)) if len(methods) > 1 else [0.0]
    for offset, method in zip(offsets, methods):
        rows = metrics[metrics["method"] == method].set_index("experiment").reindex(experiments)
        if rows["reward_mean"].isna().all():
            continue
        ax.errorbar(
            rows["reward_mean"],
            y + offset,
            xerr=_errors(rows["reward_mean"], rows["reward_low"], rows["reward_high"]),
            fmt="o",
            color=method_color(method),
            label=method_label(method),
        )
    ax.set_yticks(y, experiments)
    ax.invert_yaxis()
    ax.axvline(0.0, color="#444444", linewidth=0.8)
    ax.set_xlabel("episode return under the experiment's own reward [-]")
    ax.set_title("(b) what each reward pays, all cities", loc="left")
    # An empty band right of every interval, about 40 % of the axis, holds the legend.
    drawn = metrics[metrics["method"].isin(methods)]
    ends = drawn[["reward_low", "reward_high"]].to_numpy(float)
    ends = ends[np.isfinite(ends)]
    if ends.size:
        low, high = float(ends.min()), float(ends.max())
        span = max(high - low, 1e-9)
        ax.set_xlim(low - 0.05 * span, high + 0.7 * span)
    ax.legend(fontsize=7, loc="upper right")


def _controller_panel(ax: Axes, controller: pd.DataFrame) -> None:
    if controller.empty:
        _empty(ax, "no learned method against a blind deployment")
        return
    rows = controller[(controller["a"] == "sparsepilot") & (controller["b"] == "fixed")]
    experiments = list(dict.fromkeys(rows["experiment"]))
    y = np.arange(len(experiments))
    for offset, where, label, colour in (
        (-0.15, "home", "training city", method_color("sparsepilot")),
        (0.15, "all", "all cities", "#8FB8D8"),
    ):
        part = rows[
            (rows["city"] == rows["train_city"]) if where == "home" else (rows["city"] == "all")
        ]
        part = part.set_index("experiment").reindex(experiments)
        ax.errorbar(
            part["mean"],
            y + offset,
            xerr=_errors(part["mean"], part["low"], part["high"]),
            fmt="o",
            color=colour,
            label=label,
        )
    ax.axvline(0.0, color="#444444", linewidth=0.8)
    ax.set_yticks(y, experiments)
    ax.invert_yaxis()
    ax.set_xlabel("SparsePilot minus the best fixed deployment [pp]")
    ax.set_title("(c) the controller against a blind deployment", loc="left")
    ax.legend(fontsize=7, loc="lower left")


def _planner_panel(ax: Axes, shares: pd.DataFrame, learned: pd.DataFrame) -> None:
    """Per city, the planner's value of the reports and of perfect information in each
    experiment that evaluates the planners (the first drawn solid, the others hatched) and,
    where an experiment trained SparsePilot's no-report twin, the reports' value to that
    learned controller (the first such experiment's) in the same cities."""
    if shares.empty:
        _empty(ax, "the planner experiment is not evaluated")
        return
    rows = shares[shares["blind"] == "belief-planner-blind"].reset_index(drop=True)
    cities = list(dict.fromkeys(rows["city"]))
    planned = list(dict.fromkeys(rows["experiment"]))
    x = np.arange(len(cities))
    bars: list[tuple[str, str, str, pd.DataFrame, str | None]] = []
    for j, experiment in enumerate(planned):
        part = rows[rows["experiment"] == experiment].set_index("city").reindex(cities)
        part = part.reset_index()
        hatch = None if j == 0 else "///"
        bars += [
            (
                "value",
                f"reports (belief planner - its blind twin), {experiment}",
                method_color("belief-planner"),
                part,
                hatch,
            ),
            (
                "perfect",
                f"perfect information (oracle - blind twin), {experiment}",
                method_color("oracle-reach"),
                part,
                hatch,
            ),
        ]
    if not learned.empty:
        first = learned[learned["experiment"] == learned["experiment"].iloc[0]]
        by_city = first.set_index("city").reindex(cities).reset_index()
        by_city = by_city.rename(
            columns={"mean": "learned", "low": "learned_low", "high": "learned_high"}
        )
        bars.append(
            (
                "learned",
                f"reports to SparsePilot ({first['experiment'].iloc[0]}: - its no-report twin)",
                method_color("sparsepilot"),
                by_city,
                None,
            )
        )
    width = 0.84 / len(bars)
    for k, (key, label, colour, frame, hatch) in enumerate(bars):
        offset = (k - (len(bars) - 1) / 2) * width
        ax.bar(
            x + offset,
            frame[key],
            width=width,
            color=colour,
            label=label,
            hatch=hatch,
            edgecolor="white" if hatch else colour,
            linewidth=0.0,
        )
        ax.errorbar(
            x + offset,
            frame[key],
            yerr=_errors(frame[key], frame[f"{key}_low"], frame[f"{key}_high"]),
            fmt="none",
            color="#222222",
            elinewidth=0.8,
        )
    ax.axhline(0.0, color="#444444", linewidth=0.8)
    ax.set_xticks(
        x, [city_label(c) if c != "all" else "all" for c in cities], rotation=30, ha="right"
    )
    ax.set_ylabel("coverage gained [pp]")
    # Headroom above the tallest interval, so that the legend sits clear of the bars.
    tallest = max(float(np.nanmax(frame[f"{key}_high"])) for key, _, _, frame, _ in bars)
    bottom, _ = ax.get_ylim()
    ax.set_ylim(bottom, max(tallest, 0.0) * (1.6 + 0.25 * (len(bars) - 3)) + 1.0)
    everywhere = rows[rows["city"] == "all"]
    shares_text = [
        f"{r['experiment']} {r['share']:.2f} [{r['share_low']:.2f}, {r['share_high']:.2f}]"
        for _, r in everywhere.iterrows()
    ]
    title = "(d) what the reports are worth"
    if shares_text:
        # One line per experiment, so that the title stays within the panel's width.
        title += "\nthe planner's share of perfect information, all cities:\n" + "\n".join(
            shares_text
        )
    ax.set_title(title, loc="left")
    ax.legend(fontsize=7, loc="upper left")


@styled
def draw_experiments(artifacts: Path) -> Figure:
    """The four panels of the module docstring from ``eval/experiments-summary/``."""
    folder = ArtifactLayout(artifacts).eval("experiments-summary")
    values = _read(folder, "values")
    if values.empty:
        raise run_first(f"no experiments summary at {folder}", eval_command("experiments-summary"))
    from ..artifacts import read_manifest

    paper = read_manifest(folder)["summary"]["paper"]
    fig, axes = new_figure(2, 2, (11.0, 7.5))
    _gap_panel(axes[0, 0], values, paper)
    _reward_panel(axes[0, 1], _read(folder, "metrics"))
    _controller_panel(axes[1, 0], _read(folder, "controller"))
    _planner_panel(axes[1, 1], _read(folder, "belief_share"), _read(folder, "belief"))
    add_note(
        fig,
        "Means with 95 % intervals: crossed over training seeds and paired episodes for a "
        "learned method, over episodes for a planner. The paper's other-city mean is derived "
        "from its seven-city mean and its Raleigh.",
    )
    return fig


@styled
def make_experiments(artifacts: Path, out_dir: Path) -> list[Path]:
    """Write :func:`draw_experiments`'s figure.

    Returns
    -------
    list of Path
        ``<out_dir>/experiments.pdf`` and ``.png``.
    """
    return savefig(draw_experiments(artifacts), out_dir, "experiments")
