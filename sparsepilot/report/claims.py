"""The paper's claims, each judged on the pipeline's episodes, and its numbers beside ours.

A claim is a paired difference over episodes and training seeds with its 95 % interval
(:func:`~sparsepilot.evaluation.stats.crossed_interval`), judged by
:func:`~sparsepilot.evaluation.stats.verdict` against the paper's own difference where
the paper reports one; a claim of no effect is a test of equivalence within a stated
margin (:func:`~sparsepilot.evaluation.stats.equivalence`). Every paper number comes in as
data (``pipeline/paper.yaml``); every number of ours is read from the artifacts.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..artifacts import ArtifactLayout
from ..cities import city_label
from ..evaluation.gaps import paper_gap, training_city_gap
from ..evaluation.metrics import NO_SEED, city_average, city_spread, paired_differences
from ..evaluation.stats import (
    VERDICTS,
    Interval,
    crossed_interval,
    equivalence,
    seeds_to_resolve,
    t_interval,
    verdict,
)
from ..methods import METHODS, PAPER_METHODS

__all__ = ["NOT_RUN", "Check", "Row", "claims_and_rows"]

NOT_RUN = "not run"
# Weakest last: a reversed part sinks a claim, a part that could not be tested leaves it
# untested, an underpowered part leaves it undecided, and only then does noise in one part
# make the whole within noise.
_STRENGTH = ("reproduces", "within noise", "underpowered", NOT_RUN, "does not reproduce")
_EPISODE = ["city", "seed"]  # what pairs two methods' episodes (with the training seed)
#: [pp] the largest coverage change read as "barely matters" (the paper's RSS-noise claim):
#: about the smallest method difference the paper reports as one (1.59 pp, UCB over
#: epsilon-greedy), rounded up.
NOISE_MARGIN_PP = 2.0
#: [pp] how far our share of the full-observation budget may sit from the paper's and still
#: read as its "about 3.1 %".
SHARE_TOLERANCE_PP = 0.5


@dataclass(frozen=True)
class Check:
    """One claim of the paper and what the pipeline's numbers say about it.

    Attributes
    ----------
    claim
        The paper's claim, in words.
    verdict
        One of :data:`~sparsepilot.evaluation.stats.VERDICTS`, or ``"not run"``.
    evidence
        Every number the verdict rests on.
    key
        The deciding part's numbers, short enough for the summary's one line.
    """

    claim: str
    verdict: str
    evidence: str
    key: str = ""


@dataclass(frozen=True)
class Row:
    """One quantity of the paper beside ours at the same setting and scope.

    Attributes
    ----------
    quantity
        What it is, with its unit.
    setting
        Where both numbers are measured (city or cities, setting, episodes).
    paper, ours
        The two numbers as text (``"–"`` where the paper reports none).
    """

    quantity: str
    setting: str
    paper: str
    ours: str


@dataclass
class _Found:
    """What the sections found: the claims and the rows, in report order."""

    checks: list[Check] = field(default_factory=list)
    rows: list[Row] = field(default_factory=list)


def _episodes(artifacts: Path, study: str) -> pd.DataFrame | None:
    """A study's episodes, or None where it has not run."""
    path = ArtifactLayout(artifacts).episodes(study)
    if not path.is_file():
        return None
    frame = pd.read_parquet(path)
    # Tables written before models had seeds: every method then ran once, as one seed.
    return frame if "train_seed" in frame else frame.assign(train_seed=NO_SEED)


def _average(frame: pd.DataFrame, key: str, metric: str) -> pd.DataFrame:
    """Per ``key``: the cross-city average (``mean``, over training seeds,
    :func:`~sparsepilot.evaluation.metrics.city_average`), the std across the per-city means
    (``std``, :func:`~sparsepilot.evaluation.metrics.city_spread`) and the 95 % interval
    across seeds (``low``, ``high``; NaN with one seed, e.g. a baseline)."""
    per_seed = city_average(frame, [key], [metric])
    intervals = {k: t_interval(g.to_numpy()) for k, g in per_seed.groupby(key)[metric]}
    out = pd.DataFrame(
        {k: [i.mean, i.low, i.high] for k, i in intervals.items()}, index=["mean", "low", "high"]
    ).T
    out["std"] = city_spread(frame, [key], [metric]).set_index(key)[metric]
    return out


