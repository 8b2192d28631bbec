"""params.yaml -> frozen, validated (pydantic) dataclasses."""

from __future__ import annotations

import dataclasses
import json
import pickle
import typing

import pytest
import yaml

from sparsepilot.config import (
    AntennaPattern,
    Polarization,
    RewardParams,
    apply_overrides,
    default_params_path,
    load_params,
    params_from_dict,
)
from sparsepilot.env.network import LOAD_USERS
from sparsepilot.errors import ConfigError
from sparsepilot.propagation.antenna import PATTERNS


def _raw() -> dict:
    return yaml.safe_load(default_params_path().read_text())


def test_defaults_are_the_papers_numbers(params):
    assert params.radio.carrier_frequency_hz == 3.5e9
    assert params.radio.tx_power_dbm == 44.0
    assert params.radio.samples_per_tx == 100_000
    assert params.radio.rss_clip_dbm == (-140.0, -20.0)
    assert params.coverage.threshold_dbm == -90.0
    assert params.episode.n_users == 150 and params.episode.n_uavs == 5
    assert (
        params.probing.cells_per_step * params.probing.users_per_cell * params.episode.horizon == 30
    )
    assert params.reward.w_invalid == 30.0
    assert params.sac.net_arch == (256, 256) and params.sac.gamma == 0.95
    assert params.scene.region_bounds == (-1000.0, -1000.0, 1000.0, 1000.0)


def test_params_are_frozen(params):
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.radio.tx_power_dbm = 10.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "section, name, value, fragment",
    [
        ("radio", "cell_size_m", -5, "radio.cell_size_m = -5"),
        ("radio", "fidelity", "exact", "'paper', 'converged'"),
        ("radio", "rss_clip_dbm", [-20, -140], "low < high"),
        ("scene", "min_osm_coverage", 1.5, "(0, 1]"),
        ("scene", "building_material", "concrete", "ITU-R P.2040"),
        ("episode", "n_users", 2.5, "integer"),
        ("los", None, None, None),
    ],
)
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


