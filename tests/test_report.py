"""``sparsepilot report``: the shape checks' verdicts on synthetic episodes whose truth is known,
the numbers they print, the headline table's intervals and the models' manifests."""

from __future__ import annotations

import json
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from sparsepilot.evaluation.metrics import NO_SEED
from sparsepilot.report import previous_values, reproduction_report

PAPER = yaml.safe_load((Path(__file__).parents[1] / "pipeline" / "paper.yaml").read_text())
LEARNED = {
    "sparsepilot",
    "sparsepilot-random",
    "sparsepilot-epsilon",
    "sparsepilot-blind",
    "raw-sac",
}
SEEDS = (0, 1, 2)
CITIES = ("raleigh", "boston")
N = 30  # episodes per city
#: metric -> (base value, scale of the noise it shares with coverage)
BASE = {"coverage": (50.0, 1.0), "fairness": (0.6, 0.01), "load_variance": (20.0, 0.5)}


def rows(points, *, seeds=SEEDS, cities=CITIES, noise=1.0, rng=0) -> pd.DataFrame:
    """Episodes of ``points``: ``(columns naming the point, {metric: effect})``.

    Each (city, episode seed) has one large effect shared by every point and training seed
    (what pairing removes), each training seed a small one; a baseline runs once (seed -1).
    """
    g = np.random.default_rng(rng)
    episode = {(c, s): g.normal(0, 5) for c in cities for s in range(N)}
    seed_effect = {k: g.normal(0, 0.3) for k in seeds}
    out = []
    for columns, effects in points:
        for k in seeds if columns["method"] in LEARNED else [NO_SEED]:
            for (city, s), shared in episode.items():
                row = {
                    "variant": "default",
                    "measurements": 23.0,
                    **columns,
                    "city": city,
                    "train_seed": k,
                    "seed": 1000 + s,
                }
                for metric, (base, scale) in BASE.items():
                    shift = seed_effect.get(k, 0.0) + shared + g.normal(0, noise)
                    row[metric] = base + effects.get(metric, 0.0) + scale * shift
                row |= {
                    "coverage_gain": row["coverage"] - 25.0,
                    "mean_rss_dbm": -90.0 + row["coverage"] / 10,
                    "measurement_share": row["measurements"] / 800,
                }
                out.append(row)
    return pd.DataFrame(out)


def methods(effects: dict[str, float], **kw) -> pd.DataFrame:
    return rows([({"method": m}, {"coverage": e}) for m, e in effects.items()], **kw)


CLEAR = {
    "sparsepilot": 10.0,
    "sparsepilot-epsilon": 8.0,
    "sparsepilot-random": 6.0,
    "raw-sac": 3.0,
    "greedy": 0.0,
    "static": -20.0,
    "sparsepilot-blind": -5.0,
    "random": -15.0,
}


def write(artifacts: Path, study: str, frame: pd.DataFrame) -> None:
    folder = artifacts / "eval" / study
    folder.mkdir(parents=True, exist_ok=True)
    frame.assign(study=study).to_parquet(folder / "episodes.parquet", index=False)
    if study == "cross-city":
        manifest = {
            "package_version": "0.0-test",
            "params": {
                "eval": {"seed": 1000},
                "radio": {"fidelity": "paper", "samples_per_tx": 100000},
            },
            "summary": {"cities": list(CITIES), "episodes": len(frame), "seconds": 60.0},
        }
        (folder / "manifest.json").write_text(json.dumps(manifest))


def write_model(artifacts: Path, method: str, seed: int, steps: int = 200_000) -> None:
    folder = artifacts / "models" / method / f"seed-{seed}"
    folder.mkdir(parents=True)
    (folder / "manifest.json").write_text(
        json.dumps(
            {
                "inputs": {"city": "raleigh", "method": method, "seed": seed},
                "summary": {
                    "steps": steps,
                    "seconds": 120.0 * (seed + 1),
                    "steps_per_second": 50.0,
                },
            }
        )
    )


def report(artifacts: Path) -> str:
    return reproduction_report(artifacts, artifacts / "figures", PAPER, artifacts)


def shape(markdown: str) -> dict[str, tuple[str, str]]:
    """The shape table: claim -> (verdict, evidence)."""
    section = markdown.split("## The claims")[1].split("## The paper's numbers")[0]
    out = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip("|").split(" | ")]
        if len(cells) == 3 and cells[0] not in ("claim", "---"):
            out[cells[0]] = (cells[1].strip("*"), cells[2])
    return out


