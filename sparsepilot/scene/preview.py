"""Top-down preview of a scene: footprints coloured by height, BS sites marked."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .build import Scene

__all__ = ["write_preview"]


def write_preview(scene: Scene, path: Path) -> None:
    """Write the preview PNG (deterministic bytes: no timestamp or version in metadata)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import patheffects
    from matplotlib.collections import PatchCollection
    from matplotlib.colors import Normalize
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    parts = scene.footprints.parts.sort_values("height_m")  # tall parts drawn on top
    patches = []
    for polygon in parts["footprint"]:
        rings = [np.asarray(polygon.exterior.coords)] + [
            np.asarray(r.coords) for r in polygon.interiors
        ]
        vertices = np.concatenate(rings)[:, :2]
        codes = np.concatenate(
            [
                [MplPath.MOVETO] + [MplPath.LINETO] * (len(r) - 2) + [MplPath.CLOSEPOLY]
                for r in rings
            ]
        )
        patches.append(PathPatch(MplPath(vertices, codes)))
    heights = parts["height_m"].to_numpy()
    norm = Normalize(0, max(float(np.percentile(heights, 99)), 10.0))
    collection = PatchCollection(patches, cmap="viridis", norm=norm, linewidths=0)
    collection.set_array(heights)

    fig, ax = plt.subplots(figsize=(7.2, 6.4), dpi=110)
    h = scene.half_size_m
    ax.add_patch(
        plt.Rectangle(
            (-h, -h),
            2 * h,
            2 * h,
            fill=True,
            facecolor="#f2efe9",
            edgecolor="0.3",
            linewidth=0.8,
            zorder=0,
        )
    )
    ax.add_collection(collection)
    for bs in scene.base_stations:
        ax.plot(
            bs.x_m,
            bs.y_m,
            marker="^",
            markersize=11,
            color="#d62728",
            markeredgecolor="white",
            zorder=3,
        )
        ax.annotate(
            f"{bs.name} ({bs.z_m:.0f} m)",
            (bs.x_m, bs.y_m),
            xytext=(6, 6),
            textcoords="offset points",
            fontsize=8,
            color="#d62728",
            zorder=3,
            fontweight="bold",
            path_effects=[patheffects.withStroke(linewidth=2.5, foreground="white")],
        )
    bar = fig.colorbar(collection, ax=ax, shrink=0.85, extend="max")
    bar.set_label("building height [m]")
    ax.set_xlim(-h * 1.02, h * 1.02)
    ax.set_ylim(-h * 1.02, h * 1.02)
    ax.set_aspect("equal")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    f = scene.features
    ax.set_title(
        f"{scene.place.display_name}: {scene.footprints.n_buildings} buildings, "
        f"built-up {f['built_up_ratio']:.1%}\n"
        f"({scene.place.center[0]:.4f}, {scene.place.center[1]:.4f}), "
        f"source: {scene.source['kind']}",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, format="png", metadata={"Software": None})
    plt.close(fig)
