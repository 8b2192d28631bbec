"""Heat map of a radio map, buildings drawn, colour bar in dBm."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .radiomap import RadioMap

__all__ = ["write_radio_map_png", "write_comparison_png"]


def write_radio_map_png(radio_map: RadioMap, scene, path: Path, threshold_dbm: float) -> None:
    """PNG of ``radio_map.rss_dbm`` over the region, footprints outlined, tx marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    path.parent.mkdir(parents=True, exist_ok=True)
    h = radio_map.grid.half_size_m
    rss = np.where(radio_map.reached, radio_map.rss_dbm, np.nan)
    fig, ax = plt.subplots(figsize=(7.4, 6.4), dpi=110)
    ax.set_facecolor("#d9d9d9")
    low, high = radio_map.rss_clip_dbm
    image = ax.imshow(
        rss,
        origin="lower",
        extent=(-h, h, -h, h),
        cmap="inferno",
        vmin=max(low, -140.0),
        vmax=min(high, -40.0),
        interpolation="nearest",
    )
    outlines = [np.asarray(p.exterior.coords)[:, :2] for p in scene.footprints.polygons()]
    ax.add_collection(
        PolyCollection(outlines, facecolors="none", edgecolors="#4fc3f7", linewidths=0.3)
    )
    x, y, z = radio_map.transmitter.position
    ax.plot(x, y, marker="^", markersize=10, color="#00e676", markeredgecolor="black")
    bar = fig.colorbar(image, ax=ax, shrink=0.85)
    bar.set_label("RSS [dBm] (grey: no ray)")
    bar.ax.axhline(threshold_dbm, color="white", linewidth=1.2)
    meta = radio_map.metadata
    detail = (
        f"{meta['samples_per_tx']:,} samples, seed {meta['seed']}"
        if meta["fidelity"] == "paper"
        else "exact paths at cell centres"
    )
    ax.set_title(
        f"{scene.name}: {radio_map.transmitter.kind} at ({x:.0f}, {y:.0f}, {z:.0f}) m, "
        f"{meta['fidelity']} ({detail})\ncoverage >= {threshold_dbm:g} dBm: "
        f"{radio_map.coverage_share(threshold_dbm):.1%} of outdoor cells",
        fontsize=9,
    )
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_xlim(-h, h)
    ax.set_ylim(-h, h)
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)


def write_comparison_png(maps: dict, scene, path: Path, threshold_dbm: float) -> None:
    """Both engines' maps per fidelity and their difference [dB], one row per fidelity."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    rows = [
        ("paper", maps["embree / paper"], maps["sionna / paper"]),
        ("converged", maps["embree / converged"], maps["reference"]),
    ]
    fig, axes = plt.subplots(2, 3, figsize=(13.5, 8.4), dpi=100)
    h = rows[0][1].grid.half_size_m
    extent = (-h, h, -h, h)
    for (label, ours, theirs), ax_row in zip(rows, axes):
        for radio_map, ax, title in (
            (ours, ax_row[0], "Embree (ours)"),
            (theirs, ax_row[1], "Sionna RT"),
        ):
            rss = np.where(radio_map.reached, radio_map.rss_dbm, np.nan)
            ax.set_facecolor("#d9d9d9")
            image = ax.imshow(
                rss,
                origin="lower",
                extent=extent,
                cmap="inferno",
                vmin=-140,
                vmax=-40,
                interpolation="nearest",
            )
            meta = radio_map.metadata
            detail = (
                f"{meta.get('samples_per_tx', 0):,} samples"
                if label == "paper" or meta.get("fidelity") == "reference"
                else "exact paths"
            )
            if meta.get("fidelity") == "reference":
                detail = f"mean of {meta['seeds']} x {meta['samples_per_tx']:,} samples"
            ax.set_title(
                f"{label}: {title}\n{detail}\ncoverage "
                f"{radio_map.coverage_share(threshold_dbm):.1%}",
                fontsize=9,
            )
            fig.colorbar(image, ax=ax, shrink=0.8).set_label("RSS [dBm]")
        both = ours.reached & theirs.reached
        diff = np.where(both, ours.path_gain_db - theirs.path_gain_db, np.nan)
        ax_row[2].set_facecolor("#d9d9d9")
        image = ax_row[2].imshow(
            diff,
            origin="lower",
            extent=extent,
            cmap="RdBu_r",
            vmin=-10,
            vmax=10,
            interpolation="nearest",
        )
        ax_row[2].set_title(
            f"{label}: ours - Sionna [dB]\nmedian |d| "
            f"{np.nanmedian(np.abs(diff)):.2f} dB\nover cells both reach",
            fontsize=9,
        )
        fig.colorbar(image, ax=ax_row[2], shrink=0.8).set_label("difference [dB]")
        for ax in ax_row:
            ax.set_xlabel("east [m]")
            ax.set_ylabel("north [m]")
    x, y, z = rows[0][1].transmitter.position
    fig.suptitle(f"{scene.name}: UAV at ({x:.0f}, {y:.0f}, {z:.0f}) m; grey: no ray", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)