def check(markdown: str, prefix: str) -> tuple[str, str]:
    found = [v for claim, v in shape(markdown).items() if claim.startswith(prefix)]
    assert len(found) == 1, (prefix, list(shape(markdown)))
    return found[0]


def difference(frame: pd.DataFrame, a: str, b: str, metric: str = "coverage") -> float:
    """``a - b`` averaged over the (balanced) table, as the report should print it."""
    by = frame.groupby("method")[metric].mean()
    return by[a] - by[b]


@pytest.fixture
def artifacts(tmp_path) -> Path:
    return tmp_path / "artifacts"


def test_clear_ordering_reproduces_with_its_numbers(artifacts):
    cross = methods(CLEAR)
    write(artifacts, "cross-city", cross)
    md = report(artifacts)
    result, evidence = check(md, "SparsePilot > w/o UCB")
    assert result == "reproduces"
    for a, b, name in [
        ("sparsepilot", "sparsepilot-random", "SparsePilot − SparsePilot w/o UCB"),
        ("sparsepilot-random", "raw-sac", "SparsePilot w/o UCB − Raw SAC"),
        ("raw-sac", "greedy", "Raw SAC − Greedy"),
    ]:
        assert f"{name}: {difference(cross, a, b):+.2f} [" in evidence
    assert evidence.count(f"pp (3 seeds × {len(CITIES) * N} episodes)") == 3
    assert check(md, "the policy uses its belief map")[0] == "reproduces"
    result, evidence = check(md, "about 3.1 %")
    assert result == "reproduces" and "2.88 %" in evidence  # 23 of 800 reports
    # Studies that have not run say so.
    for claim in (
        "coverage rises with the horizon",
        "coverage rises with the probing budget",
        "RSS noise",
        "report delay",
        "UCB > epsilon-greedy > random probing (Table II, coverage)",
        "UCB > epsilon-greedy > random probing (Table II, mean RSS)",
        "closed-loop > open-loop > static (motivation, coverage)",
        "SparsePilot best on Jain",
        "UCB reaches a higher final training return",
    ):
        assert check(md, claim)[0] == "not run"


def test_reversed_pair_sinks_the_claim(artifacts):
    write(artifacts, "cross-city", methods(CLEAR | {"sparsepilot": 3.0}))
    result, evidence = check(report(artifacts), "SparsePilot > w/o UCB")
    assert result == "does not reproduce"
    assert "SparsePilot − SparsePilot w/o UCB: -" in evidence
    assert "Raw SAC − Greedy: +" in evidence  # the other parts still hold
    assert "**does not reproduce**" in report(artifacts)


def test_a_tie_is_within_noise(artifacts):
    write(artifacts, "cross-city", methods(CLEAR | {"sparsepilot-random": 10.0}, noise=3.0))
    result, evidence = check(report(artifacts), "SparsePilot > w/o UCB")
    assert result == "within noise"
    # The tied pair's interval holds zero; the other pairs still exclude it.
    low, high = (
        float(x) for x in evidence.split("w/o UCB: ")[1].split("[")[1].split("]")[0].split(",")
    )
    assert low < 0 < high


def test_share_outside_the_range_does_not_reproduce(artifacts):
    frame = methods(CLEAR)
    frame["measurement_share"] = 0.2
    write(artifacts, "cross-city", frame)
    result, evidence = check(report(artifacts), "about 3.1 %")
    assert result == "does not reproduce" and "20.00 %" in evidence


def test_headline_table_intervals_across_seeds(artifacts):
    cross = methods(CLEAR)
    write(artifacts, "cross-city", cross)
    md = report(artifacts)
    line = next(x for x in md.splitlines() if x.startswith("| cross-city coverage, SparsePilot ["))
    ours = line.split(" | ")[3]
    per_seed = (
        cross[cross.method == "sparsepilot"]
        .groupby(["train_seed", "city"])["coverage"]
        .mean()
        .groupby("train_seed")
        .mean()
    )
    assert ours.startswith(f"{per_seed.mean():.2f} ± ") and "[" in ours
    greedy = next(x for x in md.splitlines() if x.startswith("| cross-city coverage, Greedy"))
    ours = greedy.split(" | ")[3]
    assert "±" in ours and "[" not in ours  # a baseline has no seeds to vary


