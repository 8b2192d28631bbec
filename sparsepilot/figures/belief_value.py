"""What the belief is worth per configuration (issue 15, section 4).

Reads ``artifacts/eval/belief-value-summary/values.csv`` (``benchmarks/belief_value.py
--summarise``), never runs an episode.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..artifacts import ArtifactLayout, eval_command, run_first
from .style import add_note, method_color, new_figure, savefig, styled

__all__ = ["make_belief_value"]

#: contrast reference -> (legend label, colour of the method)
_REFERENCES = {"sparsepilot-noinfo": ("against the policy trained without reports",
                                      "sparsepilot"),
               "sparsepilot-blind": ("against its own policy given no reports",
                                     "sparsepilot-blind")}


@styled
def make_belief_value(artifacts: Path, out_dir: Path) -> list[Path]:
    """One row per configuration: SparsePilot's coverage minus each no-information
    twin's [pp], paired by episode and training seed, with its 95 % crossed interval.

    Returns
    -------
    list of Path
        ``<out_dir>/belief_value.pdf`` and ``.png``.
    """
    path = ArtifactLayout(artifacts).eval("belief-value-summary") / "values.csv"
    if not path.is_file():
        raise run_first(f"no belief-value table at {path}", eval_command("belief-value-summary"))
    values = pd.read_csv(path)
    configs = list(dict.fromkeys(values["config"]))
    fig, axes = new_figure(1, 1, (6.4, 1.2 + 0.55 * len(configs)))
    ax = axes[0, 0]
    offsets = np.linspace(-0.15, 0.15, len(_REFERENCES))
    for offset, (reference, (label, colour)) in zip(offsets, _REFERENCES.items()):
        rows = values[values["reference"] == reference].set_index("config").reindex(configs)
        y = np.arange(len(configs)) + offset
        ax.errorbar(rows["mean_pp"], y, xerr=[rows["mean_pp"] - rows["low_pp"],
                                              rows["high_pp"] - rows["mean_pp"]],
                    fmt="o", color=method_color(colour), capsize=3, label=label)
    ax.axvline(0.0, color="#444444", linewidth=0.8)
    ax.set_yticks(range(len(configs)), [c.replace("-", " ") for c in configs])
    ax.invert_yaxis()
    ax.set_xlabel("SparsePilot's coverage minus the twin's [pp]")
    ax.legend(loc="best", fontsize=7.5)
    per = values.iloc[0]
    add_note(fig, f"Paired by episode and training seed ({int(per['seeds'])} seeds x "
                  f"{int(per['episodes'])} episodes per configuration); bars: 95 % intervals "
                  f"of the crossed seeds x episodes design. Right of zero, the belief pays.")
    return savefig(fig, out_dir, "belief_value")
