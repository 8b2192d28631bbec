"""What the belief is worth: SparsePilot's coverage against its no-information twins,
paired by episode and training seed."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import pandas as pd

from ..evaluation.metrics import paired_differences
from ..evaluation.stats import Interval, crossed_interval, verdict

__all__ = ["METHODS", "CONTRASTS", "Contrast", "contrasts"]

#: The methods each configuration evaluates, on the same paired episodes.
METHODS = ("static", "sparsepilot-blind", "sparsepilot-noinfo", "sparsepilot")
#: (label, method, reference): each contrast is method - reference in coverage.
CONTRASTS = (
    (
        "value of the belief (SparsePilot - trained without reports)",
        "sparsepilot",
        "sparsepilot-noinfo",
    ),
    ("SparsePilot - its policy given no reports", "sparsepilot", "sparsepilot-blind"),
)
#: The verdict on a contrast, from its interval's (:func:`~..evaluation.stats.verdict`).
_SAYS = {"reproduces": "pays", "within noise": "within noise", "does not reproduce": "hurts"}


@dataclass(frozen=True)
class Contrast:
    """One contrast's paired coverage difference [pp] and its 95 % crossed interval."""

    label: str
    method: str
    reference: str
    interval: Interval

    @property
    def verdict(self) -> str:
        """``pays`` where the whole interval is above zero, ``hurts`` where below, else
        ``within noise``."""
        return _SAYS[verdict(self.interval)]

    def row(self) -> dict[str, Any]:
        """The contrast as a row of ``values.csv``."""
        i = self.interval
        return {
            "contrast": self.label,
            "method": self.method,
            "reference": self.reference,
            "mean_pp": i.mean,
            "low_pp": i.low,
            "high_pp": i.high,
            "seeds": i.seeds,
            "episodes": i.episodes,
            "verdict": self.verdict,
        }


def contrasts(frame: pd.DataFrame) -> list[Contrast]:
    """Every contrast of :data:`CONTRASTS` on a configuration's episodes (coverage in %)."""
    out = []
    for label, method, reference in CONTRASTS:
        table = paired_differences(frame, method, reference, "coverage", ["city", "seed"])
        out.append(Contrast(label, method, reference, crossed_interval(table.to_numpy())))
    return out