# Every section: a bad value, and what the message must say besides the key and the value.
BAD_VALUES = [
    ("scene", "region_half_size_m", 0, "> 0"),
    ("scene", "fetch_margin_m", -1.0, ">= 0"),
    ("scene", "overpass_date", "yesterday", "ISO 8601"),
    ("scene", "max_building_height_m", 1.0, "greater than scene.min_building_height_m"),
    ("scene", "ground_material", "itu_concrete", "another material"),
    ("scene", "building_material", "itu_cheese", "itu_concrete"),
    ("scene", "level_height_m", float("nan"), "a finite number"),
    ("scene", "level_height_m", True, "a number"),
    ("radio", "carrier_frequency_hz", -3.5e9, "in [1e8, 1e11]"),
    ("radio", "carrier_frequency_hz", "fast", "a number"),
    ("radio", "tx_power_dbm", None, "a number"),
    ("radio", "antenna_pattern", "dipole", "'tr38901', 'iso'"),
    ("radio", "polarization", "X", "'V', 'H'"),
    ("radio", "cell_size_m", 0.0, "> 0"),
    ("radio", "rx_height_m", -1.5, "> 0"),
    ("radio", "rss_clip_dbm", [-20.0], "a list of 2 entries"),
    ("radio", "rss_clip_dbm", [-140.0, "x"], "entry [1] = 'x' must be a number"),
    ("radio", "max_depth", 3, "in [0, 2]"),
    ("radio", "samples_per_tx", 0, ">= 1"),
    ("radio", "los", 1, "true or false"),
    ("radio", "fidelity", "exact", "'paper', 'converged'"),
    ("radio", "converged_subsamples", 9, "in [1, 8]"),
    ("radio", "uav_lattice_z_m", 0.0, "> 0"),
    ("coverage", "threshold_dbm", -150.0, "inside radio.rss_clip_dbm"),
    ("coverage", "target_rss_dbm", -95.0, "greater than coverage.threshold_dbm"),
    ("coverage", "target_rss_dbm", 0.0, "inside radio.rss_clip_dbm"),
    ("episode", "n_users", 0, ">= 1"),
    ("episode", "n_uavs", "five", "an integer"),
    ("episode", "horizon", 2.5, "an integer"),
    ("episode", "max_dxy_m", 0.0, "> 0"),
    ("episode", "max_dz_m", -40.0, "> 0"),
    ("episode", "uav_z_range_m", [0.0, 100.0], "entry [0] = 0.0 must be > 0"),
    ("episode", "uav_z_range_m", [220.0, 50.0], "low < high"),
    ("episode", "safety_margin_m", -1.0, ">= 0"),
    ("episode", "hotspot_share", 1.2, "in [0, 1]"),
    ("episode", "n_hotspots", 0, ">= 1"),
    ("episode", "hotspot_std_m", -1.0, ">= 0"),
    ("episode", "initial_z_m", [30.0, 70.0], "inside episode.uav_z_range_m"),
    ("executor", "kind", "cluster", "'serial', 'processes', 'ray'"),
    ("executor", "jobs", 0, ">= 1"),
    ("executor", "max_retries", -1, ">= 0"),
    ("probing", "grid_size", 0, ">= 1"),
    ("probing", "cells_per_step", 0, ">= 1"),
    ("probing", "users_per_cell", 0, ">= 1"),
    ("probing", "ucb_beta", -1.0, ">= 0"),
    ("probing", "alpha", 1.5, "in [0, 1]"),
    ("probing", "deficiency_max_db", 0.0, "> 0"),
    ("probing", "epsilon", -0.1, "in [0, 1]"),
    ("belief", "init", [1.5, 0.0, 1.0], "entry [0] = 1.5 must be in [0, 1]"),
    ("belief", "init", [0.5, -0.1, 1.0], "entry [1] = -0.1 must be in [0, 1]"),
    ("belief", "init", [0.5, 0.0, 0.0], "entry [2] = 0.0 must be in (0, 1]"),
    ("belief", "init", [0.5, 0.0], "a list of 3 entries"),
    ("belief", "eta", 0.0, "in (0, 1]"),
    ("reward", "percentile", 100, "in (0, 100)"),
    ("reward", "w_coverage_gain", -20.0, ">= 0"),
    ("reward", "w_invalid", -30.0, ">= 0"),
    ("reward", "load_users", "some", "'all', 'covered'"),
    ("sac", "total_steps", 0, ">= 1"),
    ("sac", "net_arch", [256, 0], "entry [1] = 0 must be >= 1"),
    ("sac", "net_arch", [], "a non-empty list"),
    ("sac", "learning_rate", 0.0, "> 0"),
    ("sac", "batch_size", 0, ">= 1"),
    ("sac", "buffer_size", 100, ">= sac.batch_size = 256"),
    ("sac", "gamma", 1.5, "in (0, 1]"),
    ("sac", "tau", 0.0, "in (0, 1]"),
    ("sac", "ent_coef", "manual", "'auto', 'auto_<initial value>'"),
    ("sac", "ent_coef", "auto_-1", "a positive number"),
    ("sac", "ent_coef", -0.1, "a positive number"),
    ("sac", "train_city", "", "a non-empty string"),
    ("sac", "seeds", [0, 0], "distinct"),
    ("sac", "seeds", [-1], "entry [0] = -1 must be >= 0"),
    ("sac", "seeds", [], "a non-empty list"),
    ("sac", "residual_reach_m", [250.0, 0.0, 80.0], "> 0"),
    ("sac", "features", "rnn", "one of 'flat', 'cnn'"),
    ("tuned", "action", "waypoint", "one of 'displacement', 'target', 'residual'"),
    ("tuned", "ent_coef", "auto_-1", "a positive number"),
    ("eval", "episodes", 0, ">= 1"),
    ("eval", "seed", -1, ">= 0"),
    ("eval", "cities", [], "a non-empty list"),
    ("eval", "cities", ["raleigh", "raleigh"], "distinct"),
    ("studies", "horizons", [], "a non-empty list"),
    ("studies", "horizons", [0, 1], "entry [0] = 0 must be >= 1"),
    ("studies", "budgets", [], "a non-empty list"),
    ("studies", "budgets", [[1, 0]], "entry [0][1] = 0 must be >= 1"),
    ("studies", "budgets", [[1, 1, 1]], "entry [0] = [1, 1, 1] must be a list of 2 entries"),
    ("studies", "budget_city", 3, "a string"),
    ("studies", "rss_noise_db", [-1.0], ">= 0"),
    ("studies", "delay_steps", [-1], ">= 0"),
    ("studies", "localisation_error", [0.0, 1.5], "entry [1] = 1.5 must be in [0, 1]"),
    ("studies", "motivation_cities", [], "a non-empty list"),
    ("studies", "fidelity_samples", [0], ">= 1"),
    ("studies", "fidelity_cities", [], "a non-empty list"),
    ("theory", "delta", 1.5, "in (0, 1)"),
    ("theory", "delta", 0, "in (0, 1)"),
    ("theory", "delta", "x", "a number"),
    ("perfect_information", "train_episodes", 0, ">= 1"),
    ("perfect_information", "train_seed", -1, ">= 0"),
    ("perfect_information", "lattice_xy_m", 0, "> 0"),
    ("perfect_information", "lattice_z_m", -1.0, "> 0"),
    ("perfect_information", "exact", "yes", "true or false"),
    ("perfect_information", "time_limit_s", 0.0, "> 0"),
    ("planning", "ring_radii_m", [], "a non-empty list"),
    ("planning", "ring_z_m", [100.0, -5.0], "> 0"),
    ("planning", "ring_fit_episodes", 0, ">= 1"),
    ("planning", "support_m", 0.0, "> 0"),
    ("planning", "particles", 2.5, "an integer"),
    ("belief_value", "train_seeds", 0, ">= 1"),
    ("belief_value", "train_seeds", 1.5, "an integer"),
    ("experiment", "seeds", [], "a non-empty list"),
    ("experiment", "seeds", [1, 1], "distinct"),
    ("experiment", "seeds", [-1], ">= 0"),
    ("experiment", "methods", [], "a non-empty list"),
    ("experiment", "trained", ["sparsepilot", "sparsepilot"], "distinct"),
    ("experiment", "cities", [], "a non-empty list"),
    ("episode", "layout_seeds", [], "a non-empty list"),
    ("episode", "layout_seeds", [-3], ">= 0"),
    ("scene", "surfaces", "mesh", "original"),
    ("reward", "load_unit", "percent", "one of 'users', 'share'"),
    ("sac", "action_gain", 0.5, ">= 1"),
    ("sac", "target_entropy", "high", "'auto' or a number"),
    ("twin_parity", "cities", [], "a non-empty list"),
    ("twin_parity", "cities", ["boston", "boston"], "distinct"),
    ("twin_parity", "positions_per_city", 0, ">= 1"),
    ("twin_parity", "seed", -1, ">= 0"),
    ("twin_parity", "z_range_m", [220.0, 50.0], "low < high"),
    ("twin_parity", "z_range_m", [0.0, 50.0], "> 0"),
    ("twin_parity", "roof_clearance_m", -1.0, ">= 0"),
    ("twin_parity", "paper_samples", [], "a non-empty list"),
    ("twin_parity", "paper_samples", [100000, 100000], "distinct"),
    ("twin_parity", "paper_samples", [0], ">= 1"),
    ("twin_parity", "paper_seeds", 1, ">= 2"),
    ("twin_parity", "reference_samples", 0, ">= 1"),
    ("twin_parity", "reference_seeds", 1, ">= 2"),
    ("twin_parity", "reference_seeds", 2.5, "an integer"),
    ("twin_parity", "coverage_target_pp", 0.0, "> 0"),
]


