"""What the belief is worth per configuration.

Reads ``artifacts/eval/belief-value-summary/values.csv`` (``sparsepilot eval --study
belief-value-summary``), never runs an episode.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..artifacts import ArtifactLayout, eval_command, run_first
from .style import add_note, method_color, new_figure, savefig, styled

__all__ = ["make_belief_value", "draw_belief_value", "axis_limit_pp"]

#: configurations whose name does not read as a label
_CONFIG_LABELS = {"paper-1m": "1M-sample maps"}

#: contrast reference -> (legend label, the method whose colour it takes: the twin's)
_REFERENCES = {
    "sparsepilot-noinfo": ("against the policy trained without reports", "sparsepilot-noinfo"),
    "sparsepilot-blind": ("against its own policy given no reports", "sparsepilot-blind"),
}


@styled
def draw_belief_value(artifacts: Path) -> Figure:
    """One row per configuration: SparsePilot's coverage minus each no-information twin's
    [pp] (``mean_pp``, one marker per reference of :data:`_REFERENCES`), paired by episode
    and training seed, with its 95 % crossed interval (``low_pp``, ``high_pp``), from
    ``eval/belief-value-summary/values.csv`` (``sparsepilot eval --study
    belief-value-summary``). The axis spans :func:`axis_limit_pp` either side of zero; an
    interval end past it ends in an arrowhead at the edge, its value printed, and only then
    does the note under the axis explain the arrowheads."""
    path = ArtifactLayout(artifacts).eval("belief-value-summary") / "values.csv"
    if not path.is_file():
        raise run_first(f"no belief-value table at {path}", eval_command("belief-value-summary"))
    values = pd.read_csv(path)
    configs = list(dict.fromkeys(values["config"]))
    limit = axis_limit_pp(values)
    fig, axes = new_figure(1, 1, (6.4, 1.2 + 0.55 * len(configs)))
    ax = axes[0, 0]
    offsets = np.linspace(-0.15, 0.15, len(_REFERENCES))
    clipped = False
    for offset, (reference, (label, colour)) in zip(offsets, _REFERENCES.items()):
        rows = values[values["reference"] == reference].set_index("config").reindex(configs)
        y = np.arange(len(configs)) + offset
        low, high = rows["low_pp"].clip(-limit, limit), rows["high_pp"].clip(-limit, limit)
        ax.errorbar(
            rows["mean_pp"],
            y,
            xerr=[rows["mean_pp"] - low, high - rows["mean_pp"]],
            fmt="o",
            color=method_color(colour),
            capsize=3,
            label=label,
        )
        # An interval wider than the axis ends in an arrow at the edge, its end printed.
        for edge, ends in ((-limit, rows["low_pp"]), (limit, rows["high_pp"])):
            for yi, end in zip(y, ends):
                if abs(end) > limit:
                    _mark_clipped(ax, edge, yi, end, method_color(colour))
                    clipped = True
    ax.set_xlim(-limit, limit)
    ax.axvline(0.0, color="#444444", linewidth=0.8)
    ax.set_yticks(
        range(len(configs)), [_CONFIG_LABELS.get(c, c.replace("-", " ")) for c in configs]
    )
    ax.invert_yaxis()
    ax.set_xlabel("SparsePilot's coverage minus the twin's [pp]")
    fig.suptitle("What the belief is worth: SparsePilot minus its no-information twins")
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2, fontsize=7.5, frameon=False)
    per = values.iloc[0]
    arrows = " (an arrowhead at the edge: the interval goes on past the axis, its end printed)"
    add_note(
        fig,
        f"Paired by episode and training seed ({int(per['seeds'])} seeds x "
        f"{int(per['episodes'])} episodes per configuration); bars: 95 % intervals "
        f"of the crossed seeds x episodes design{arrows if clipped else ''}. Right of "
        f"zero, the belief pays.",
    )
    return fig


@styled
def make_belief_value(artifacts: Path, out_dir: Path) -> list[Path]:
    """Write :func:`draw_belief_value`'s figure.

    Returns
    -------
    list of Path
        ``<out_dir>/belief_value.pdf`` and ``.png``.
    """
    return savefig(draw_belief_value(artifacts), out_dir, "belief_value")


def axis_limit_pp(values: pd.DataFrame) -> float:
    """Half-width of the figure's axis [pp]: 10 % past the widest interval end that a
    difference of two coverage shares can reach (|end| <= 100 pp), and at least 5 pp. With
    two seeds an interval rests on one degree of freedom and its ends can lie past 100 pp;
    drawn to scale, that one interval would flatten every other."""
    ends = np.abs(values[["mean_pp", "low_pp", "high_pp"]].to_numpy(float).ravel())
    reachable = ends[np.isfinite(ends) & (ends <= 100.0)]
    return max(5.0, 1.1 * float(reachable.max(initial=0.0)))


def _mark_clipped(ax: Axes, edge: float, y: float, end: float, colour: str) -> None:
    ax.annotate(
        f"{end:+.0f}",
        xy=(edge, y),
        xytext=(-4 if edge > 0 else 4, 4),
        textcoords="offset points",
        ha="right" if edge > 0 else "left",
        fontsize=7,
        color=colour,
    )
    ax.plot([edge], [y], marker=">" if edge > 0 else "<", color=colour, markersize=6, clip_on=False)
