"""The study registry (``sparsepilot.studies.registry``), the executor helper, and the
belief-value study end to end on the test town: a configuration's trainings, its
evaluation and the summary across configurations."""

import json

import pandas as pd
import pytest

from sparsepilot.artifacts import ArtifactLayout, verify_artifact
from sparsepilot.errors import ArtifactError, ConfigError
from sparsepilot.evaluation.studies import STUDY_NAMES
from sparsepilot.executor import ProcessExecutor, SerialExecutor
from sparsepilot.studies.belief_training import train_configuration
from sparsepilot.studies.executors import executor_for, makespan
from sparsepilot.studies.registry import STUDIES, run_study
from sparsepilot.studies.result import StudyRequest


def test_the_registry_holds_every_study():
    assert list(STUDIES)[: len(STUDY_NAMES)] == list(STUDY_NAMES)
    assert {"theory", "perfect-information", "belief-value", "belief-value-summary"} <= set(STUDIES)
    fields = set(StudyRequest.__dataclass_fields__) - {"study", "progress"}
    assert all(entry.reads <= fields for entry in STUDIES.values())


def test_a_request_names_the_choices_it_makes():
    assert StudyRequest("theory").given() == set()
    assert StudyRequest("x", cities=("a",), logs=False, seed=0).given() == {
        "cities",
        "logs",
        "seed",
    }


@pytest.mark.parametrize(
    ("request_", "fragment"),
    [
        (StudyRequest("nosuch"), "no study is named 'nosuch'; the studies: cross-city, "),
        (StudyRequest("theory", methods=("static",)), "the theory study takes no methods"),
        (StudyRequest("belief-value-summary", episodes=3), "takes no episodes (its choices: none)"),
        (StudyRequest("cross-city", belief_config="uniform"), "takes no belief_config"),
    ],
)
def test_a_study_refuses_what_it_does_not_read(params, tmp_path, request_, fragment):
    with pytest.raises(ConfigError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        run_study(params, ArtifactLayout(tmp_path), SerialExecutor(), request_)
    assert not any(tmp_path.iterdir())


def test_the_options_choose_the_executor_over_the_parameters(params):
    assert executor_for(params).describe() == {"kind": "processes", "workers": 2}
    assert executor_for(params, jobs=1).kind == "serial"
    assert executor_for(params, jobs=3).describe() == {"kind": "processes", "workers": 3}
    serial = params.replace("executor", kind="serial")
    assert executor_for(serial).kind == "serial"


def test_makespan_schedules_the_longest_first():
    assert makespan([1.0, 4.0, 2.0, 3.0], 2) == 5.0  # 4 + 1 and 3 + 2
    assert makespan([5.0], 4) == 5.0


def test_the_summary_needs_an_evaluated_configuration(params, tmp_path):
    with pytest.raises(
        ArtifactError,
        match=r"run 'sparsepilot eval --study belief-value "
        r"--belief-config default' first",
    ):
        run_study(
            params, ArtifactLayout(tmp_path), SerialExecutor(), StudyRequest("belief-value-summary")
        )
    assert not any(tmp_path.iterdir())


@pytest.fixture(scope="module")
def town_params(small):
    return small.replace("sac", train_city="town", seeds=(0,), total_steps=60)


@pytest.fixture(scope="module")
def configured(town_artifacts, town_params, tmp_path_factory):
    """A main artifact root with the test town, and the default configuration trained."""
    root = tmp_path_factory.mktemp("belief-value")
    for folder in ("scenes", "radiomaps"):
        (root / folder).symlink_to(town_artifacts / folder)
    trained = train_configuration(town_params, ArtifactLayout(root), ProcessExecutor(2), "default")
    return root, trained


def test_a_configuration_trains_its_models_once(configured, town_params):
    root, first = configured
    layout = ArtifactLayout(root)
    models = layout.experiments("belief-value-default")
    assert first.directory == models.root / "models"
    caption, table = first.tables[0]
    assert table[["method", "seed"]].values.tolist() == [
        ["sparsepilot", 0],
        ["sparsepilot-noinfo", 0],
    ]
    assert table["model"].str.startswith("trained in").all()
    for method in ("sparsepilot", "sparsepilot-noinfo"):
        manifest = json.loads((models.model(method, 0) / "manifest.json").read_text())
        assert manifest["summary"]["steps"] == 60 and manifest["inputs"]["city"] == "town"
    again = train_configuration(town_params, layout, SerialExecutor(), "default")
    assert (again.tables[0][1]["model"] == "already trained").all()


def test_a_configuration_is_evaluated_and_summarised(configured, town_params):
    root, _ = configured
    layout = ArtifactLayout(root)
    result = run_study(
        town_params,
        layout,
        SerialExecutor(),
        StudyRequest("belief-value", episodes=2, belief_config="default"),
    )
    assert result.directory == layout.eval("belief-value") / "default"
    manifest = verify_artifact(result.directory)
    assert manifest["stage"] == "belief-value" and manifest["inputs"]["config"] == "default"
    assert manifest["params"]["belief_value"] == {"train_seeds": 2}
    assert set(manifest["inputs"]["models"]) == {"sparsepilot", "sparsepilot-noinfo"}
    episodes = pd.read_parquet(result.directory / "episodes.parquet")
    assert sorted(episodes["method"].unique()) == [
        "sparsepilot",
        "sparsepilot-blind",
        "sparsepilot-noinfo",
        "static",
    ]
    caption, contrasts = result.tables[-1]
    assert contrasts["seeds x episodes"].tolist() == ["1 x 2", "1 x 2"]

    summary = run_study(town_params, layout, SerialExecutor(), StudyRequest("belief-value-summary"))
    values = pd.read_csv(summary.directory / "values.csv")
    assert list(values.columns) == [
        "config",
        "contrast",
        "method",
        "reference",
        "mean_pp",
        "low_pp",
        "high_pp",
        "seeds",
        "episodes",
        "verdict",
    ]
    assert values["config"].tolist() == ["default", "default"]
    manifest = verify_artifact(summary.directory)
    assert manifest["stage"] == "belief-value-summary"
    assert set(manifest["inputs"]["episodes"]) == {"default"}
    assert "| default | value of the belief" in (summary.directory / "table.md").read_text()