def _fmt(stats: pd.Series | None, digits: int = 2, scale: float = 1.0) -> str:
    if stats is None or pd.isna(stats["mean"]):
        return NOT_RUN
    text = f"{scale * stats['mean']:.{digits}f}"
    if pd.notna(stats["std"]):
        text += f" ± {scale * stats['std']:.{digits}f}"
    if pd.notna(stats["low"]):
        text += f" [{scale * stats['low']:.{digits}f}, {scale * stats['high']:.{digits}f}]"
    return text


def _row(table: pd.DataFrame, key) -> pd.Series | None:
    return table.loc[key] if key in table.index else None


def _signed(interval: Interval, digits: int) -> str:
    return f"{interval.mean:+.{digits}f} [{interval.low:+.{digits}f}, {interval.high:+.{digits}f}]"


def _shape(interval: Interval, seeded: bool) -> str:
    seeds = f"{interval.seeds} seed{'s' * (interval.seeds != 1)} × " if seeded else ""
    return f"({seeds}{interval.episodes} episodes)"


def _resolution(table: pd.DataFrame, effect: float) -> str:
    """What would resolve an underpowered comparison: the seeds, or more episodes."""
    x = table.to_numpy()
    if x.size < 2:
        return "too few episodes to say what would resolve it"
    seeded = bool((table.index != NO_SEED).any())
    n = seeds_to_resolve(x, effect) if seeded else None
    if n is not None:
        return f"about {n} training seeds would resolve it"
    return "more episodes per seed would be needed to resolve it"


def _compare(
    frame: pd.DataFrame,
    a,
    b,
    metric: str,
    name: str,
    unit: str = "pp",
    digits: int = 2,
    effect: float | None = None,
) -> tuple[str, str]:
    """Verdict and evidence on ``a - b > 0`` in ``metric``, paired per episode (city and
    episode seed) and training seed
    (:func:`~sparsepilot.evaluation.metrics.paired_differences`); ``effect`` is the paper's
    own ``a - b``, where it reports one."""
    table = paired_differences(frame, a, b, metric, _EPISODE)
    if table.size == 0:
        return NOT_RUN, f"{name}: no paired episodes"
    interval = crossed_interval(table.to_numpy())
    result = verdict(interval, effect)
    space = f" {unit}" if unit else ""
    text = (
        f"{name}: {_signed(interval, digits)}{space} "
        f"{_shape(interval, bool((table.index != NO_SEED).any()))}"
    )
    if effect is not None:
        text += f", the paper {effect:+.{digits}f}{space}"
        if result == "underpowered":
            text += f": {_resolution(table, effect)}"
    return result, text


def _combine(claim: str, parts: list[tuple[str, str]]) -> Check:
    """The claim's verdict is its weakest part's, and that part is its key."""
    worst = max(range(len(parts)), key=lambda i: _STRENGTH.index(parts[i][0]))
    return Check(claim, parts[worst][0], "; ".join(text for _, text in parts), parts[worst][1])


def _label(method: str) -> str:
    return METHODS[method].label


def _ordering(
    frame: pd.DataFrame | None,
    study: str,
    methods: list[str],
    metric: str,
    claim: str,
    paper: list[float] | None = None,
    unit: str = "pp",
) -> Check:
    """``methods[0] > methods[1] > ...`` in ``metric``, each adjacent pair paired;
    ``paper`` the paper's values of the methods, in the same order, where it reports
    them."""
    if frame is None:
        return Check(claim, NOT_RUN, f"{study} study not run", f"{study} study not run")
    missing = [m for m in methods if m not in set(frame["method"])]
    if missing:
        text = f"missing from the {study} run: {', '.join(missing)}"
        return Check(claim, NOT_RUN, text, text)
    effects = [x - y for x, y in zip(paper, paper[1:])] if paper else [None] * (len(methods) - 1)
    return _combine(
        claim,
        [
            _compare(frame, a, b, metric, f"{_label(a)} − {_label(b)}", unit, effect=d)
            for a, b, d in zip(methods, methods[1:], effects)
        ],
    )


#: The perfect-information stage's rows beside the methods (its average.csv names them):
#: the baseline the paper lacks, what five UAVs spread well buy without any information,
#: and the most information buys.
_DEPLOYMENTS = ("fixed_flown", "oracle_reach")


