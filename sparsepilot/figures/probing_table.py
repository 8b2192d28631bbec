"""The probing ablation's table, copied from the eval stage (SPEC 7)."""

from __future__ import annotations

from pathlib import Path

from ..errors import ArtifactError
from .style import atomic_write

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
    source = Path(artifacts) / "eval" / "probing"
    missing = [source / f"tables.{ext}" for ext in ("md", "tex")
               if not (source / f"tables.{ext}").is_file()]
    if missing:
        raise ArtifactError(f"no probing table at {str(missing[0])!r}: run 'sparsepilot eval "
                            f"--study probing' first.")
    return [atomic_write(Path(out_dir) / f"probing_table.{ext}",
                         lambda fh, ext=ext: fh.write((source / f"tables.{ext}").read_bytes()))
            for ext in ("md", "tex")]
