"""The paper's theory measured on rollouts: Lemma 1, Lemma 2 and Theorem 1.

Reads the tables the theory study (``sparsepilot eval --study theory``) writes to
``artifacts/eval/theory/`` (``lemma1.parquet``, ``lemma2.parquet``, ``theorem1.parquet``
and the manifest), never runs an episode.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.typing import LineStyleType

from ..artifacts import MANIFEST, ArtifactLayout, eval_command, read_manifest, run_first
from ..evaluation.theory import DELTA, hoeffding_radius, interval_by
from .style import add_note, method_color, new_figure, savefig, styled

__all__ = ["make_theory", "draw_theory", "PROBING_ORDER", "READINGS"]

#: probing strategy -> (label, the method whose colour it takes)
PROBING_ORDER = {
    "ucb": ("UCB", "sparsepilot"),
    "epsilon-greedy": ("ε-greedy", "sparsepilot-epsilon"),
    "random": ("random", "sparsepilot-random"),
}
#: ideal-belief reading -> (label, colour)
READINGS = {
    "ideal-probed": ("ideal B at the probed cells", "#D55E00"),
    "ideal-occupied": ("ideal B at every occupied cell", "#CC79A7"),
}
_TABLES = ("lemma1", "lemma2", "theorem1")


def _read(source: Path) -> dict[str, pd.DataFrame]:
    """The study's tables in ``source``; a missing one names the command that writes them."""
    frames = {}
    for name in _TABLES:
        path = source / f"{name}.parquet"
        if not path.is_file():
            raise run_first(f"no {name} table at {path}", eval_command("theory"))
        frames[name] = pd.read_parquet(path)
    return frames


def _strategies(frame: pd.DataFrame) -> list[str]:
    present = set(frame["probing"])
    return [p for p in PROBING_ORDER if p in present]


def _band(
    ax, table: pd.DataFrame, x: str, color: str, style: str = "-", dodge: float = 0.0
) -> None:
    """Means with their 95 % intervals; an interval's low end is clipped at 0 (the errors
    and regrets are non-negative; a t interval of a few episodes may reach below)."""
    xs = table[x].to_numpy(float) + dodge
    mean = table["mean"].to_numpy(float)
    low = np.clip(np.where(np.isfinite(table["low"]), table["low"], mean), 0, None)
    high = np.where(np.isfinite(table["high"]), table["high"], mean)
    ax.errorbar(
        xs,
        mean,
        yerr=np.clip(np.vstack([mean - low, high - mean]), 0, None),
        color=color,
        linestyle=style,
        marker="o",
        markersize=3.5,
        linewidth=1.3,
    )


def _style_legend(ax, styles: dict[str, LineStyleType], loc: str = "lower right") -> None:
    from matplotlib.lines import Line2D

    ax.legend(
        handles=[
            Line2D([], [], color="#555555", linestyle=style, marker="o", markersize=3, label=label)
            for label, style in styles.items()
        ],
        fontsize=7,
        frameon=False,
        loc=loc,
    )


def _lemma1_panel(ax, rows: pd.DataFrame, delta: float, cells: int, columns, title: str) -> None:
    strategies = _strategies(rows)
    for k, probing in enumerate(strategies):
        dodge = (k - (len(strategies) - 1) / 2) * 0.08
        for column, (_, style) in columns.items():
            table = interval_by(rows[rows["probing"] == probing], column)
            _band(ax, table, "n", method_color(PROBING_ORDER[probing][1]), style, dodge)
    n = np.arange(1, rows["n"].max() + 1)
    ax.plot(n, hoeffding_radius(n, delta, cells), color="#222222", linewidth=1.2)
    ax.plot(n, hoeffding_radius(n, delta), color="#777777", linewidth=1.0, linestyle="--")
    ax.set_yscale("symlog", linthresh=0.01, linscale=0.5)
    ax.set_ylim(0, 3)
    ax.set_xticks(n)
    ax.set_xlabel("probe count n_m of the cell [-]")
    ax.set_ylabel("absolute error [0-1]")
    ax.set_title(title, loc="left")
    _style_legend(ax, {what: style for what, style in columns.values()})