def test_previous_values_stand_beside_todays(artifacts):
    write(artifacts, "cross-city", methods(CLEAR))
    earlier = reproduction_report(artifacts, artifacts / "figures", PAPER, artifacts)
    label, values = previous_values(earlier)
    assert values["cross-city coverage, SparsePilot [%]"] == next(
        x for x in earlier.splitlines() if x.startswith("| cross-city coverage, SparsePilot [")
    ).split(" | ")[3].rstrip(" |")
    old = {k: "12.34 ± 5.67" for k in values} | {"cross-city coverage, Greedy [%]": "9.99"}
    md = reproduction_report(
        artifacts, artifacts / "figures", PAPER, artifacts, previous=("2026-12-12", old)
    )
    greedy = next(x for x in md.splitlines() if x.startswith("| cross-city coverage, Greedy"))
    assert greedy.rstrip(" |").endswith("| 9.99")
    assert "previously (2026-12-12)" in md and "generated on 2026-12-12" in md
    assert label == datetime.now(UTC).strftime("%Y-%m-%d")
    assert previous_values("# a report without its table\n") == ("an earlier run", {})


def test_the_best_fixed_deployment_stands_in_the_cross_city_table(artifacts):
    write(artifacts, "cross-city", methods(CLEAR))
    assert "coverage, best fixed deployment" not in report(artifacts)  # the stage has not run
    folder = artifacts / "eval" / "perfect-information"
    folder.mkdir(parents=True)
    pd.DataFrame(
        {
            "deployment": ["static", "fixed_flown", "oracle_reach"],
            "name": [
                "Static",
                "best fixed deployment, flown within the limits (blind)",
                "per-episode oracle, reachable (perfect information)",
            ],
            "coverage_mean": [25.0, 86.25, 97.5],
            "coverage_std": [4.0, 1.5, 0.5],
        }
    ).to_csv(folder / "average.csv", index=False)
    (folder / "table.md").write_text("| deployment | raleigh |\n| --- | --- |\n| x | 1 |\n")
    manifest = {"inputs": {"cities": ["raleigh", "boston"]}, "summary": {"seconds": 300.0}}
    (folder / "manifest.json").write_text(json.dumps(manifest))
    lines = report(artifacts).splitlines()
    assert "| eval perfect-information | 5.0 min | 2 cities, 1 worker |" in lines
    section = "\n".join(lines[lines.index("## What a belief can be worth") :])
    assert "| x | 1 |" in section and "The belief-value study has not run" in section
    fixed = next(x for x in lines if "best fixed deployment, flown within the limits" in x)
    assert [c.strip(" |") for c in fixed.split(" | ")[2:4]] == ["–", "86.25 ± 1.50"]
    assert any("per-episode oracle, reachable" in x and "97.50 ± 0.50" in x for x in lines)


def test_a_resumed_training_says_its_time_is_the_rests(artifacts):
    write(artifacts, "cross-city", methods(CLEAR))
    write_model(artifacts, "sparsepilot", 0)
    manifest = artifacts / "models" / "sparsepilot" / "seed-0" / "manifest.json"
    data = json.loads(manifest.read_text())
    data["summary"] |= {"resumed_from_step": 14_000, "seconds": 90.0, "steps_per_second": 66.7}
    manifest.write_text(json.dumps(data))
    line = next(
        x for x in report(artifacts).splitlines() if x.startswith("| train sparsepilot (seed 0)")
    )
    assert "resumed at step 14,000 of 200,000" in line and "1.5 min" in line


def test_one_training_seed(artifacts):
    write(artifacts, "cross-city", methods(CLEAR, seeds=(0,)))
    write_model(artifacts, "sparsepilot", 0)
    md = report(artifacts)
    result, evidence = check(md, "SparsePilot > w/o UCB")
    assert result == "reproduces" and f"(1 seed × {len(CITIES) * N} episodes)" in evidence
    line = next(x for x in md.splitlines() if x.startswith("| cross-city coverage, SparsePilot ["))
    assert "[" not in line.split(" | ")[3]
    assert "200,000 SAC steps, 1 training seed (0)" in md


def test_models_manifests_per_seed(artifacts):
    write(artifacts, "cross-city", methods(CLEAR))
    for method, seed in [("sparsepilot", 1), ("sparsepilot", 0), ("raw-sac", 0)]:
        write_model(artifacts, method, seed, steps=300_000)
    md = report(artifacts)
    assert "policies trained in Raleigh for 300,000 SAC steps, 2 training seeds (0, 1)" in md
    assert "| train sparsepilot (seed 1) | 4.0 min |" in md
    assert "| train raw-sac (seed 0) | 2.0 min |" in md


