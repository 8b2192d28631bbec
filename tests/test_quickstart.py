"""The quickstart project: a copy of the repository pointed at the quick profile.

Running it (``dvc repro``, minutes) is ``test_pipeline.py``'s job; here only the project
it is made into, and the errors of bad input.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
import yaml
from required import skip_or_fail
from typer.testing import CliRunner

from sparsepilot.cli import app
from sparsepilot.errors import ArtifactError, ConfigError
from sparsepilot.quickstart import quickstart_project

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _git_installed():
    if shutil.which("git") is None:
        skip_or_fail("git is not installed")


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    if shutil.which("git") is None:
        skip_or_fail("git is not installed")
    return quickstart_project(REPO, tmp_path_factory.mktemp("qs") / "quick", REPO / "tests")


def test_the_project_runs_the_quick_profile_on_its_cities(project):
    root = project.root
    run = yaml.safe_load((root / "pipeline" / "run.yaml").read_text())
    assert run["profile"] == "quick"
    assert run["belief_value"] == ["default"]
    assert run["experiments"] == ["default"]
    assert run["scenes"] == {"source": "scene", "args": f"--scene-dir {(REPO / 'tests').resolve()}"}
    quick = yaml.safe_load((REPO / "pipeline" / "profiles" / "quick.yaml").read_text())
    params = yaml.safe_load((root / "pipeline" / "params.yaml").read_text())
    assert params["eval"]["cities"] == quick["eval"]["cities"]
    # Every other parameter is the repository's own.
    original = yaml.safe_load((REPO / "pipeline" / "params.yaml").read_text())
    original["eval"]["cities"] = quick["eval"]["cities"]
    assert params == original


def test_the_project_is_the_code_without_the_full_runs_outputs(project):
    root = project.root
    assert (root / "dvc.yaml").read_bytes() == (REPO / "dvc.yaml").read_bytes()
    assert (root / "sparsepilot" / "quickstart.py").is_file()
    for output in ("dvc.lock", "REPRODUCTION.md", "paper_figures", "artifacts"):
        assert not (root / output).exists(), output
    assert project.report == root / "REPRODUCTION.md"
    assert project.figures == root / "paper_figures"
    status = subprocess.run(
        ["git", "status", "--porcelain"], cwd=root, capture_output=True, text=True, check=True
    ).stdout
    assert status == ""  # committed: DVC needs a git repository


def test_a_second_call_resumes_the_same_project(project):
    marker = project.root / "pipeline" / "run.yaml"
    before = marker.read_bytes()
    again = quickstart_project(REPO, project.root)
    assert again == project and marker.read_bytes() == before


def test_an_existing_folder_that_is_not_a_project_is_refused(tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    with pytest.raises(ArtifactError, match="is not a quickstart project"):
        quickstart_project(REPO, tmp_path / "mine")
    assert [p.name for p in (tmp_path / "mine").iterdir()] == ["notes.txt"]


def test_a_folder_without_the_pipeline_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="no dvc.yaml"):
        quickstart_project(tmp_path, tmp_path / "quick")
    assert not (tmp_path / "quick").exists()


def test_the_cli_names_a_missing_scene_folder_and_writes_nothing(tmp_path):
    result = CliRunner().invoke(
        app,
        [
            "quickstart",
            "--repo",
            str(REPO),
            "--out",
            str(tmp_path / "quick"),
            "--scene-dir",
            str(tmp_path / "nowhere"),
        ],
    )
    assert result.exit_code == 1
    assert "--scene-dir" in result.output and "no such folder" in result.output
    assert list(tmp_path.iterdir()) == []