def _deployments(artifacts: Path, setting: str) -> list[Row]:
    """The cross-city rows of the perfect-information study (DVC stage
    ``perfect-information``), where it has run: mean ± std across the cities."""
    path = ArtifactLayout(artifacts).eval("perfect-information") / "average.csv"
    if not path.is_file():
        return []
    table = pd.read_csv(path).set_index("deployment")
    rows = []
    for key in _DEPLOYMENTS:
        if key in table.index:
            row = table.loc[key]
            spread = "" if pd.isna(row["coverage_std"]) else f" ± {row['coverage_std']:.2f}"
            rows.append(
                Row(
                    f"cross-city coverage, {row['name']} [%]",
                    setting,
                    "–",
                    f"{row['coverage_mean']:.2f}{spread}",
                )
            )
    return rows


def _cities(frame: pd.DataFrame) -> str:
    n = frame["city"].nunique()
    return "1 city" if n == 1 else f"{n} cities"


def _setting(frame: pd.DataFrame, what: str) -> str:
    """Where a study's numbers are measured: its cities, ``what``, its episodes."""
    per_city = int(frame.groupby(["city", "method", "train_seed"]).size().max())
    cities = sorted(frame["city"].unique())
    where = city_label(cities[0]) if len(cities) == 1 else f"{len(cities)} cities"
    return f"{where}, {what}, {per_city} episodes per city"


def _cross_city(
    artifacts: Path, paper: dict[str, Any], params: dict[str, Any], out: _Found
) -> None:
    cross = _episodes(artifacts, "cross-city")
    out.checks += [
        _ordering(
            cross,
            "cross-city",
            ["sparsepilot", "sparsepilot-random", "raw-sac", "greedy"],
            "coverage",
            "SparsePilot > w/o UCB > Raw SAC > Greedy (cross-city coverage)",
            [
                paper["cross_city_coverage_pct"][m]
                for m in ("sparsepilot", "sparsepilot-random", "raw-sac", "greedy")
            ],
        ),
        _ordering(
            cross,
            "cross-city",
            ["sparsepilot", "sparsepilot-blind"],
            "coverage",
            "the policy uses its belief map (ours: against the same policy with its belief "
            "held at the prior, `sparsepilot-blind`; the paper has no such ablation)",
        ),
    ]
    if cross is None:
        out.checks.append(_not_run(GENERALISATION, "cross-city"))
        return
    setting = _setting(cross, "the paper's default setting")
    cov = _average(cross, "method", "coverage")
    for method, value in paper["cross_city_coverage_pct"].items():
        out.rows.append(
            Row(
                f"cross-city coverage, {_label(method)} [%]",
                setting,
                f"{value:.2f}",
                _fmt(_row(cov, method)),
            )
        )
    out.rows.append(
        Row(
            "cross-city coverage, Static [%]",
            setting,
            f"{paper['static_coverage_pct']:.2f} (derived)",
            _fmt(_row(cov, "static")),
        )
    )
    out.rows += _deployments(artifacts, setting)
    out.checks.append(_generalisation(cross, paper, params))
    sp = cross[cross["method"] == "sparsepilot"]
    claim = "about 3.1 % of the full-observation measurement budget"
    if not len(sp):
        out.checks.append(Check(claim, NOT_RUN, "SparsePilot missing from the cross-city run"))
        return
    gain = _average(sp, "method", "coverage_gain").iloc[0]
    meas = _average(sp, "method", "measurements").iloc[0]
    share = _average(sp, "method", "measurement_share").iloc[0]
    out.rows += [
        Row(
            "coverage gain, SparsePilot [pp]",
            setting,
            f"+{paper['coverage_gain_pp']:.2f}",
            _fmt(gain),
        ),
        Row(
            "measurements per episode, SparsePilot",
            setting,
            f"{paper['measurements_per_episode']:.2f}",
            _fmt(meas),
        ),
        Row(
            "share of the full-observation budget [%]",
            setting,
            f"{paper['full_observation_share_pct']:g}",
            _fmt(share, scale=100),
        ),
    ]
    out.checks.append(_share_check(claim, share, meas, paper, params))