def _lemma2_panel(ax, rows: pd.DataFrame) -> float | None:
    """Cumulative regret per probing strategy, UCB1's explicit bound, Lemma 2's rate scaled
    by a fitted constant and the oracle's ceiling (means over the UCB episodes).

    Returns
    -------
    float or None
        The rate's constant, fitted by least squares to the UCB episodes' mean regret over
        the decisions where the rate is positive; ``None`` where it is nowhere positive
        (fewer than K_c + 1 occupied cells) and the rate is not drawn.
    """
    strategies = _strategies(rows)
    for k, probing in enumerate(strategies):
        table = interval_by(rows[rows["probing"] == probing], "cumulative", by="t")
        _band(
            ax,
            table,
            "t",
            method_color(PROBING_ORDER[probing][1]),
            dodge=(k - (len(strategies) - 1) / 2) * 0.06,
        )
    ucb = rows[rows["probing"] == "ucb"] if "ucb" in set(rows["probing"]) else rows
    means = ucb.groupby("t")[["bound_auer", "bound_log", "oracle_cumulative", "cumulative"]].mean()
    ax.plot(means.index, means["bound_auer"], color="#222222", linestyle=":", linewidth=1.1)
    # Lemma 2's O(sum ln t / Delta_m) is a rate, not a bound: its constant is unknown, and
    # at t = 1 (ln 1 = 0) it is 0 whatever the regret. Scaled by the constant that fits the
    # UCB regret best, it shows the growth the lemma predicts; drawn where it is > 0.
    rate = means["bound_log"]
    positive = rate > 0
    constant = None
    if positive.any():
        constant = float(
            (rate[positive] * means["cumulative"][positive]).sum() / (rate[positive] ** 2).sum()
        )
        ax.plot(
            rate.index[positive],
            constant * rate[positive],
            color="#222222",
            linestyle="-.",
            linewidth=1.1,
        )
    ax.plot(means.index, means["oracle_cumulative"], color="#999999", linewidth=1.1)
    ax.set_yscale("symlog", linthresh=1.0, linscale=0.5)
    ax.set_ylim(bottom=0)
    ax.set_xticks(sorted(rows["t"].unique()))
    ax.set_xlabel("decision t [-]")
    ax.set_ylabel("cumulative regret R_t [badness]")
    ax.set_title("(c) Lemma 2: probing regret vs the top-K_c oracle", loc="left")
    return constant


def _theorem1_panel(ax, rows: pd.DataFrame) -> None:
    from ..evaluation.theory import seed_episode_interval

    for belief, (label, color) in READINGS.items():
        part = rows[rows["belief"] == belief]
        if part.empty:
            continue
        ci = seed_episode_interval(part, "coverage_gap")
        interval = "" if not np.isfinite(ci.low) else f" [{ci.low:+.1f}, {ci.high:+.1f}]"
        ax.scatter(
            part["distance"],
            part["coverage_gap"],
            s=10,
            color=color,
            alpha=0.75,
            linewidths=0,
            label=f"{label}:\nmean {ci.mean:+.1f} pp{interval}",
        )
    ax.axhline(0, color="#555555", linewidth=0.8)
    ax.set_xscale("symlog", linthresh=0.01, linscale=0.5)
    ax.set_xlim(left=0)
    ax.set_xlabel("‖B − B̂‖₁,w (user-density weights), mean over t [0-1]")
    ax.set_ylabel("coverage gap, ideal − estimated [pp]")
    ax.set_title("(d) Theorem 1: same policy, ideal vs estimated belief", loc="left")
    ax.legend(fontsize=7, frameon=False, loc="best", markerscale=1.5)


def _legend(fig, strategies: list[str], delta: float, constant: float | None) -> None:
    from matplotlib.lines import Line2D

    from .style import title_legend

    handles = [
        Line2D(
            [],
            [],
            color=method_color(PROBING_ORDER[p][1]),
            marker="o",
            markersize=4,
            label=f"{PROBING_ORDER[p][0]} probing",
        )
        for p in strategies
    ]
    handles += [
        Line2D([], [], color="#222222", label=f"Lemma 1 bound (union over cells, δ = {delta:g})"),
        Line2D([], [], color="#777777", linestyle="--", label="one cell's Hoeffding radius"),
        Line2D([], [], color="#222222", linestyle=":", label="Lemma 2: UCB1 bound (Auer et al.)"),
    ]
    if constant is not None:
        handles.append(
            Line2D(
                [],
                [],
                color="#222222",
                linestyle="-.",
                label=f"Lemma 2's rate {constant:.2g} Σ ln t / Δ_m (fitted, not a bound)",
            )
        )
    handles.append(Line2D([], [], color="#999999", label="oracle's own Σ μ (regret ceiling)"))
    title_legend(fig, handles, "The paper's theory measured on rollouts", ncol=3)


