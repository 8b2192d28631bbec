"""Every belief-value configuration (``pipeline/profiles/belief-value-*.yaml``) is a valid
override of the parameters, and the pipeline runs each one."""

import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from belief_value_models import configurations, params_of  # noqa: E402


@pytest.mark.parametrize("config", configurations())
def test_a_configuration_overrides_valid_parameters(config):
    params = params_of(config, "full", None)
    assert params.sac.seeds == params.sac.seeds[:2]
    if config != "default":
        changes = yaml.safe_load((ROOT / "pipeline" / "profiles"
                                  / f"belief-value-{config}.yaml").read_text())
        for section, values in changes.items():
            for key, value in values.items():
                got = getattr(getattr(params, section), key)
                assert (list(got) if isinstance(got, tuple) else got) == value, (section, key)


def test_the_pipeline_runs_every_configuration():
    run = yaml.safe_load((ROOT / "pipeline" / "run.yaml").read_text())
    assert sorted(run["belief_value"]) == sorted(configurations())


def test_an_evaluation_without_its_models_names_the_stage_that_trains_them(tmp_path):
    from belief_value import run

    from sparsepilot.artifacts import ArtifactLayout

    with pytest.raises(SystemExit, match=r"no sparsepilot model for seed 0: run 'python "
                                         r"benchmarks/belief_value_models.py --config uniform'"):
        run("uniform", "quick", None, 1, ArtifactLayout(tmp_path))
    assert not (tmp_path / "eval").exists()  # nothing half-written
