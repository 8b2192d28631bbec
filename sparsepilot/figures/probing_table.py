"""The probing ablation's table, copied from the eval stage (the paper's Sec. V-E)."""

from __future__ import annotations

from pathlib import Path

from ..artifacts import ArtifactLayout, atomic_write_bytes

__all__ = ["make_probing_table"]


def make_probing_table(artifacts: Path, out_dir: Path) -> list[Path]:
    """Copy ``eval/probing/tables.md`` and ``.tex`` to ``<out_dir>/probing_table.md|.tex``.

    The table is the eval stage's own (mean ± std across city averages); it is copied, not
    recomputed, so the paper shows exactly what ``sparsepilot eval`` wrote.

    Returns
    -------
    list of Path
        The two copies.
    """
    layout = ArtifactLayout(artifacts)
    sources = {ext: layout.require_eval("probing", f"tables.{ext}") for ext in ("md", "tex")}
    paths = []
    for ext, source in sources.items():
        path = Path(out_dir) / f"probing_table.{ext}"
        atomic_write_bytes(path, source.read_bytes())
        paths.append(path)
    return paths