def _share_check(
    claim: str, share: pd.Series, meas: pd.Series, paper: dict[str, Any], params: dict[str, Any]
) -> Check:
    """The share of the full-observation budget against the paper's, and against what the
    configuration allows at most (K_c K_u reports of N users a step): a share the cap
    forces is no finding."""
    ours = 100 * float(share["mean"])
    target = float(paper["full_observation_share_pct"])
    probing, episode = params.get("probing", {}), params.get("episode", {})
    cap_text = ""
    if {"cells_per_step", "users_per_cell"} <= set(probing) and "n_users" in episode:
        cap = 100 * probing["cells_per_step"] * probing["users_per_cell"] / episode["n_users"]
        cap_text = (
            f"; the configuration allows at most {cap:.2f} % (K_c = {probing['cells_per_step']}"
            f" x K_u = {probing['users_per_cell']} reports of {episode['n_users']} users a step),"
            f" so the share says how often a probed cell holds its K_u users"
        )
    inside = abs(ours - target) <= SHARE_TOLERANCE_PP
    key = f"{ours:.2f} % (the paper {target:g} %, tolerance ±{SHARE_TOLERANCE_PP:g} pp)"
    return Check(
        claim,
        VERDICTS[0] if inside else VERDICTS[-1],
        f"{key}, {meas['mean']:.2f} reports per episode{cap_text}",
        key,
    )


def _not_run(claim: str, study: str) -> Check:
    return Check(claim, NOT_RUN, f"{study} study not run", f"{study} study not run")


#: The generalisation claim, in words.
GENERALISATION = (
    "strong cross-scene generalisation (training city − unseen cities; the paper's derived "
    "from its Raleigh and its seven-city mean)"
)


def _generalisation(cross: pd.DataFrame, paper: dict[str, Any], params: dict[str, Any]) -> Check:
    """The training city against the unseen cities: SparsePilot's coverage in the training
    city minus its mean over the others, paired per training seed and episode index,
    against the paper's (:func:`~sparsepilot.evaluation.gaps.paper_gap`)."""
    train_city = str(params.get("sac", {}).get("train_city", "raleigh"))
    if "sparsepilot" not in set(cross["method"]) or cross["city"].nunique() < 2:
        return Check(GENERALISATION, NOT_RUN, "needs SparsePilot in the training city and another")
    n = cross["city"].nunique()
    theirs = paper_gap(paper)
    gap = training_city_gap(cross, "sparsepilot", train_city)
    key = (
        f"{city_label(train_city)} − the mean of the {n - 1} other "
        f"{'city' if n == 2 else 'cities'}: {_signed(gap, 2)} pp, the paper "
        f"{theirs['gap']:+.2f} pp ({theirs['home']:.2f} − {theirs['away']:.2f})"
    )
    # The paper's pattern is a large advantage of the training city: it reproduces where
    # ours holds the paper's gap, and does not where ours lies below it.
    if not np.isfinite(gap.low):
        result = "underpowered"
    elif gap.low <= theirs["gap"] <= gap.high:
        result = VERDICTS[0]
    else:
        result = VERDICTS[-1]
    return Check(GENERALISATION, result, key, key)


def _horizon(artifacts: Path, paper: dict[str, Any], out: _Found) -> None:
    claim = "coverage rises with the horizon T"
    frame = _episodes(artifacts, "horizon")
    if frame is None:
        out.checks.append(_not_run(claim, "horizon"))
        return
    cov = _average(frame, "horizon", "coverage").sort_index()
    meas = _average(frame, "horizon", "measurements")
    for t, (p_cov, p_meas) in paper["horizon"].items():
        if int(t) in cov.index:
            setting = _setting(frame[frame["horizon"] == int(t)], f"T = {t}")
            out.rows += [
                Row(
                    f"horizon T = {t}: coverage [%]", setting, f"{p_cov:.2f}", _fmt(cov.loc[int(t)])
                ),
                Row(
                    f"horizon T = {t}: measurements",
                    setting,
                    f"{p_meas:.2f}",
                    _fmt(meas.loc[int(t)]),
                ),
            ]
    means = ", ".join(f"T={t}: {v:.2f} %" for t, v in cov["mean"].items())
    if len(cov) < 2:
        text = f"one horizon only ({means})"
        out.checks.append(Check(claim, NOT_RUN, text, text))
        return
    first, last = cov.index[0], cov.index[-1]
    p = {int(t): v[0] for t, v in paper["horizon"].items()}
    effect = p[last] - p[first] if {first, last} <= set(p) else None
    # Each horizon runs the same episode seeds, so horizons pair like methods do.
    result, text = _compare(
        frame.assign(method=frame["horizon"]),
        last,
        first,
        "coverage",
        f"T={last} − T={first}",
        effect=effect,
    )
    out.checks.append(Check(claim, result, f"{means}; {text}", text))