@pytest.mark.parametrize(
    "section, name, value, requirement",
    BAD_VALUES,
    ids=[f"{s}.{n}={v!r}" for s, n, v, _ in BAD_VALUES],
)
def test_every_section_refuses_bad_values(section, name, value, requirement):
    data = _raw()
    data[section][name] = value
    with pytest.raises(ConfigError) as info:
        params_from_dict(data)
    message = str(info.value)
    assert message.startswith(f"{section}.{name} = {value!r} is invalid:"), message
    assert requirement in message and "Fix it in params.yaml" in message, message
    assert "\n" not in message


def test_every_section_is_tried():
    assert {s for s, *_ in BAD_VALUES} == set(_raw())


def test_good_values_are_kept_as_their_types():
    data = _raw()
    data["sac"]["ent_coef"] = "auto_0.1"
    data["radio"]["carrier_frequency_hz"] = "28e9"  # YAML 1.1 reads this as a string
    data["episode"]["n_users"] = 20.0
    data["scene"]["overpass_date"] = yaml.safe_load("2025-05-28")  # unquoted: a date
    p = params_from_dict(data)
    assert p.sac.ent_coef == "auto_0.1" and p.radio.carrier_frequency_hz == 28e9
    assert p.episode.n_users == 20 and type(p.episode.n_users) is int
    assert p.scene.overpass_date == "2025-05-28T00:00:00Z"
    assert p.sac.seeds == (0, 1, 2) and p.studies.budgets[0] == (1, 1)
    assert type(p.studies.budgets) is tuple and type(p.studies.budgets[0]) is tuple


