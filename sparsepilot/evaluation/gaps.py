"""The training-city gap: a learned method's coverage in the city it was trained in minus
its mean over the cities it was not, paired per training seed and episode index."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .stats import Interval, crossed_interval

__all__ = ["home_and_away", "training_city_gap"]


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
