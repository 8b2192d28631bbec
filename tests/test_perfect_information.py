"""The perfect-information study (``sparsepilot.studies.perfect_information``): the same
tables whether a city runs in the driver or in a worker process, its artifact and
manifest, and its parameters reaching it."""

import json

import pandas as pd
import pytest

from sparsepilot.artifacts import ArtifactLayout, verify_artifact
from sparsepilot.errors import ConfigError
from sparsepilot.executor import ProcessExecutor, SerialExecutor
from sparsepilot.studies.perfect_information import DEPLOYMENTS, city_inputs, run_city
from sparsepilot.studies.registry import run_study
from sparsepilot.studies.result import StudyRequest


@pytest.fixture(scope="module")
def coarse(small):
    """The test town's parameters with a coarse lattice and few training episodes."""
    return small.replace(
        "perfect_information",
        train_episodes=3,
        lattice_xy_m=250.0,
        lattice_z_m=40.0,
        time_limit_s=1.0,
    )


def test_a_city_is_a_task_with_the_same_result_on_every_executor(town_artifacts, coarse):
    shared = city_inputs(
        coarse, ArtifactLayout(town_artifacts), ["town"], episodes=2, seed=coarse.eval.seed
    )
    [here] = SerialExecutor().map(run_city, ["town"], names=["town"], shared=shared)
    [there] = ProcessExecutor(1).map(run_city, ["town"], names=["town"], shared=shared)
    pd.testing.assert_frame_equal(here.episodes, there.episodes)
    pd.testing.assert_frame_equal(here.placements, there.placements)
    assert list(here.episodes.columns) == ["city", "seed", *DEPLOYMENTS]
    assert here.episodes["seed"].tolist() == [coarse.eval.seed, coarse.eval.seed + 1]
    # A UAV can only add coverage to what the BSs give.
    for deployment in ("static", "fixed", "fixed_flown", "oracle", "oracle_reach"):
        assert (here.episodes[deployment] >= here.episodes["bs"]).all(), deployment
    caption, coverage = here.tables[0]
    assert caption.startswith("town: fidelity paper") and here.seconds > 0
    assert "BSs alone" in coverage["deployment"].tolist()


def test_the_study_writes_its_tables_with_a_manifest_of_its_parameters(
    town_artifacts, coarse, tmp_path
):
    layout = ArtifactLayout(tmp_path)
    for folder in ("scenes", "radiomaps"):
        (tmp_path / folder).symlink_to(town_artifacts / folder)
    result = run_study(
        coarse,
        layout,
        SerialExecutor(),
        StudyRequest("perfect-information", cities=("town",), episodes=2),
    )
    assert result.directory == layout.eval("perfect-information")
    manifest = verify_artifact(result.directory)
    assert {"episodes.csv", "summary.csv", "average.csv", "placements.csv", "table.md"} <= set(
        manifest["files"]
    )
    assert manifest["stage"] == "perfect-information" and manifest["package_version"]
    assert set(manifest["inputs"]["scenes"]) == {"town"}
    # The knobs of params.yaml reach the study and its record.
    assert manifest["params"]["perfect_information"]["train_episodes"] == 3
    assert manifest["summary"]["lattice_m"] == [250.0, 40.0]
    assert "optimised on 3 other episodes (seeds from 5000)" in result.tables[-1][0]
    assert "fixed placements optimised on 3 others (5000..5002)" in result.tables[0][0]
    assert "lattice 250 m x 40 m" in result.tables[0][0]
    average = pd.read_csv(result.directory / "average.csv")
    assert average["deployment"].tolist() == list(DEPLOYMENTS)
    assert json.loads((result.directory / "manifest.json").read_text())["summary"][
        "city_seconds"
    ].keys() == {"town"}


def test_training_episodes_that_overlap_the_evaluation_are_refused(coarse, tmp_path):
    overlapping = coarse.replace("perfect_information", train_seed=coarse.eval.seed + 1)
    with pytest.raises(
        ConfigError,
        match=r"perfect_information.train_seed = 1001 is invalid"
        r".*set it past 1001",
    ):
        run_study(
            overlapping,
            ArtifactLayout(tmp_path),
            SerialExecutor(),
            StudyRequest("perfect-information", cities=("town",), episodes=2),
        )
    assert not any(tmp_path.iterdir())  # nothing written
