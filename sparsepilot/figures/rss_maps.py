"""RSS maps: one scene's dense best RSS under the initial and the methods' final deployments.

The deployments come from the cross-city episode logs; the maps are rebuilt from the radio
map cache exactly as the environment serves them (UAV positions snapped to the lattice), so
the drawn map is the one the users' coverage was computed on.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..artifacts import ArtifactLayout, eval_command, run_first
from ..config import Params, load_params
from ..errors import ArtifactError
from ..evaluation.metrics import NO_SEED
from ..logs import read_log
from ..methods import METHODS
from ..propagation.cache import RadioMapCache
from ..propagation.factory import bs_transmitters, grid_for, solver_for, uav_provider
from ..propagation.geometry import geometry_from_scene
from ..scene.export import read_scene
from .style import add_note, city_label, method_label, new_figure, savefig, styled, title_legend

__all__ = ["make_rss_maps", "draw_rss_maps", "Deployment", "SHOWN_METHODS", "PREFERRED_CITY"]

#: The methods whose final deployment is drawn; the figure needs their logs. Static's final
#: deployment is the initial one (it never moves), drawn once as the first panel.
SHOWN_METHODS = ("greedy", "sparsepilot")
PREFERRED_CITY = "raleigh"
#: Shared colour scale of every panel [dBm].
SCALE_DBM = (-140.0, -40.0)
_COVERED, _UNCOVERED = "#00e676", "#40c4ff"


@dataclass(frozen=True)
class Deployment:
    """One panel: UAV positions [M, 3] [m], each user's best RSS [dBm] and the coverage."""

    title: str
    uavs: np.ndarray
    user_rss_dbm: np.ndarray
    coverage: float


def _logs(layout: ArtifactLayout) -> tuple[str, dict[str, tuple[int, Path]]]:
    """The city drawn (Raleigh, else the first with a cross-city log) and, per shown method,
    its training seed (``NO_SEED`` for a baseline) and its cross-city log: a baseline's
    ``<city>__<method>__default.mcap``, a learned method's of its lowest training seed,
    ``<city>__<method>__default__seed-<s>.mcap``.

    Raises
    ------
    ArtifactError
        If the city lacks the log of a shown method, naming the log and the command.
    """
    found: dict[str, dict[str, tuple[int, Path]]] = {}
    patterns = ["*__default.mcap", "*__default__seed-*.mcap"]
    for path in layout.require_logs("cross-city", patterns):
        city, method, _, *seed = path.stem.split("__")
        rank = int(seed[0].removeprefix("seed-")) if seed else NO_SEED
        if method not in found.setdefault(city, {}) or rank < found[city][method][0]:
            found[city][method] = (rank, path)
    city = PREFERRED_CITY if PREFERRED_CITY in found else next(iter(found))
    missing = [m for m in SHOWN_METHODS if m not in found[city]]
    if missing:
        names = [
            f"{city}__{m}__default{'__seed-<s>' if METHODS[m].learned else ''}.mcap"
            for m in missing
        ]
        raise run_first(
            f"no cross-city log {' or '.join(names)} in {layout.logs('cross-city')} (the "
            f"RSS maps draw {', '.join(method_label(m) for m in SHOWN_METHODS)})",
            eval_command("cross-city"),
        )
    return city, {m: found[city][m] for m in SHOWN_METHODS}  # panel order


def _deployments(
    logs: dict[str, tuple[int, Path]], seed: int | None
) -> tuple[int, float, np.ndarray, list[Deployment]]:
    """The episode seed, threshold [dBm], users [N_u, 2] [m] and the panels: the initial
    deployment, then each method's final one (a learned method's titled with its training
    seed), all from the same episode seed (same users, same start)."""
    records, threshold = {}, None
    for method, (_, path) in logs.items():
        log = read_log(path)
        threshold = float(log.run["threshold_dbm"])
        records[method] = {int(r.seed): r for r, _ in log.episodes}
    common = sorted(set.intersection(*(set(r) for r in records.values())))
    if seed is None and common:
        seed = common[0]
    if seed not in common:
        raise ArtifactError(
            f"no episode of seed {seed} in every log of "
            f"{', '.join(str(p) for _, p in logs.values())}; seeds in all: "
            f"{common or 'none'}."
        )
    assert threshold is not None  # require_logs found a log; each records its threshold
    first = records[next(iter(records))][seed]
    panels = [
        Deployment(
            "initial deployment (Static's throughout)",
            first.initial_uavs,
            first.initial_best_rss_dbm,
            first.initial_coverage,
        )
    ]
    for method, by_seed in records.items():
        train_seed = logs[method][0]
        trained = "" if train_seed == NO_SEED else f" (training seed {train_seed})"
        final = by_seed[seed].steps[-1]
        panels.append(
            Deployment(
                f"{method_label(method)}{trained} after T = {final.t}",
                final.uavs,
                final.best_rss_dbm,
                final.coverage,
            )
        )
    return seed, threshold, first.users, panels


def _best_rss(provider, bs_maps, uavs: np.ndarray) -> np.ndarray:
    """Best RSS [dBm] per map cell over the UAVs' and the BSs' maps; NaN where no ray of
    any transmitter arrives."""
    maps = [provider.map_at(p) for p in uavs] + list(bs_maps)
    best = np.max([np.where(m.reached, m.rss_dbm, -np.inf) for m in maps], axis=0)
    return np.where(np.isfinite(best), best, np.nan)