@pytest.mark.parametrize("sign, expected", [(1, "reproduces"), (-1, "does not reproduce")])
def test_probing_and_motivation(artifacts, sign, expected):
    write(artifacts, "cross-city", methods(CLEAR))
    probing = methods(
        {
            "sparsepilot": 3.0 * sign,
            "sparsepilot-epsilon": 0.0,
            "sparsepilot-random": -3.0 * sign,
            "sparsepilot-blind": -9.0,
        }
    )
    write(artifacts, "probing", probing)
    motivation = methods({"closed-loop": 5.0 * sign, "open-loop": 0.0, "static": -5.0 * sign})
    write(artifacts, "motivation", motivation)
    md = report(artifacts)
    result, evidence = check(md, "UCB > epsilon-greedy > random probing (Table II, coverage)")
    assert result == expected
    assert (
        f"SparsePilot − SparsePilot w/ eps-greedy: "
        f"{difference(probing, 'sparsepilot', 'sparsepilot-epsilon'):+.2f} ["
    ) in evidence
    result, evidence = check(md, "closed-loop > open-loop > static (motivation, coverage)")
    assert result == expected
    # Two baselines pair per episode only: no training seeds to count.
    assert f"pp ({len(CITIES) * N} episodes)" in evidence and "seed" not in evidence


def test_fairness_needs_every_comparison(artifacts):
    write(artifacts, "cross-city", methods(CLEAR))
    better = {"fairness": 0.05, "load_variance": -3.0}
    points = [
        ({"method": m}, better if m == "sparsepilot" else {})
        for m in ("sparsepilot", "greedy", "raw-sac", "static")
    ]
    fairness = rows(points)
    write(artifacts, "fairness", fairness)
    result, evidence = check(report(artifacts), "SparsePilot best on Jain")
    assert result == "reproduces"
    jain = difference(fairness, "sparsepilot", "greedy", "fairness")
    load = difference(fairness, "static", "sparsepilot", "load_variance")
    assert f"Jain: SparsePilot − Greedy: {jain:+.3f} [" in evidence
    assert f"load variance: Static − SparsePilot: {load:+.1f} [" in evidence
    assert evidence.count("users²") == 3
    # One method fairer than SparsePilot is enough to fail the claim.
    points[1] = ({"method": "greedy"}, {"fairness": 0.1})
    write(artifacts, "fairness", rows(points))
    assert check(report(artifacts), "SparsePilot best on Jain")[0] == "does not reproduce"


@pytest.mark.parametrize(
    "gain, expected", [(5.0, "reproduces"), (-5.0, "does not reproduce"), (0.0, "within noise")]
)
def test_horizon(artifacts, gain, expected):
    write(artifacts, "cross-city", methods(CLEAR))
    points = [
        ({"method": "sparsepilot", "variant": f"T={t}", "horizon": t}, {"coverage": gain * t})
        for t in (1, 3, 5)
    ]
    frame = rows(points, noise=3.0)
    write(artifacts, "horizon", frame)
    result, evidence = check(report(artifacts), "coverage rises with the horizon")
    assert result == expected
    means = frame.groupby("horizon")["coverage"].mean()
    assert f"T=1: {means[1]:.2f} %, T=3: {means[3]:.2f} %, T=5: {means[5]:.2f} %" in evidence
    assert f"T=5 − T=1: {means[5] - means[1]:+.2f} [" in evidence


@pytest.mark.parametrize(
    "curve, expected",
    [
        (np.sqrt, "reproduces"),  # rises, then flattens: the paper's shape
        (np.square, "does not reproduce"),  # rises ever faster
        (lambda u: -np.sqrt(u), "does not reproduce"),  # falls with the budget
    ],
)
def test_budget_is_judged_on_its_shape_and_sign(artifacts, curve, expected):
    write(artifacts, "cross-city", methods(CLEAR))
    reports = [2.0, 6.0, 10.0, 16.0, 24.0]  # written out of order on purpose
    points = [
        (
            {"method": "sparsepilot", "variant": f"b{i}", "measurements": m},
            {"coverage": 30 * curve(m / 24)},
        )
        for i, m in enumerate(reports[::-1])
    ]
    write(artifacts, "budget", rows(points, cities=("raleigh",)))
    result, evidence = check(report(artifacts), "coverage rises with the probing budget")
    assert result == expected
    low = 30 * (curve(10 / 24) - curve(2 / 24)) / 8
    high = 30 * (curve(1.0) - curve(10 / 24)) / 14
    # The per-slope means carry the episodes' noise; the true slopes are within a little.
    printed = evidence.split("10.0 reports: ")[1]
    assert float(printed.split(" [")[0]) == pytest.approx(low, abs=0.5)
    assert float(evidence.split("24.0 reports: ")[1].split(" pp")[0]) == pytest.approx(
        high, abs=0.5
    )
    assert "from 2.0 to 10.0 reports" in evidence and f"(3 seeds × {N} episodes)" in evidence
    # The summary gives the deciding part: a falling curve says so.
    assert ("coverage falls with the budget" in report(artifacts)) == (low < 0)


