"""Every belief-value configuration (``pipeline/profiles/belief-value-*.yaml``) is a valid
override of the parameters, the pipeline runs each one, and the study refuses what it
cannot run (``sparsepilot.studies.belief_configs``, ``.belief_value``)."""

from pathlib import Path

import pytest
import yaml

from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.config import load_params
from sparsepilot.errors import ArtifactError, ConfigError
from sparsepilot.executor import SerialExecutor
from sparsepilot.studies.belief_configs import configuration_params, configurations
from sparsepilot.studies.registry import run_study
from sparsepilot.studies.result import StudyRequest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("config", configurations())
def test_a_configuration_overrides_valid_parameters(config):
    params = configuration_params(load_params(profile="full"), config)
    assert params.sac.seeds == load_params().sac.seeds[:2]
    if config != "default":
        changes = yaml.safe_load(
            (ROOT / "pipeline" / "profiles" / f"belief-value-{config}.yaml").read_text()
        )
        for section, values in changes.items():
            for key, value in values.items():
                got = getattr(getattr(params, section), key)
                assert (list(got) if isinstance(got, tuple) else got) == value, (section, key)


def test_the_pipeline_runs_every_configuration():
    run = yaml.safe_load((ROOT / "pipeline" / "run.yaml").read_text())
    assert sorted(run["belief_value"]) == sorted(configurations())


def test_a_configuration_trains_the_seeds_the_parameters_say(params):
    assert (
        configuration_params(params.replace("belief_value", train_seeds=1), "uniform").sac.seeds
        == params.sac.seeds[:1]
    )
    with pytest.raises(
        ConfigError,
        match=r"no belief-value configuration is named 'nosuch'; "
        r"the configurations: default, ",
    ):
        configuration_params(params, "nosuch")


def test_an_evaluation_without_its_models_names_the_stage_that_trains_them(tmp_path):
    with pytest.raises(
        ArtifactError,
        match=r"no sparsepilot model for seed 0: run "
        r"'sparsepilot train --belief-config uniform'",
    ):
        run_study(
            load_params(profile="quick"),
            ArtifactLayout(tmp_path),
            SerialExecutor(),
            StudyRequest("belief-value", episodes=1, belief_config="uniform"),
        )
    assert not any(tmp_path.iterdir())  # nothing half-written, not even the links


def test_the_study_needs_a_configuration(tmp_path):
    with pytest.raises(ConfigError, match="evaluates one configuration; name one of default"):
        run_study(
            load_params(), ArtifactLayout(tmp_path), SerialExecutor(), StudyRequest("belief-value")
        )
