"""Training curves: UCB against random probing, in the training city (SPEC 7)."""

from __future__ import annotations

from contextlib import suppress
from pathlib import Path

import pandas as pd
from matplotlib.axes import Axes
from matplotlib.ticker import EngFormatter, FuncFormatter

from ..artifacts import read_manifest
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

__all__ = ["make_training", "TRAINED", "WINDOW"]

#: trained method -> how it probes
TRAINED = {"sparsepilot": "UCB probing", "sparsepilot-random": "random probing"}
#: Moving-average window [episodes, or logged updates for the losses].
WINDOW = 20


def _curves(artifacts: Path, method: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    folder = Path(artifacts) / "models" / method
    frames = []
    for name, columns in (("episodes.csv", ["step", "episode_reward"]),
                          ("updates.csv", ["step", "actor_loss", "critic_loss"])):
        path = folder / name
        if not path.is_file():
            raise ArtifactError(f"no training curve at {str(path)!r}: run 'sparsepilot train "
                                f"--method {method}' first.")
        frame = pd.read_csv(path)
        missing = [c for c in columns if c not in frame.columns]
        if missing:
            raise ArtifactError(f"{str(path)!r} lacks the column(s) {', '.join(missing)}: run "
                                f"'sparsepilot train --method {method}' again.")
        frames.append(frame.sort_values("step"))
    return frames[0], frames[1]


def _smoothed(ax: Axes, x: pd.Series, y: pd.Series, color: str) -> None:
    """Raw values faint, their moving average over :data:`WINDOW` solid, and a band of
    ± the std within the window (the spread the average hides)."""
    rolling = y.rolling(WINDOW, min_periods=1)
    mean, std = rolling.mean(), rolling.std().fillna(0.0)
    ax.plot(x, y, color=color, alpha=0.25, linewidth=0.6)
    ax.fill_between(x, mean - std, mean + std, color=color, alpha=0.15, linewidth=0)
    ax.plot(x, mean, color=color, linewidth=1.6)


def _training_city(artifacts: Path) -> str:
    """``" in Raleigh"``: where the models were trained, from their manifests ("" if
    they do not say)."""
    cities = []
    for method in TRAINED:
        with suppress(SparsePilotError, OSError, KeyError, TypeError):
            cities.append(read_manifest(Path(artifacts) / "models" / method)["inputs"]["city"])
    cities = list(dict.fromkeys(cities))
    return " in " + " / ".join(city_label(c) for c in cities) if cities else ""


@styled
def make_training(artifacts: Path, out_dir: Path) -> list[Path]:
    """Episode reward, actor loss and critic loss against environment steps for SparsePilot
    with UCB probing and with random probing.

    Returns
    -------
    list of Path
        ``<out_dir>/training.pdf`` and ``.png``.
    """
    curves = {method: _curves(artifacts, method) for method in TRAINED}
    fig, axes = new_figure(1, 3, (10.0, 3.3))
    counts = []
    for method, (episodes, updates) in curves.items():
        color = method_color(method)
        _smoothed(axes[0, 0], episodes["step"], episodes["episode_reward"], color)
        for ax, column in zip(axes[0, 1:], ("actor_loss", "critic_loss")):
            if not updates.empty:
                _smoothed(ax, updates["step"], updates[column], color)
        counts.append(f"{len(episodes)} episodes ({method_label(method)})")
    for ax, title in zip(axes.flat, ("episode reward [-]", "actor loss [-]",
                                     "critic loss [-]")):
        ax.set_ylabel(title)
        ax.set_xlabel("environment steps")
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))  # 5k, 10k: no offset text
    # The critic's TD error falls by orders of magnitude: only a log axis shows its tail.
    critic = pd.concat([u["critic_loss"] for _, u in curves.values()])
    if len(critic) and (critic > 0).all():
        axes[0, 2].set_yscale("log")
        # 0.5, 2 rather than 5x10^-1, 2x10^0; of the minor ticks only 2s and 5s are named.
        axes[0, 2].yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axes[0, 2].yaxis.set_minor_formatter(FuncFormatter(
            lambda v, _: f"{v:g}" if f"{v:.0e}"[0] in "25" else ""))
    method_legend(fig, list(curves), f"Training{_training_city(artifacts)}: UCB against random "
                                     f"probing", lines=True,
                  labels=[f"{method_label(m)} ({how})" for m, how in TRAINED.items()])
    add_note(fig, f"Solid: moving average over {WINDOW} episodes (losses: {WINDOW} logged "
                  f"updates); band: ± std within the window; faint: raw values. "
                  f"{', '.join(counts)}.")
    return savefig(fig, out_dir, "training")