def test_unknown_and_missing_keys_are_listed():
    data = _raw()
    data["scene"]["colour"] = "red"
    data["scene"][3] = 1
    with pytest.raises(
        ConfigError,
        match=r"unknown parameter\(s\) scene.colour, scene.3 in "
        r"params.yaml; known: scene.region_half_size_m, ",
    ):
        params_from_dict(data)
    data = _raw()
    del data["reward"]["w_load"], data["reward"]["w_invalid"]
    with pytest.raises(
        ConfigError,
        match=r"missing parameter\(s\) reward.w_load, "
        r"reward.w_invalid in params.yaml",
    ):
        params_from_dict(data)
    data = _raw()
    data["nosuch"] = {}
    with pytest.raises(
        ConfigError,
        match=r"unknown section\(s\) nosuch in params.yaml; "
        r"known: scene, radio",
    ):
        params_from_dict(data)
    data = _raw()
    data["radio"] = [1, 2]
    with pytest.raises(ConfigError, match=r"section 'radio' must be a mapping, got \[1, 2\]"):
        params_from_dict(data)
    with pytest.raises(ConfigError, match="must hold a mapping of sections"):
        params_from_dict([1, 2])


def test_set_of_a_nested_tuple(params):
    changed = apply_overrides(params, ["studies.budgets=[[1, 1], [2, 3]]", "sac.seeds=[4, 5]"])
    assert changed.studies.budgets == ((1, 1), (2, 3))
    assert changed.sac.seeds == (4, 5)
    with pytest.raises(ConfigError) as info:
        apply_overrides(params, ["studies.budgets=[[1, 1], [0, 2]]"])
    assert str(info.value) == (
        "studies.budgets = [[1, 1], [0, 2]] is invalid: entry [1][0] = 0 must be >= 1. "
        "Fix it in the override 'studies.budgets=[[1, 1], [0, 2]]'."
    )
    with pytest.raises(ConfigError, match="not valid YAML"):
        apply_overrides(params, ["studies.budgets=[[1, 1], [2"])