def test_budget_pairs_the_papers_default_point(artifacts):
    """The paper's 89.60 % is at its default budget: it stands beside ours at K_c = 3,
    K_u = 2, not beside the sweep's best point."""
    write(artifacts, "cross-city", methods(CLEAR))
    manifest = artifacts / "eval" / "cross-city" / "manifest.json"
    data = json.loads(manifest.read_text())
    data["params"]["probing"] = {"cells_per_step": 3, "users_per_cell": 2}
    manifest.write_text(json.dumps(data))
    points = [
        ({"method": "sparsepilot", "variant": name, "measurements": m}, {"coverage": c})
        for name, m, c in (("Kc=1,Ku=2", 7.0, 20.0), ("Kc=3,Ku=2", 22.0, 5.0), ("Kc=6,Ku=4", 50, 1))
    ]
    frame = rows(points, cities=("raleigh",))
    write(artifacts, "budget", frame)
    line = next(
        x for x in report(artifacts).splitlines() if x.startswith("| budget study, the default")
    )
    ours = frame[frame["variant"] == "Kc=3,Ku=2"]["coverage"].mean()
    assert "Raleigh, the default budget (Kc=3,Ku=2)" in line
    assert f"| 89.60 | {ours:.2f}" in line


def _robustness_frame(noise_cost: float, delay_cost: float, noise: float = 1.0) -> pd.DataFrame:
    points = [
        (
            {"method": "sparsepilot", "impairment": "rss_noise_db", "level": x},
            {"coverage": -noise_cost * x / 6},
        )
        for x in (0.0, 2.0, 6.0)
    ] + [
        (
            {"method": "sparsepilot", "impairment": "delay_steps", "level": float(x)},
            {"coverage": -noise_cost - delay_cost * x / 2},
        )
        for x in (0, 1, 2)
    ]
    return rows(points, cities=("raleigh",), noise=noise)


@pytest.mark.parametrize(
    "delay_cost, expected", [(3.0, "reproduces"), (-3.0, "does not reproduce")]
)
def test_robustness_delay_costs_more(artifacts, delay_cost, expected):
    write(artifacts, "cross-city", methods(CLEAR))
    frame = _robustness_frame(0.6, delay_cost)
    write(artifacts, "robustness", frame)
    md = report(artifacts)
    result, evidence = check(md, "report delay costs more than RSS noise")
    assert result == expected
    by = frame.groupby(["impairment", "level"])["coverage"].mean()
    clean, noisy, late = by["rss_noise_db", 0.0], by["rss_noise_db", 6.0], by["delay_steps", 2.0]
    assert f"clean − 2-step delay: {clean - late:+.2f} [" in evidence
    assert f"(clean − 2-step delay) − (clean − 6 dB noise): {noisy - late:+.2f} [" in evidence
    assert "the paper +3.27 pp" in evidence  # (89.60 - 86.23) - (89.60 - 89.50)
    line = next(x for x in md.splitlines() if x.startswith("| robustness: 2-step delay"))
    assert f"{late:.2f}" in line


@pytest.mark.parametrize(
    "noise_cost, noise, expected",
    [
        (0.6, 1.0, "reproduces"),  # a small cost, tightly measured: equivalent within 2 pp
        (6.0, 1.0, "does not reproduce"),  # a cost far outside the margin
        (0.6, 40.0, "underpowered"),  # too noisy to tell either way
    ],
)
def test_rss_noise_is_tested_for_equivalence(artifacts, noise_cost, noise, expected):
    """ "Noise barely matters" is a claim of no effect: two one-sided tests within the
    stated margin, not a test of a difference."""
    write(artifacts, "cross-city", methods(CLEAR))
    frame = _robustness_frame(noise_cost, 3.0, noise)
    write(artifacts, "robustness", frame)
    result, evidence = check(report(artifacts), "RSS noise barely matters")
    assert result == expected
    by = frame.groupby(["impairment", "level"])["coverage"].mean()
    assert f"clean − 6 dB noise: {by['rss_noise_db', 0.0] - by['rss_noise_db', 6.0]:+.2f} [" in (
        evidence
    )
    assert "90 % interval, two one-sided tests" in evidence


