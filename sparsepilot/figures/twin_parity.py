"""Twin parity: our UAV maps against Sionna RT's on the original scenes, per position.

Reads ``artifacts/eval/twin-parity/positions.parquet`` (``sparsepilot eval --study
twin-parity``): per city (titled with the surfaces our engine traced there, its original
ones or the extrusion) a row of two panels over its UAV positions (x: the position, its
tick the altitude [m]):

- paper mode: our reach minus the mean of one Sionna map's [pp], one series per sample
  count, with Sionna's own ±1 std across its seeds as a band about zero at each position
  and the ±reach target lines;
- converged mode: our coverage minus the reference's (the mean Sionna map's) [pp], with
  the reference's ±1 std across its seeds as a band and the ±target lines.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..artifacts import ArtifactLayout, eval_command, read_table
from ..errors import ArtifactError
from .style import add_note, city_label, new_figure, savefig, styled, title_legend

__all__ = ["make_twin_parity", "draw_twin_parity", "PAPER_COLORS", "CONVERGED_COLOR", "DODGE"]

#: Colours of the paper-mode series, in the order of their sample counts.
PAPER_COLORS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7")
#: The converged series' colour.
CONVERGED_COLOR = "#D55E00"
#: [positions] how far apart the paper-mode series are drawn along x.
DODGE = 0.3
_BAND = {"linewidth": 5.0, "alpha": 0.3, "zorder": 1}
_COLUMNS = (
    "city",
    "surfaces",
    "position",
    "z_m",
    "map",
    "mode",
    "samples",
    "seeds",
    "coverage_target_pp",
    "reach_target_pp",
    "reach_diff_pp",
    "ref_reach_std",
    "coverage_diff_pp",
    "ref_coverage_std",
)


def _read(artifacts: Path) -> pd.DataFrame:
    """The study's per-position table; a missing one names the command that writes it."""
    path = ArtifactLayout(artifacts).require_eval("twin-parity", "positions.parquet")
    frame = read_table(path, f"run '{eval_command('twin-parity')}' again")
    missing = [c for c in _COLUMNS if c not in frame]
    if missing:
        raise ArtifactError(
            f"{str(path)!r} lacks the column(s) {', '.join(missing)}: run "
            f"'{eval_command('twin-parity')}' again."
        )
    return frame


def paper_maps(frame: pd.DataFrame) -> list[str]:
    """The paper-mode maps of the table, by increasing sample count."""
    paper = frame[frame["mode"] == "paper"].sort_values("samples", kind="stable")
    return list(dict.fromkeys(paper["map"]))


def _targets(ax, values: pd.Series, what: str) -> None:
    """The ±target lines of a panel (the first target its rows give; none if none does)."""
    given = values.dropna()
    if given.empty:
        return
    target = float(given.iloc[0])
    for sign in (1, -1):
        ax.axhline(
            sign * target,
            color="#444444",
            linestyle="--" if what.startswith("coverage") else ":",
            linewidth=0.9,
            label=f"{what} ±{target:g} pp" if sign > 0 else "_target",
        )


@styled
def draw_twin_parity(artifacts: Path) -> Figure:
    """The figure of the module's docstring, from the study's table alone."""
    frame = _read(artifacts)
    cities = list(dict.fromkeys(frame["city"]))
    maps = paper_maps(frame)
    fig, axes = new_figure(len(cities), 2, (9.0, 2.6 * len(cities) + 0.9))
    for row, city in zip(axes, cities):
        rows = frame[frame["city"] == city]
        positions = sorted(set(rows["position"]))
        x = np.arange(len(positions), dtype=float)
        left, right = row
        for k, name in enumerate(maps):
            part = rows[rows["map"] == name].set_index("position").reindex(positions)
            shift = (k - (len(maps) - 1) / 2) * DODGE
            color = PAPER_COLORS[k % len(PAPER_COLORS)]
            std = 100 * part["ref_reach_std"].to_numpy(float)
            left.vlines(x + shift, -std, std, color=color, label=f"Sionna ±1 std, {name}", **_BAND)
            left.plot(
                x + shift,
                part["reach_diff_pp"].to_numpy(float),
                "o",
                color=color,
                markersize=4,
                label=f"ours, {name}",
            )
        converged = rows[rows["mode"] == "converged"].set_index("position").reindex(positions)
        std = 100 * converged["ref_coverage_std"].to_numpy(float)
        right.vlines(x, -std, std, color=CONVERGED_COLOR, label="Sionna ±1 std, converged", **_BAND)
        right.plot(
            x,
            converged["coverage_diff_pp"].to_numpy(float),
            "o",
            color=CONVERGED_COLOR,
            markersize=4,
            label="ours, converged",
        )
        _targets(right, converged["coverage_target_pp"], "coverage target")
        _targets(left, rows.loc[rows["mode"] == "paper", "reach_target_pp"], "reach target")
        altitudes = rows.drop_duplicates("position").set_index("position")["z_m"]
        for ax in row:
            ax.axhline(0.0, color="#999999", linewidth=0.6, zorder=0, label="_zero")
            ax.set_xticks(x, [f"{altitudes[p]:.0f}" for p in positions], rotation=90)
            ax.set_xlim(-0.6, len(positions) - 0.4)
            ax.grid(False, axis="x")
            ax.set_xlabel("UAV position (its altitude [m])")
        left.set_ylabel("reach, ours - Sionna [pp]")
        right.set_ylabel("coverage, ours - Sionna [pp]")
        surfaces = str(rows["surfaces"].iloc[0])
        left.set_title(f"{city_label(city)} ({surfaces} surfaces): paper mode", loc="left")
        right.set_title(f"{city_label(city)} ({surfaces} surfaces): converged", loc="left")
    handles = [
        h
        for ax in axes[0]
        for h in ax.get_legend_handles_labels()[0]
        if not str(h.get_label()).startswith("_")
    ]
    title_legend(
        fig,
        [_legend_handle(h) for h in handles],
        "Twin parity: our maps against Sionna RT on the original scene XML",
        min(len(handles), 4),
    )
    paper = frame[frame["mode"] == "paper"]
    reference = frame[frame["mode"] == "converged"]
    add_note(
        fig,
        f"Each point is one UAV position. Paper mode: one map of ours against the mean of "
        f"{_counts(paper['seeds'])} Sionna maps at the same samples. Converged: ours against "
        f"the mean of {_counts(reference['seeds'])} Sionna maps at "
        f"{_counts(reference['samples'], thousands=True)} samples. Shares of outdoor cells.",
    )
    return fig


def _counts(values: pd.Series, thousands: bool = False) -> str:
    """The distinct values of a column, as text ("10", or "10, 20")."""
    distinct = sorted({int(v) for v in values})
    return ", ".join(f"{v:,}" if thousands else str(v) for v in distinct)


def _legend_handle(handle: object) -> Line2D:
    """A legend entry for a drawn artist: bands as thick translucent lines."""
    if isinstance(handle, Line2D):
        return handle
    color = handle.get_color()  # type: ignore[attr-defined]
    return Line2D(
        [],
        [],
        color=color[0] if len(np.shape(color)) == 2 else color,
        linewidth=_BAND["linewidth"],
        alpha=_BAND["alpha"],
        label=str(handle.get_label()),  # type: ignore[attr-defined]
    )


@styled
def make_twin_parity(artifacts: Path, out_dir: Path) -> list[Path]:
    """Write :func:`draw_twin_parity`'s figure.

    Returns
    -------
    list of Path
        ``<out_dir>/twin_parity.pdf`` and ``.png``.
    """
    return savefig(draw_twin_parity(artifacts), out_dir, "twin_parity")