def _default_budget(frame: pd.DataFrame, params: dict[str, Any]) -> str | None:
    """The budget study's point at the configuration's own K_c, K_u (the paper's default
    setting), where the sweep holds it."""
    probing = params.get("probing", {})
    name = f"Kc={probing.get('cells_per_step')},Ku={probing.get('users_per_cell')}"
    return name if name in set(frame["variant"]) else None


def _budget(artifacts: Path, paper: dict[str, Any], params: dict[str, Any], out: _Found) -> None:
    claim = "coverage rises with the probing budget, with diminishing returns"
    frame = _episodes(artifacts, "budget")
    if frame is None:
        out.checks.append(_not_run(claim, "budget"))
        return
    cov = _average(frame, "variant", "coverage")
    x = frame.groupby("variant")["measurements"].mean().sort_values()
    default = _default_budget(frame, params)
    if default is not None:
        setting = _setting(frame[frame["variant"] == default], f"the default budget ({default})")
        out.rows += [
            Row(
                "budget study, the default budget: coverage [%]",
                setting,
                f"{paper['budget']['best_coverage_pct']:.2f}",
                _fmt(cov.loc[default]),
            ),
            Row(
                "budget study, the default budget: measurements",
                setting,
                f"~{paper['budget']['probes_at_best']:g}",
                f"{x[default]:.2f}",
            ),
        ]
    if len(x) < 3:
        text = f"{len(x)} budget point(s); two slopes need 3"
        out.checks.append(Check(claim, NOT_RUN, text, text))
        return
    # Per episode (training seed, city, episode seed): coverage at each budget point, in
    # order of the points' mean report counts; the slopes share those counts.
    y = frame.pivot_table(index=["train_seed", *_EPISODE], columns="variant", values="coverage")[
        x.index
    ]
    mid, end = len(x) // 2, len(x) - 1
    low = (y.iloc[:, mid] - y.iloc[:, 0]) / max(x.iloc[mid] - x.iloc[0], 1e-9)
    high = (y.iloc[:, end] - y.iloc[:, mid]) / max(x.iloc[end] - x.iloc[mid], 1e-9)
    rising = crossed_interval(low.unstack(_EPISODE).dropna(axis=1).to_numpy())
    table = (low - high).unstack(_EPISODE).dropna(axis=1)
    bend = crossed_interval(table.to_numpy())
    seeded = bool((table.index != NO_SEED).any())
    rise_text = (
        f"coverage per extra report from {x.iloc[0]:.1f} to {x.iloc[mid]:.1f} reports: "
        f"{_signed(rising, 3)} pp {_shape(rising, seeded)}"
    )
    bend_text = (
        f"from there to {x.iloc[end]:.1f} reports: {high.mean():+.3f} pp per report; lower − "
        f"upper slope: {_signed(bend, 3)} pp per report"
    )
    # The paper's shape is a curve that rises and then flattens: a falling first segment
    # contradicts it whatever the bend; a rising one is judged on the bend.
    if verdict(rising) == VERDICTS[-1]:
        result, key = VERDICTS[-1], f"coverage falls with the budget: {rise_text}"
    elif verdict(rising) == VERDICTS[0]:
        result, key = verdict(bend), bend_text
    else:
        result, key = "within noise", rise_text
    out.checks.append(Check(claim, result, f"{rise_text}; {bend_text}", key))