@styled
def draw_rss_maps(artifacts: Path, params: Params | None = None, seed: int | None = None) -> Figure:
    """Dense best-RSS maps [dBm] of one city (Raleigh, else the first with a cross-city log)
    under the initial deployment (Static's, which never moves) and the final deployments of
    Greedy and SparsePilot (:data:`SHOWN_METHODS`; SparsePilot's from the log of its lowest
    training seed, named in its title), for one episode: the episode
    logs of ``logs/cross-city/`` give the UAVs, the users, each user's best RSS (covered
    users as dots, the others as crosses) and the coverage in each panel's title; the maps
    are the radio-map cache's (``radiomaps/<city>/``), the best over the UAVs' and the
    base stations' maps, grey where no ray arrives.

    Parameters
    ----------
    params
        The radio parameters the logs were made with (default: ``load_params()``).
    seed
        The episode (default: the first seed every log holds).

    Raises
    ------
    ArtifactError
        If a shown method's log, the scene or its radio-map cache is missing (naming the
        command that makes it), or the episode ``seed`` is not in every log.
    """
    layout = ArtifactLayout(artifacts)
    params = params or load_params()
    radio = params.radio
    city, logs = _logs(layout)
    seed, threshold, users, panels = _deployments(logs, seed)
    scene = read_scene(layout.require_scene(city))
    bs_dir, uav_dir = layout.require_radiomaps(city), layout.uav_maps(city)
    geometry, grid = geometry_from_scene(scene), grid_for(scene.half_size_m, radio)
    solver = solver_for("embree", radio, radio.fidelity)
    bs_maps = [
        RadioMapCache(bs_dir).get(solver, geometry, tx, grid, seed=0)
        for tx in bs_transmitters(scene, radio)
    ]
    provider = uav_provider(geometry, grid, radio, radio.fidelity, RadioMapCache(uav_dir))

    h = scene.half_size_m
    outlines = [np.asarray(p.exterior.coords)[:, :2] for p in scene.footprints.polygons()]
    fig, axes = new_figure(1, len(panels), (2.9 * len(panels) + 1.0, 3.9), sharex=True, sharey=True)
    for ax, panel in zip(axes.flat, panels):
        ax.set_facecolor("#d9d9d9")
        image = ax.imshow(
            _best_rss(provider, bs_maps, panel.uavs),
            origin="lower",
            extent=(-h, h, -h, h),
            cmap="inferno",
            vmin=SCALE_DBM[0],
            vmax=SCALE_DBM[1],
            interpolation="nearest",
        )
        ax.add_collection(
            PolyCollection(
                outlines, facecolors="none", edgecolors="white", linewidths=0.35, alpha=0.7
            )
        )
        covered = panel.user_rss_dbm >= threshold
        ax.scatter(
            *users[covered].T, s=7, color=_COVERED, edgecolors="black", linewidths=0.3, zorder=3
        )
        ax.scatter(*users[~covered].T, s=9, color=_UNCOVERED, marker="x", linewidths=0.8, zorder=3)
        # Unclipped: a UAV at the region's edge (the depot) stays visible.
        ax.scatter(
            panel.uavs[:, 0],
            panel.uavs[:, 1],
            s=45,
            marker="^",
            color="white",
            edgecolors="black",
            linewidths=0.8,
            zorder=4,
            clip_on=False,
        )
        ax.set_title(f"{panel.title}\ncoverage {100 * panel.coverage:.1f} %")
        ax.set_xlabel("east [m]")
        ax.set_xlim(-h, h)
        ax.set_ylim(-h, h)
        ax.set_aspect("equal")
        ax.grid(False)
    axes[0, 0].set_ylabel("north [m]")
    bar = fig.colorbar(image, ax=list(axes.flat), shrink=0.85, pad=0.02)
    bar.set_label("best RSS [dBm]")
    bar.ax.axhline(threshold, color="white", linewidth=1.2)
    handles = [
        Line2D(
            [], [], marker="^", linestyle="", color="white", markeredgecolor="black", label="UAV"
        ),
        Line2D(
            [],
            [],
            marker="o",
            linestyle="",
            color=_COVERED,
            markeredgecolor="black",
            markersize=4,
            label=f"covered user (≥ {threshold:g} dBm)",
        ),
        Line2D([], [], marker="x", linestyle="", color=_UNCOVERED, label="uncovered user"),
    ]
    detail = (
        f"{radio.samples_per_tx:,} samples per transmitter"
        if radio.fidelity == "paper"
        else "converged maps"
    )
    title_legend(
        fig,
        handles,
        f"{city_label(city)}: best RSS over UAVs and base stations "
        f"({radio.fidelity} fidelity, {detail})",
        ncol=3,
    )
    add_note(
        fig,
        f"One episode (seed {seed}) of the cross-city logs; the same users and start "
        f"for every method. Grey: no ray reaches the cell. White line on the colour "
        f"bar: the coverage threshold.",
    )
    return fig


@styled
def make_rss_maps(
    artifacts: Path, out_dir: Path, params: Params | None = None, seed: int | None = None
) -> list[Path]:
    """Write :func:`draw_rss_maps`'s figure (the parameters are its).

    Returns
    -------
    list of Path
        ``<out_dir>/rss_maps.pdf`` and ``.png``.
    """
    return savefig(draw_rss_maps(artifacts, params, seed), out_dir, "rss_maps")