@styled
def draw_theory(
    artifacts: Path,
    source: Path | None = None,
    delta: float | None = None,
    cells: int | None = None,
) -> Figure:
    """Four panels from the theory study's tables: (a) Lemma 1's |q_m - mu_m| (solid) and
    its error at the cell's probes (dotted) against n_m, per probing strategy (mean over
    episodes with its 95 % t interval, ``lemma1.parquet``, the estimated belief), beside
    the lemma's bound and one cell's Hoeffding radius; (b) the belief channels' outage
    (solid) and deficiency (dotted) errors likewise; (c) the cumulative probing regret
    against the top-K_c oracle (``lemma2.parquet``) beside UCB1's explicit bound (Auer et
    al.), Lemma 2's rate ``sum ln t / Delta_m`` times the constant fitted to the UCB regret
    (labelled a fit: the rate has no constant and is 0 at t = 1) and the oracle's own
    ceiling (their means over the UCB episodes); (d) Theorem 1's coverage gap per
    episode (ideal minus estimated belief, ``theorem1.parquet``) against the estimated
    belief's weighted error, one colour per ideal-belief reading of :data:`READINGS`.

    Parameters
    ----------
    source
        The study's tables (default ``<artifacts>/eval/theory``).
    delta, cells
        The bounds' delta and N_g^2; by default the parameters the study's manifest records
        (``theory.delta``, ``probing.grid_size``; else
        :data:`~sparsepilot.evaluation.theory.DELTA` and 100).
    """
    source = Path(source) if source else ArtifactLayout(artifacts).eval("theory")
    frames = _read(source)
    read = read_manifest(source)["params"] if (source / MANIFEST).is_file() else {}
    delta = read.get("theory", {}).get("delta", DELTA) if delta is None else delta
    cells = read.get("probing", {}).get("grid_size", 10) ** 2 if cells is None else cells
    lemma1 = frames["lemma1"]
    lemma1 = lemma1[lemma1["belief"] == "estimated"]
    fig, axes = new_figure(2, 2, (9.0, 7.6))
    _lemma1_panel(
        axes[0, 0],
        lemma1,
        delta,
        cells,
        {"err_q": ("|q − μ(t)|", "-"), "err_q_probed": ("|q − μ at its probes|", ":")},
        "(a) Lemma 1: running score q_m",
    )
    _lemma1_panel(
        axes[0, 1],
        lemma1,
        delta,
        cells,
        {"err_outage": ("|ô − o(t)|", "-"), "err_deficiency": ("|d̂ − d(t)|", ":")},
        "(b) Lemma 1 on the belief channels",
    )
    lemma2 = frames["lemma2"]
    constant = _lemma2_panel(axes[1, 0], lemma2[lemma2["belief"] == "estimated"])
    _theorem1_panel(axes[1, 1], frames["theorem1"])
    _legend(fig, _strategies(lemma1), delta, constant)
    seeds = sorted(lemma1["train_seed"].unique())
    episodes = lemma1.groupby("train_seed")["seed"].nunique().max()
    add_note(
        fig,
        f"(a-c) Mean over episodes with 95 % t intervals ({episodes} episodes per "
        f"training seed, seeds {', '.join(map(str, seeds))}); errors are against "
        f"the cell's true values over all its users at that decision; axes "
        f"logarithmic above 0.01 (a, b) and 1 (c), linear below. (c) Bound, rate and "
        f"ceiling at the episode's mean μ_m, UCB episodes; Auer et al.'s bound is UCB1's "
        f"for one cell per decision and fixed μ_m; the lemma's rate is O(·) without its "
        f"constant, 0 at t = 1 (ln 1 = 0): drawn where positive, times the constant "
        f"that fits the UCB regret in least squares. (d) One point per "
        f"episode and training seed, the distance measured in the estimated run; "
        f"intervals crossed over seeds and episodes.",
    )
    return fig


@styled
def make_theory(
    artifacts: Path,
    out_dir: Path,
    source: Path | None = None,
    delta: float | None = None,
    cells: int | None = None,
) -> list[Path]:
    """Write :func:`draw_theory`'s figure (the parameters are its).

    Returns
    -------
    list of Path
        ``<out_dir>/theory.pdf`` and ``.png``.
    """
    return savefig(draw_theory(artifacts, source, delta, cells), out_dir, "theory")