def _robustness(artifacts: Path, paper: dict[str, Any], out: _Found) -> None:
    claims = (
        f"RSS noise barely matters (6 dB: equivalence within ±{NOISE_MARGIN_PP:g} pp)",
        "report delay costs more than RSS noise",
    )
    frame = _episodes(artifacts, "robustness")
    if frame is None:
        out.checks += [_not_run(c, "robustness") for c in claims]
        return
    # One name per impairment and level, so the points pair like methods do.
    frame = frame.assign(method=frame["impairment"] + "=" + frame["level"].map("{:g}".format))
    levels = frame.groupby("impairment")["level"].max()
    clean = "rss_noise_db=0"
    noise = f"rss_noise_db={levels.get('rss_noise_db', 0):g}"
    delay = f"delay_steps={levels.get('delay_steps', 0):g}"
    cov = _average(frame, "method", "coverage")
    rss = _average(frame, "method", "mean_rss_dbm")
    drop = (
        rss.loc["delay_steps=0", "mean"] - rss.loc[delay, "mean"]
        if {"delay_steps=0", delay} <= set(rss.index)
        else np.nan
    )
    r = paper["robustness"]
    points = (
        ("robustness: clean coverage [%]", "clean", clean, r["clean_coverage_pct"]),
        ("robustness: 6 dB RSS noise [%]", "6 dB RSS noise", noise, r["noise_6db_coverage_pct"]),
        ("robustness: 2-step delay [%]", "2-step report delay", delay, r["delay_2_coverage_pct"]),
    )
    for quantity, what, key, value in points:
        if key in cov.index:
            out.rows.append(
                Row(
                    quantity,
                    _setting(frame[frame["method"] == key], what),
                    f"{value:.2f}",
                    _fmt(cov.loc[key]),
                )
            )
    if pd.notna(drop):
        out.rows.append(
            Row(
                "robustness: mean-RSS drop with 2-step delay [dB]",
                _setting(frame[frame["method"] == delay], "clean against 2-step delay"),
                f"{r['delay_2_rss_drop_db']:.2f}",
                f"{drop:.2f}",
            )
        )
    run = {clean, noise, delay} <= set(cov.index)
    if not run or noise == clean or delay == "delay_steps=0":
        text = "the clean, noisy and delayed points are not all run"
        out.checks += [Check(c, NOT_RUN, text, text) for c in claims]
        return
    n, d = f"{levels['rss_noise_db']:g} dB noise", f"{levels['delay_steps']:g}-step delay"
    table = paired_differences(frame, clean, noise, "coverage", _EPISODE)
    same, interval = equivalence(table.to_numpy(), NOISE_MARGIN_PP)
    text = (
        f"clean − {n}: {_signed(interval, 2)} pp (90 % interval, two one-sided tests) "
        f"{_shape(interval, bool((table.index != NO_SEED).any()))}, the paper "
        f"{r['clean_coverage_pct'] - r['noise_6db_coverage_pct']:+.2f} pp"
    )
    if same:
        result = VERDICTS[0]
    elif interval.low >= NOISE_MARGIN_PP or interval.high <= -NOISE_MARGIN_PP:
        result = VERDICTS[-1]
    else:
        result = "underpowered"
    out.checks.append(Check(claims[0], result, text, text))
    effect = (r["clean_coverage_pct"] - r["delay_2_coverage_pct"]) - (
        r["clean_coverage_pct"] - r["noise_6db_coverage_pct"]
    )
    drop = _compare(
        frame,
        clean,
        delay,
        "coverage",
        f"clean − {d}",
        effect=r["clean_coverage_pct"] - r["delay_2_coverage_pct"],
    )[1]
    # (clean - delay) - (clean - noise) per paired episode: the clean run cancels.
    result, text = _compare(
        frame, noise, delay, "coverage", f"(clean − {d}) − (clean − {n})", effect=effect
    )
    out.checks.append(Check(claims[1], result, f"{drop}; {text}", text))


def _probing(artifacts: Path, paper: dict[str, Any], out: _Found) -> None:
    frame = _episodes(artifacts, "probing")
    order = ["sparsepilot", "sparsepilot-epsilon", "sparsepilot-random"]
    table = paper["probing_table"]
    if frame is not None:
        setting = _setting(frame, "the default setting, probing at test time")
        cov = _average(frame, "method", "coverage")
        rss = _average(frame, "method", "mean_rss_dbm")
        for method, (p_cov, p_rss) in table.items():
            if method in cov.index:
                out.rows.append(
                    Row(
                        f"probing table, {_label(method)}: coverage [%] / mean RSS [dBm]",
                        setting,
                        f"{p_cov:.2f} / {p_rss:.2f}",
                        f"{_fmt(cov.loc[method])} / {_fmt(rss.loc[method])}",
                    )
                )
    known = all(m in table for m in order)
    out.checks += [
        _ordering(
            frame,
            "probing",
            order,
            "coverage",
            "UCB > epsilon-greedy > random probing (Table II, coverage)",
            [table[m][0] for m in order] if known else None,
        ),
        _ordering(
            frame,
            "probing",
            order,
            "mean_rss_dbm",
            "UCB > epsilon-greedy > random probing (Table II, mean RSS)",
            [table[m][1] for m in order] if known else None,
            unit="dB",
        ),
        _ordering(
            frame,
            "probing",
            order,
            "coverage_gain",
            "UCB > epsilon-greedy > random probing (Table II's text: the same trend in "
            "coverage gain)",
        ),
    ]


