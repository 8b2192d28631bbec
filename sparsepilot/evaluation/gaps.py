"""The training-city gap: a learned method's coverage in the city it was trained in minus
its mean over the cities it was not, paired per training seed and episode index; and the
paper's, derived from its reported numbers."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from .stats import Interval, crossed_interval

__all__ = ["PAPER_ROW", "home_and_away", "paper_gap", "training_city_gap"]

#: The row of a table that holds the paper's pattern beside our experiments.
PAPER_ROW = "paper (its default setting)"


def paper_gap(paper: Mapping[str, Any]) -> dict[str, float]:
    """The paper's training city, its other six cities' mean and the gap [%, pp], from the
    paper's numbers (``pipeline/paper.yaml``): its training city at the default setting
    (its robustness study's clean point, Raleigh) and its seven-city mean."""
    home = float(paper["robustness"]["clean_coverage_pct"])
    mean = float(paper["cross_city_coverage_pct"]["sparsepilot"])
    cities = 7
    away = (cities * mean - home) / (cities - 1)
    return {"home": home, "away": away, "gap": home - away}


def home_and_away(part: pd.DataFrame, train_city: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    """One method's coverage [%] as ``[training seed, episode seed]`` tables: in
    ``train_city``, and the mean over the other cities of ``part`` (empty if none). Episode
    ``e`` has the seed ``eval.seed + e`` in every city, so the two pair on it."""
    home = part[part["city"] == train_city].pivot_table(
        index="train_seed", columns="seed", values="coverage"
    )
    away = part[part["city"] != train_city]
    others = (
        away.pivot_table(index="train_seed", columns="seed", values="coverage", aggfunc="mean")
        if not away.empty
        else pd.DataFrame()
    )
    return home, others


def training_city_gap(frame: pd.DataFrame, method: str, train_city: str) -> Interval:
    """``method``'s coverage [%] in ``train_city`` minus its mean over the other cities of
    ``frame``, per training seed and episode index, as a crossed interval [pp] (NaN
    where ``frame`` holds no other city)."""
    home, away = home_and_away(frame[frame["method"] == method], train_city)
    if away.empty or home.empty:
        return Interval(np.nan, np.nan, np.nan, 0, 0, 0)
    return crossed_interval((home - away).dropna(axis=1).to_numpy())
