"""The DVC pipeline end to end, offline: the quickstart project (the quick profile).

A copy of the repository (:func:`sparsepilot.quickstart.quickstart_project`) runs
``dvc repro`` from the shared Sionna scenes: every figure
and table must appear, and a second ``dvc repro`` must do nothing. Slow (minutes):
marked ``slow``; skipped without DVC or the shared scenes.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml
from required import skip_or_fail

from sparsepilot.evaluation.stats import VERDICTS
from sparsepilot.figures import FIGURES
from sparsepilot.quickstart import quickstart_project
from sparsepilot.report.sections import NUMBERS_HEADING

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]
SCENES = Path(os.environ.get("SPARSEPILOT_SHARED", REPO.parent / "shared")) / "scenes"


def _run(args: list[str], cwd: Path) -> str:
    done = subprocess.run(args, cwd=cwd, capture_output=True, text=True)
    assert done.returncode == 0, f"{' '.join(args)} failed:\n{done.stdout}\n{done.stderr}"
    return done.stdout


@pytest.fixture(scope="module")
def project(tmp_path_factory) -> Path:
    if shutil.which("dvc") is None or shutil.which("git") is None:
        skip_or_fail("dvc or git is not installed")
    if not SCENES.is_dir():
        skip_or_fail(f"shared scenes not present: {SCENES}")
    root = quickstart_project(REPO, tmp_path_factory.mktemp("pipeline") / "repo", SCENES).root
    _run(["dvc", "repro"], root)
    return root


def test_every_figure_and_table_appears(project):
    for name in FIGURES:
        stem = project / "paper_figures" / name
        assert any(stem.with_suffix(s).is_file() for s in (".png", ".md")), name
    for study in (
        "cross-city",
        "probing",
        "fairness",
        "motivation",
        "horizon",
        "budget",
        "robustness",
        "fidelity",
    ):
        assert (project / "artifacts" / "eval" / study / "tables.md").is_file(), study
    report = (project / "REPRODUCTION.md").read_text()
    # The summary comes first, then the claims, then the numbers at the same setting.
    headings = [line for line in report.splitlines() if line.startswith("## ")]
    assert headings[:3] == ["## Summary", "## The claims", NUMBERS_HEADING], headings
    assert "paper_figures/cross_city.png" in report
    # Every claim carries a verdict from its interval (one seed in the quick profile).
    claims = report.split("## The claims", 1)[1].split("\n## ", 1)[0]
    assert any(f"| {v} |" in claims or f"**{v}**" in claims for v in VERDICTS), claims
    assert "episodes)" in claims  # each check prints the pairs it used


def test_every_learned_method_is_trained_and_evaluated_per_seed(project):
    import pandas as pd

    params = yaml.safe_load((project / "pipeline" / "profiles" / "quick.yaml").read_text())
    seeds = params["sac"]["seeds"]
    for method in ("sparsepilot", "sparsepilot-random", "raw-sac", "sparsepilot-tuned"):
        for seed in seeds:
            assert (
                project / "artifacts" / "models" / method / f"seed-{seed}" / "model.zip"
            ).is_file(), (method, seed)
    frame = pd.read_parquet(project / "artifacts" / "eval" / "cross-city" / "episodes.parquet")
    learned = frame[frame["method"] == "sparsepilot"]
    assert sorted(learned["train_seed"].unique()) == seeds
    assert (frame.loc[frame["method"] == "static", "train_seed"] == -1).all()


def test_metrics_and_plots_are_declared(project):
    shown = _run(["dvc", "metrics", "show"], project)
    assert "cross-city/metrics/sparsepilot.json" in shown
    plots = _run(["dvc", "plots", "show", "--json"], project)
    for name in (
        "cross_city",
        "training_reward",
        "training_losses",
        "horizon",
        "budget",
        "robustness",
    ):
        assert name in plots, name


def test_a_second_repro_is_a_no_op(project):
    status = _run(["dvc", "status"], project)
    assert "up to date" in status, status
    again = _run(["dvc", "repro"], project)
    assert "Running stage" not in again, again


def test_a_profile_value_is_a_dvc_parameter(project):
    import json

    profile = project / "pipeline" / "profiles" / "quick.yaml"
    original = profile.read_text()
    profile.write_text(original.replace("total_steps: 1000", "total_steps: 999"))
    try:
        diff = json.loads(_run(["dvc", "params", "diff", "--json"], project))
        changed = set(json.loads(_run(["dvc", "status", "--json"], project)))
    finally:
        profile.write_text(original)
    shown = diff["pipeline/profiles/quick.yaml"]["sac.total_steps"]
    assert (shown["old"], shown["new"]) == (1000, 999)
    stages = {name.split("@")[0] for name in changed}
    assert "train" in stages and not stages & {"fetch", "scene", "radiomap"}, stages


def test_a_code_change_reruns_exactly_the_stages_that_depend_on_it(project):
    import json

    def touched(path: str) -> set[str]:
        file = project / path
        original = file.read_text()
        file.write_text(original + "\n# touched\n")
        try:
            changed = set(json.loads(_run(["dvc", "status", "--json"], project)))
        finally:
            file.write_text(original)
        return {name.split("@")[0] for name in changed}

    # The reward shapes training and every rollout (and the stages importing the env);
    # scenes and maps do not move. Each stage's code is its imports (tests/test_dvc_deps.py).
    stages = touched("sparsepilot/env/reward.py")
    assert {"train", "eval", "theory", "belief-value"} <= stages, stages
    assert not stages & {"fetch", "scene", "radiomap"}, stages
    assert touched("sparsepilot/report/claims.py") == {"report"}
    # An interval is the evaluation's: no model is trained again for it.
    stages = touched("sparsepilot/evaluation/stats.py")
    assert {"eval", "belief-value"} <= stages, stages
    assert not stages & {"train", "belief-value-models"}, stages
