"""params.yaml -> frozen, validated dataclasses."""

from __future__ import annotations

import dataclasses

import pytest
import yaml

from sparsepilot.config import apply_overrides, default_params_path, load_params, params_from_dict
from sparsepilot.errors import ConfigError


def _raw() -> dict:
    return yaml.safe_load(default_params_path().read_text())


def test_defaults_are_the_papers_numbers(params):
    assert params.radio.carrier_frequency_hz == 3.5e9
    assert params.radio.tx_power_dbm == 44.0
    assert params.radio.samples_per_tx == 100_000
    assert params.radio.rss_clip_dbm == (-140.0, -20.0)
    assert params.coverage.threshold_dbm == -90.0
    assert params.episode.n_users == 150 and params.episode.n_uavs == 5
    assert params.probing.cells_per_step * params.probing.users_per_cell * \
        params.episode.horizon == 30
    assert params.reward.w_invalid == 30.0
    assert params.sac.net_arch == (256, 256) and params.sac.gamma == 0.95
    assert params.scene.region_bounds == (-1000.0, -1000.0, 1000.0, 1000.0)


def test_params_are_frozen(params):
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.radio.tx_power_dbm = 10.0  # type: ignore[misc]


@pytest.mark.parametrize("section, name, value, fragment", [
    ("radio", "cell_size_m", -5, "radio.cell_size_m = -5"),
    ("radio", "fidelity", "exact", "'paper', 'converged'"),
    ("radio", "rss_clip_dbm", [-20, -140], "low < high"),
    ("scene", "min_osm_coverage", 1.5, "(0, 1]"),
    ("scene", "building_material", "concrete", "ITU-R P.2040"),
    ("episode", "n_users", 2.5, "integer"),
    ("los", None, None, None),
])
def test_bad_values_name_the_parameter(section, name, value, fragment):
    data = _raw()
    if name is None:
        data["radio"]["los"] = "yes"
        fragment = "radio.los"
    else:
        data[section][name] = value
    with pytest.raises(ConfigError, match=None) as info:
        params_from_dict(data)
    assert fragment in str(info.value)


def test_unknown_and_missing_keys():
    data = _raw()
    data["scene"]["colour"] = "red"
    with pytest.raises(ConfigError, match="scene.colour"):
        params_from_dict(data)
    data = _raw()
    del data["reward"]["w_load"]
    with pytest.raises(ConfigError, match="reward.w_load"):
        params_from_dict(data)
    data = _raw()
    del data["sac"]
    with pytest.raises(ConfigError, match="missing section"):
        params_from_dict(data)


def test_overrides(params):
    changed = apply_overrides(params, ["scene.fetch_margin_m=200", "radio.fidelity=converged"])
    assert changed.scene.fetch_margin_m == 200.0
    assert changed.radio.fidelity == "converged"
    assert params.scene.fetch_margin_m == 150.0  # the original is untouched
    for bad in ("scene.fetch_margin_m", "nosuch.x=1", "scene.nosuch=1", "radio.max_depth=9"):
        with pytest.raises(ConfigError):
            apply_overrides(params, [bad])


def test_missing_or_broken_file(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_params(tmp_path / "none.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("scene: [unclosed")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_params(broken)
