"""Training curves: UCB against random probing, in the training city (the paper's Sec. V-A), each
training seed and their mean."""

from __future__ import annotations

from contextlib import suppress
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import EngFormatter, FuncFormatter

from ..artifacts import ArtifactLayout, read_manifest, train_command
from ..errors import ArtifactError, SparsePilotError
from .style import (
    add_note,
    city_label,
    method_color,
    method_label,
    method_legend,
    new_figure,
    savefig,
    styled,
)

__all__ = ["make_training", "draw_training", "TRAINED", "WINDOW"]

#: trained method -> how it probes
TRAINED = {"sparsepilot": "UCB probing", "sparsepilot-random": "random probing"}
#: Moving-average window [episodes, or logged updates for the losses].
WINDOW = 20


def _curves(layout: ArtifactLayout, method: str, seed: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    """One seed's episode returns and losses."""
    frames = []
    for path, columns in zip(
        layout.require_training_curves(method, seed),
        (["step", "episode_reward"], ["step", "actor_loss", "critic_loss"]),
    ):
        frame = pd.read_csv(path)
        missing = [c for c in columns if c not in frame.columns]
        if missing:
            raise ArtifactError(
                f"{str(path)!r} lacks the column(s) {', '.join(missing)}: run "
                f"'{train_command(method, seed)}' again."
            )
        frames.append(frame.sort_values("step"))
    return frames[0], frames[1]


def _smooth(y: pd.Series) -> pd.Series:
    return y.rolling(WINDOW, min_periods=1).mean()


def _seed_curves(ax: Axes, curves: list[tuple[pd.Series, pd.Series]], color: str) -> None:
    """Each seed's moving average over :data:`WINDOW` thin, and their mean over seeds
    (each seed's average interpolated onto common steps) solid."""
    grid = np.linspace(max(x.iloc[0] for x, _ in curves), min(x.iloc[-1] for x, _ in curves), 200)
    for x, y in curves:
        ax.plot(x, _smooth(y), color=color, alpha=0.35, linewidth=0.7)
    mean = np.mean([np.interp(grid, x, _smooth(y)) for x, y in curves], axis=0)
    ax.plot(grid, mean, color=color, linewidth=1.8)


def _training_city(artifacts: Path) -> str:
    """``" in Raleigh"``: where the models were trained, from their manifests ("" if
    they do not say)."""
    layout = ArtifactLayout(artifacts)
    cities = []
    for method in TRAINED:
        for seed in layout.model_seeds(method):
            with suppress(SparsePilotError, OSError, KeyError, TypeError):
                cities.append(read_manifest(layout.model(method, seed))["inputs"]["city"])
    cities = list(dict.fromkeys(cities))
    return " in " + " / ".join(city_label(c) for c in cities) if cities else ""


@styled
def draw_training(artifacts: Path) -> Figure:
    """Episode reward, actor loss and critic loss (log axis where every loss is positive)
    against environment steps, for SparsePilot with UCB probing and with random probing
    (:data:`TRAINED`), from each trained seed's ``models/<method>/seed-<k>/episodes.csv``
    and ``updates.csv``: each seed's moving average over :data:`WINDOW` rows thin, their
    mean over seeds (on 200 common steps) solid."""
    layout = ArtifactLayout(artifacts)
    curves = {
        method: [_curves(layout, method, seed) for seed in layout.require_trained(method)]
        for method in TRAINED
    }
    fig, axes = new_figure(1, 3, (10.0, 3.3))
    counts = []
    for method, seeds in curves.items():
        color = method_color(method)
        _seed_curves(axes[0, 0], [(e["step"], e["episode_reward"]) for e, _ in seeds], color)
        for ax, column in zip(axes[0, 1:], ("actor_loss", "critic_loss")):
            losses = [(u["step"], u[column]) for _, u in seeds if not u.empty]
            if losses:
                _seed_curves(ax, losses, color)
        counts.append(
            f"{len(seeds)} seed(s), {len(seeds[0][0])} episodes each ({method_label(method)})"
        )
    for ax, title in zip(axes.flat, ("episode reward [-]", "actor loss [-]", "critic loss [-]")):
        ax.set_ylabel(title)
        ax.set_xlabel("environment steps")
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))  # 5k, 10k: no offset text
    # The critic's TD error falls by orders of magnitude: only a log axis shows its tail.
    critic = pd.concat([u["critic_loss"] for seeds in curves.values() for _, u in seeds])
    if len(critic) and (critic > 0).all():
        axes[0, 2].set_yscale("log")
        # 0.5, 2 rather than 5x10^-1, 2x10^0; of the minor ticks only 2s and 5s are named.
        axes[0, 2].yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axes[0, 2].yaxis.set_minor_formatter(
            FuncFormatter(lambda v, _: f"{v:g}" if f"{v:.0e}"[0] in "25" else "")
        )
    method_legend(
        fig,
        list(curves),
        f"Training{_training_city(artifacts)}: UCB against random probing",
        lines=True,
        labels=[f"{method_label(m)} ({how})" for m, how in TRAINED.items()],
    )
    add_note(
        fig,
        f"Thin: each training seed's moving average over {WINDOW} episodes "
        f"(losses: {WINDOW} logged updates); solid: their mean over seeds. "
        f"{', '.join(counts)}.",
    )
    return fig


@styled
def make_training(artifacts: Path, out_dir: Path) -> list[Path]:
    """Write :func:`draw_training`'s figure.

    Returns
    -------
    list of Path
        ``<out_dir>/training.pdf`` and ``.png``.
    """
    return savefig(draw_training(artifacts), out_dir, "training")