def test_overrides_name_themselves_and_apply_together(params):
    with pytest.raises(ConfigError) as info:
        apply_overrides(params, ["radio.cell_size_m=-5"])
    assert str(info.value) == (
        "radio.cell_size_m = -5 is invalid: it must be > 0. "
        "Fix it in the override 'radio.cell_size_m=-5'."
    )
    with pytest.raises(
        ConfigError,
        match=r"unknown parameter\(s\) scene.nosuch in the "
        r"override 'scene.nosuch=1'; known: ",
    ):
        apply_overrides(params, ["scene.nosuch=1"])
    with pytest.raises(ConfigError, match="unknown section 'nosuch'"):
        apply_overrides(params, ["nosuch.key=1"])
    # Each alone breaks a rule between two fields; together they are valid.
    moved = apply_overrides(
        params, ["episode.uav_z_range_m=[100, 200]", "episode.initial_z_m=[100, 120]"]
    )
    assert moved.episode.uav_z_range_m == (100.0, 200.0)
    assert moved.episode.initial_z_m == (100.0, 120.0)
    assert apply_overrides(params, ["sac.ent_coef=1e-3"]).sac.ent_coef == 0.001
    assert apply_overrides(params, []) is params


def test_replace_validates_again(params):
    assert params.replace("episode", n_hotspots=1).episode.n_hotspots == 1
    with pytest.raises(ConfigError, match=r"episode.n_hotspots = 0 is invalid: it must be >= 1"):
        params.replace("episode", n_hotspots=0)
    with pytest.raises(ConfigError, match="coverage.threshold_dbm = -150.0 is invalid"):
        params.replace("radio", rss_clip_dbm=(-120.0, -20.0)).replace(
            "coverage", threshold_dbm=-150.0
        )
    with pytest.raises(ConfigError, match="unknown section 'radios'"):
        params.replace("radios", cell_size_m=1.0)
    # The sections are dataclasses too: dataclasses.replace validates as well.
    assert dataclasses.replace(params.radio, max_depth=1).max_depth == 1
    with pytest.raises(
        ConfigError,
        match=r"radio.max_depth = 9 is invalid: it must be in "
        r"\[0, 2\]",
    ):
        dataclasses.replace(params.radio, max_depth=9)
    assert dataclasses.asdict(params.sac)["seeds"] == (0, 1, 2)


def test_to_dict_is_plain_and_round_trips(params):
    data = params.to_dict()
    text = json.dumps(data, sort_keys=True)
    assert params_from_dict(json.loads(text)) == params
    assert json.dumps(load_params().to_dict(), sort_keys=True) == text  # deterministic
    assert pickle.loads(pickle.dumps(params)) == params  # evaluation workers get it so


def test_profiles_load_and_their_errors_name_them(tmp_path):
    quick = load_params(profile="quick")
    assert quick.sac.seeds == (0,) and quick.studies.budgets == ((1, 1), (3, 2), (6, 4))
    assert load_params(profile="full") == load_params()
    bad = tmp_path / "bad.yaml"
    bad.write_text("sac:\n  total_steps: 0\n")
    with pytest.raises(ConfigError) as info:
        load_params(profile=bad)
    assert str(info.value) == (
        f"sac.total_steps = 0 is invalid: it must be >= 1. Fix it in the profile {str(bad)!r}."
    )
    bad.write_text("sac:\n  nosuch: 0\n")
    with pytest.raises(ConfigError, match=r"unknown parameter\(s\) sac.nosuch"):
        load_params(profile=bad)
    with pytest.raises(ConfigError, match="does not exist"):
        load_params(profile="nosuch")


def test_enumerations_match_their_users():
    assert set(typing.get_args(AntennaPattern)) == set(PATTERNS)
    assert set(typing.get_args(Polarization)) == {"V", "H"}
    load_users = typing.get_type_hints(RewardParams)["load_users"]
    assert set(typing.get_args(load_users)) == set(LOAD_USERS)