def _motivation(artifacts: Path, out: _Found) -> None:
    frame = _episodes(artifacts, "motivation")
    order = ["closed-loop", "open-loop", "static"]
    out.checks += [
        _ordering(
            frame,
            "motivation",
            order,
            "coverage",
            "closed-loop > open-loop > static (motivation, coverage)",
        ),
        _ordering(
            frame,
            "motivation",
            order,
            "mean_rss_dbm",
            "closed-loop > open-loop > static (motivation, mean RSS)",
            unit="dB",
        ),
    ]


def _fairness(artifacts: Path, out: _Found) -> None:
    claim = "SparsePilot best on Jain's index and lowest load variance"
    fairness = _episodes(artifacts, "fairness")
    if fairness is None or "sparsepilot" not in set(fairness["method"]):
        out.checks.append(_not_run(claim, "fairness"))
        return
    # The paper's methods only: the belief-less diagnostic is ours, not part of its claim.
    others = [m for m in PAPER_METHODS if m != "sparsepilot" and m in set(fairness["method"])]
    parts = [
        _compare(
            fairness,
            "sparsepilot",
            m,
            "fairness",
            f"Jain: SparsePilot − {_label(m)}",
            unit="",
            digits=3,
        )
        for m in others
    ]
    parts += [
        _compare(
            fairness,
            m,
            "sparsepilot",
            "load_variance",
            f"load variance: {_label(m)} − SparsePilot",
            unit="users²",
            digits=1,
        )
        for m in others
    ]
    out.checks.append(_combine(claim, parts))


#: The last share of each seed's training episodes whose returns a training is judged on.
FINAL_WINDOW = 0.1


def _training_return(artifacts: Path, out: _Found) -> None:
    """UCB against random probing in the final window of training (the paper's Fig. 3:
    "UCB probing achieves a higher final episode reward"): each seed's mean return over its
    last :data:`FINAL_WINDOW` of episodes, the two methods' seeds unpaired (Welch)."""
    from scipy import stats

    claim = "UCB reaches a higher final training return than random probing (Raleigh)"
    layout = ArtifactLayout(artifacts)
    finals: dict[str, list[float]] = {}
    for method in ("sparsepilot", "sparsepilot-random"):
        for seed in layout.model_seeds(method):
            path = layout.model(method, seed) / "episodes.csv"
            if path.is_file():
                returns = pd.read_csv(path)["episode_reward"].to_numpy()
                if len(returns):
                    tail = max(1, int(np.ceil(FINAL_WINDOW * len(returns))))
                    finals.setdefault(method, []).append(float(returns[-tail:].mean()))
    a, b = finals.get("sparsepilot", []), finals.get("sparsepilot-random", [])
    if len(a) < 2 or len(b) < 2:
        text = f"needs two training seeds of each ({len(a)} and {len(b)})"
        out.checks.append(Check(claim, NOT_RUN, text, text))
        return
    welch = stats.ttest_ind(a, b, equal_var=False)
    ci = welch.confidence_interval(0.95)
    diff = float(np.mean(a) - np.mean(b))
    interval = Interval(diff, float(ci.low), float(ci.high), float(welch.df), len(a) + len(b), 1)
    text = (
        f"SparsePilot − w/o UCB, mean return of each seed's last {FINAL_WINDOW:.0%} of "
        f"training episodes: {_signed(interval, 2)} ({len(a)} and {len(b)} seeds, Welch)"
    )
    out.checks.append(Check(claim, verdict(interval), text, text))


def claims_and_rows(
    artifacts: Path, paper: dict[str, Any], params: dict[str, Any]
) -> tuple[list[Check], list[Row]]:
    """Every claim's :class:`Check` and every paper number's :class:`Row`, in report order.

    Parameters
    ----------
    artifacts
        The pipeline's artifacts folder.
    paper
        The paper's numbers (``pipeline/paper.yaml``).
    params
        The parameters the cross-city study ran with (its manifest's ``params``).
    """
    found = _Found()
    _cross_city(artifacts, paper, params, found)
    _horizon(artifacts, paper, found)
    _budget(artifacts, paper, params, found)
    _robustness(artifacts, paper, found)
    _probing(artifacts, paper, found)
    _motivation(artifacts, found)
    _fairness(artifacts, found)
    _training_return(artifacts, found)
    return found.checks, found.rows