def test_an_interval_holding_the_papers_effect_is_underpowered(artifacts):
    """An ordering whose interval holds both zero and the paper's difference cannot tell
    them apart: underpowered, with the seeds that would resolve it."""
    write(
        artifacts,
        "cross-city",
        methods(CLEAR | {"sparsepilot": 6.5, "sparsepilot-random": 6.0}, noise=40.0),
    )
    result, evidence = check(report(artifacts), "SparsePilot > w/o UCB")
    assert result == "underpowered"
    assert "the paper +4.78 pp" in evidence
    assert "training seeds would resolve it" in evidence or "more episodes" in evidence


def test_no_cross_city_run_is_an_error(artifacts):
    from sparsepilot.errors import ArtifactError

    with pytest.raises(ArtifactError, match="cross-city"):
        report(artifacts)


def test_the_fidelity_section_pairs_the_methods_at_each_fidelity(tmp_path):
    from sparsepilot.report.sections import fidelity_section as _fidelity

    # At the sparse maps SparsePilot leads Greedy by 10 pp; at the converged ones by 1.
    sparse = methods({"sparsepilot": 10.0, "raw-sac": 3.0, "greedy": 0.0, "static": -20.0})
    dense = methods({"sparsepilot": 41.0, "raw-sac": 40.5, "greedy": 40.0, "static": 20.0})
    write(
        tmp_path,
        "fidelity",
        pd.concat([sparse.assign(variant="paper-100000"), dense.assign(variant="converged")]),
    )
    lines = _fidelity(tmp_path)
    header = next(line for line in lines if "SparsePilot − Greedy" in line)
    column = header.strip("| ").split(" | ").index("SparsePilot − Greedy")
    intervals = {
        cells[0]: cells[column]
        for line in lines
        if line.startswith("| ") and "[" in line
        for cells in [line.strip("| ").split(" | ")]
    }
    assert set(intervals) == {"paper-100000", "converged"}
    assert intervals["paper-100000"].startswith("+10.")
    assert intervals["converged"].startswith("+1.")


def test_the_summary_comes_first_and_pastes_no_prose(artifacts):
    """The first screen: the scope, the verdicts' tally, one line per claim with its
    deciding numbers, the largest differences at the paper's setting; nothing hand-written
    is pasted into the generated report."""
    cross = methods(CLEAR)
    write(artifacts, "cross-city", cross)
    md = report(artifacts)
    assert md.index("## Summary") < md.index("## The claims") < md.index("## The paper's numbers")
    summary = md.split("## Summary")[1].split("## The claims")[0]
    claims = shape(md)
    assert f"on {len(claims)} claims" in summary
    for claim, (verdict, _) in claims.items():
        assert f"| {claim} | {verdict} |" in summary
    home = cross[(cross.method == "sparsepilot") & (cross.city == "raleigh")]["coverage"].mean()
    assert (
        "SparsePilot in Raleigh (the training city), the paper's default setting "
        f"(cross-city study): {home:.2f} [" in summary
    )
    assert "the paper 89.60 %" in summary
    assert "not run (DVC stages `experiment@default`, `experiments-summary`)" in summary
    assert "## What differs" not in md


def test_the_generalisation_claim_pairs_the_training_city_with_the_others(artifacts):
    from sparsepilot.evaluation.gaps import training_city_gap

    cross = methods(CLEAR)
    cross.loc[cross.city == "raleigh", "coverage"] += 31.0  # the paper's training-city advantage
    write(artifacts, "cross-city", cross)
    result, evidence = check(report(artifacts), "strong cross-scene generalisation")
    gap = training_city_gap(cross, "sparsepilot", "raleigh")
    assert f"{gap.mean:+.2f} [" in evidence and "the paper +30.94 pp" in evidence
    assert result == "reproduces"
    write(artifacts, "cross-city", methods(CLEAR))
    assert check(report(artifacts), "strong cross-scene generalisation")[0] == "does not reproduce"
