"""The evaluation studies as data: the paper's (its Sec. II and V) and our twin-fidelity study.

A study is a set of cities, methods and variants. A variant is one point of a sweep: the
parameter overrides and feedback imperfections it runs with and the columns that name it
in the tables. Two studies need no episodes of their own: the probing ablation and the
fairness table read the cross-city run's episodes (``derived_from``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..config import Params
from ..env.imperfections import Imperfections
from ..methods import MAIN_METHODS, MOTIVATION_METHODS, PAPER_METHODS

__all__ = ["Variant", "Study", "studies_from_params", "STUDY_NAMES"]


@dataclass(frozen=True)
class Variant:
    """One point of a study.

    Attributes
    ----------
    name
        Unique within the study; part of log file names (``T=3``, ``noise=2``).
    values
        Columns added to the study's rows, e.g. ``{"horizon": 3}``.
    overrides
        ``section.name=value`` parameter overrides.
    imperfections
        Feedback imperfections of the probed reports.
    """

    name: str
    values: dict[str, Any] = field(default_factory=dict)
    overrides: tuple[str, ...] = ()
    imperfections: Imperfections = Imperfections()


DEFAULT = Variant("default")


@dataclass(frozen=True)
class Study:
    """One study: which methods run in which cities, at which points.

    Attributes
    ----------
    name, title
        Key (one of :data:`STUDY_NAMES`) and the caption of its tables.
    methods
        Keys of :data:`~sparsepilot.methods.METHODS`.
    cities
        The cities it runs in; None: ``eval.cities``.
    variants
        The points of its sweep (one, :data:`DEFAULT`, for a study without one).
    derived_from
        The study whose episodes it reads instead of running its own, or None.
    metrics
        Columns of :data:`~sparsepilot.evaluation.metrics.METRICS` its tables show.
    """

    name: str
    title: str
    methods: tuple[str, ...]
    cities: tuple[str, ...] | None = None
    variants: tuple[Variant, ...] = (DEFAULT,)
    derived_from: str | None = None
    metrics: tuple[str, ...] = ("coverage", "coverage_gain", "mean_rss_dbm", "measurements")

    @property
    def variant_columns(self) -> list[str]:
        return list(dict.fromkeys(k for v in self.variants for k in v.values))


STUDY_NAMES = (
    "cross-city",
    "probing",
    "fairness",
    "motivation",
    "horizon",
    "budget",
    "robustness",
    "fidelity",
)


def studies_from_params(params: Params) -> dict[str, Study]:
    """Every study with the points ``params.studies`` gives."""
    s = params.studies
    horizon = tuple(
        Variant(f"T={t}", {"horizon": t}, (f"episode.horizon={t}",)) for t in s.horizons
    )
    budget = tuple(
        Variant(
            f"Kc={kc},Ku={ku}",
            {"cells_per_step": kc, "users_per_cell": ku},
            (f"probing.cells_per_step={kc}", f"probing.users_per_cell={ku}"),
        )
        for kc, ku in s.budgets
    )
    robustness = (
        tuple(
            Variant(
                f"noise={x:g}",
                {"impairment": "rss_noise_db", "level": float(x)},
                imperfections=Imperfections(rss_noise_db=x),
            )
            for x in s.rss_noise_db
        )
        + tuple(
            Variant(
                f"delay={x}",
                {"impairment": "delay_steps", "level": float(x)},
                imperfections=Imperfections(delay_steps=x),
            )
            for x in s.delay_steps
        )
        + tuple(
            Variant(
                f"localisation={x:g}",
                {"impairment": "localisation_error", "level": float(x)},
                imperfections=Imperfections(localisation_error=x),
            )
            for x in s.localisation_error
        )
    )
    fidelity = tuple(
        Variant(
            f"paper-{n}",
            {"fidelity": "paper", "samples_per_tx": n},
            ("radio.fidelity=paper", f"radio.samples_per_tx={n}"),
        )
        for n in s.fidelity_samples
    ) + (
        Variant(
            "converged",
            {"fidelity": "converged", "samples_per_tx": 0},
            ("radio.fidelity=converged",),
        ),
    )
    studies = [
        Study(
            "cross-city",
            "Cross-city evaluation (trained in Raleigh)",
            MAIN_METHODS,
            metrics=(
                "coverage",
                "coverage_gain",
                "mean_rss_dbm",
                "p10_rss_dbm",
                "reward",
                "fairness",
                "load_variance",
                "measurements",
                "distinct_cells",
            ),
        ),
        Study(
            "probing",
            "Probing ablation (mean ± std across city averages)",
            ("sparsepilot-blind", "sparsepilot-random", "sparsepilot-epsilon", "sparsepilot"),
            derived_from="cross-city",
            metrics=("coverage", "mean_rss_dbm", "measurements", "distinct_cells"),
        ),
        Study(
            "fairness",
            "Fairness across cities",
            MAIN_METHODS,
            derived_from="cross-city",
            metrics=("fairness", "load_variance", "coverage"),
        ),
        Study(
            "motivation",
            "Motivation: static vs open-loop vs closed-loop",
            MOTIVATION_METHODS,
            s.motivation_cities,
            metrics=("coverage", "mean_rss_dbm", "measurements"),
        ),
        Study(
            "horizon",
            "Horizon T",
            ("sparsepilot",),
            None,
            horizon,
            metrics=("coverage", "measurements", "mean_rss_dbm"),
        ),
        Study(
            "budget",
            "Probing budget (K_c cells x K_u users per step)",
            ("sparsepilot",),
            (s.budget_city,),
            budget,
        ),
        Study(
            "robustness",
            "Robustness to feedback imperfections",
            ("sparsepilot",),
            (s.robustness_city,),
            robustness,
            metrics=("coverage", "mean_rss_dbm"),
        ),
        Study(
            "fidelity",
            "Twin fidelity: the methods under different radio maps",
            PAPER_METHODS,
            s.fidelity_cities,
            fidelity,
            metrics=("coverage", "mean_rss_dbm", "reward"),
        ),
    ]
    return {study.name: study for study in studies}
