"""The paper's constants, pinned to literals typed from the paper.

``pipeline/params.yaml`` marks each parameter in its trailing comment: ``paper`` (the
paper's value), ``ours`` (our documented choice) or ``paper/ours``; a key with no marker
takes its section's (``studies: ... (ours unless noted)``, ``executor: # ours: ...``).
Every key marked as the paper's has its value here, typed from
``/work/shared/paper/sparsepilot.tex`` with the place it comes from, and is compared with
the value the toolkit loads (``load_params()``, with and without the ``full`` profile)
and with the raw YAML. Nothing here reads an expected value from the configuration: a
changed reward weight, UCB coefficient or radio setting fails.

Where the code's value deliberately differs from the paper (``docs/paper-settings.md``,
"Where the repository differs from the paper"), both are pinned and the documented
relation between them asserted.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import pytest
import yaml

from sparsepilot.config import load_params

PARAMS_YAML = Path(__file__).resolve().parents[1] / "pipeline" / "params.yaml"

# --- the paper's values -------------------------------------------------------------------
# Places: Sec. = section of sparsepilot.tex, "Table I" = tab:wireless_config (RF and Sionna
# ray-tracing configuration), Sec. V-A paragraphs "Scenario", "Mobility", "Training",
# "Evaluation metrics" configuration. A frozenset is a list whose order the paper does not
# give (compared as a set, with its length).

PAPER: dict[str, object] = {
    # Sec. V-A "Mobility configuration": "the deployment region x, y in [-1000, 1000] m"
    "scene.region_half_size_m": 1000.0,
    # Table I: "Carrier frequency 3.5 GHz"
    "radio.carrier_frequency_hz": 3.5e9,
    # Table I: "BS & UAV transmit power 44 dBm"
    "radio.tx_power_dbm": 44.0,
    # Table I: "Antenna model TR 38.901, vertical polarization"
    "radio.antenna_pattern": "tr38901",
    "radio.polarization": "V",
    # Table I: "Radio-map cell size 5 m x 5 m"
    "radio.cell_size_m": 5.0,
    # Table I: "Ground-user height 1.5 m"
    "radio.rx_height_m": 1.5,
    # Table I: "RSS clipping range [-140, -20] dBm"
    "radio.rss_clip_dbm": (-140.0, -20.0),
    # Table I: "Maximum ray depth 2"
    "radio.max_depth": 2,
    # Table I: "Ray-tracing samples 100,000 per transmitter"
    "radio.samples_per_tx": 100_000,
    # Table I: "Propagation effects LoS, reflection, refraction"
    "radio.los": True,
    "radio.specular_reflection": True,
    "radio.refraction": True,
    # Table I: "Coverage threshold tau -90 dBm", "Target RSS r_tar -80 dBm"
    "coverage.threshold_dbm": -90.0,
    "coverage.target_rss_dbm": -80.0,
    # Sec. V-A "Mobility configuration": N_u = 150 GUs, M = 5 UAVs, T = 5 planning steps
    "episode.n_users": 150,
    "episode.n_uavs": 5,
    "episode.horizon": 5,
    # Sec. V-A "Mobility configuration": dx, dy in [-250, 250] m, dz in [-40, 40] m
    "episode.max_dxy_m": 250.0,
    "episode.max_dz_m": 40.0,
    # Sec. V-A "Mobility configuration": z in [50, 220] m
    "episode.uav_z_range_m": (50.0, 220.0),
    # Sec. V-A "Mobility configuration": "building height plus a 1 m safety margin"
    "episode.safety_margin_m": 1.0,
    # Sec. V-A "Training configuration": N_g = 10, K_c = 3 cells, K_u = 2 users per cell
    "probing.grid_size": 10,
    "probing.cells_per_step": 3,
    "probing.users_per_cell": 2,
    # Sec. V-A "Training configuration": UCB exploration coefficient beta = 1.0 (Eq. (3))
    "probing.ucb_beta": 1.0,
    # Sec. V-A "Training configuration": alpha = 0.7 (Eq. (6)), D_max = 60 dB (Eq. (5))
    "probing.alpha": 0.7,
    "probing.deficiency_max_db": 60.0,
    # Sec. V-A "Training configuration": channels initialised to 0.5, 0 and 1
    "belief.init": (0.5, 0.0, 1.0),
    # Sec. III-C and V-A "Training configuration": eta = 1 (Eqs. (10), (11))
    "belief.eta": 1.0,
    # Sec. III-D (below Eq. (15)): "k is set to 10"
    "reward.percentile": 10,
    # Sec. V-A "Training configuration", the weights of Eq. (15)
    "reward.w_coverage_gain": 20.0,  # w_c = 20
    "reward.w_percentile_gain": 0.20,  # w_p = 0.20
    "reward.w_mean_gain": 0.05,  # w_mu = 0.05
    "reward.w_coverage": 2.0,  # w_C = 2.0
    "reward.w_percentile": 0.03,  # w_P = 0.03
    "reward.w_load": 0.02,  # w_L = 0.02
    "reward.w_movement": 0.01,  # w_M = 0.01
    "reward.w_invalid": 30.0,  # w_I = 30
    # Sec. V-A "Training configuration": 20,000 environment steps in Raleigh
    "sac.total_steps": 20_000,
    "sac.train_city": "raleigh",
    # Sec. V-A "Training configuration": two hidden layers of 256 units
    "sac.net_arch": (256, 256),
    # Sec. V-A "Training configuration": Adam, learning rate 3 x 10^-4
    "sac.learning_rate": 3e-4,
    # Sec. V-A "Training configuration": batch size 256, replay buffer of 10^6 transitions
    "sac.batch_size": 256,
    "sac.buffer_size": 1_000_000,
    # Sec. V-A "Training configuration": gamma = 0.95, tau_SAC = 0.005
    "sac.gamma": 0.95,
    "sac.tau": 0.005,
    # Sec. V-A "Training configuration": "automatic entropy tuning" (SB3's "auto")
    "sac.ent_coef": "auto",
    # Sec. V-A "Evaluation metrics": "evaluated over 20 random episodes per city"
    "eval.episodes": 20,
    # Sec. V-A "Scenario configuration": the seven cities
    "eval.cities": frozenset(
        {"raleigh", "atlanta", "chicago", "seattle", "boston", "san_francisco", "los_angeles"}
    ),
    # Sec. V-C, Fig. 6: "from T = 1 to T = 5"
    "studies.horizons": (1, 2, 3, 4, 5),
    # Sec. V-C: the probing budget is varied "in Raleigh" (Fig. 7)
    "studies.budget_city": "raleigh",
    # Sec. V-D: reporting delay up to "a two-step delay" (Fig. 8: 0, 1, 2 steps)
    "studies.delay_steps": (0, 1, 2),
    # Sec. V-D: "We further evaluate SparsePilot in Raleigh"
    "studies.robustness_city": "raleigh",
    # Sec. II, Fig. 2: "Across Raleigh, Atlanta, and Boston"
    "studies.motivation_cities": ("raleigh", "atlanta", "boston"),
}

# Keys marked as the paper's whose value differs from the paper on purpose
# (docs/paper-settings.md, "Where the repository differs from the paper"):
# key -> (the code's value, the paper's value, its place in the paper).
DIFFERENT: dict[str, tuple[object, object, str]] = {
    # Marked "paper/ours" but ours: Sec. V-A says only that the geometry comes from
    # OpenStreetMap; the paper gives no rule for building heights (None).
    "scene.level_height_m": (3.0, None, "Sec. V-A 'Scenario configuration'"),
    # Sec. V-D names 0, 4 and 6 dB ("from 0 to 6 dB", "the largest drop ... at 4 dB");
    # 1 and 2 dB are our grid points in between.
    "studies.rss_noise_db": ((0.0, 1.0, 2.0, 4.0, 6.0), (0.0, 4.0, 6.0), "Sec. V-D"),
    # Sec. V-D: "with up to 30% localization errors"; 0.1 and 0.2 are our grid points, and
    # 0 is the clean setting every robustness sweep starts from.
    "studies.localisation_error": ((0.0, 0.1, 0.2, 0.3), (0.0, 0.3), "Sec. V-D"),
}


def _documented_relation(key: str, code: object, paper: object) -> None:
    """The relation docs/paper-settings.md states between the code's and the paper's."""
    if key == "scene.level_height_m":
        assert paper is None  # the paper gives no building-height rule: ours
    elif key == "studies.rss_noise_db":
        # The paper's named points are all in our grid, which spans exactly 0..6 dB.
        assert set(paper) <= set(code) and (min(code), max(code)) == (0.0, 6.0)
    elif key == "studies.localisation_error":
        # Our grid spans the paper's range 0..30 % exactly.
        assert (min(code), max(code)) == paper
    else:  # pragma: no cover - a key added to DIFFERENT without its relation
        pytest.fail(f"no documented relation for {key}")


# --- reading params.yaml's markers ---------------------------------------------------------

_SECTION_LINE = re.compile(r"^(?P<section>[a-z_]+):\s*(?:#\s*(?P<comment>.*))?$")
_KEY_LINE = re.compile(r"^  (?P<key>[a-z_0-9]+):\s*(?P<value>[^#]*?)\s*(?:#\s*(?P<comment>.*))?$")
_MARKER = re.compile(r"(paper/ours|paper|ours)\b")


def _markers() -> tuple[dict[str, str], dict[str, str]]:
    """``section.key -> marker`` (``paper``, ``paper/ours``, ``ours`` or ``""``) from the
    keys' trailing comments, and ``section -> its header's comment``."""
    keys, sections, section = {}, {}, None
    for line in PARAMS_YAML.read_text(encoding="utf-8").splitlines():
        if match := _SECTION_LINE.match(line):
            section = match["section"]
            sections[section] = match["comment"] or ""
        elif match := _KEY_LINE.match(line):
            assert section is not None, line
            marker = _MARKER.match(match["comment"] or "")
            keys[f"{section}.{match['key']}"] = marker[1] if marker else ""
    return keys, sections


def _paper_marked() -> set[str]:
    keys, _ = _markers()
    return {k for k, m in keys.items() if m in ("paper", "paper/ours")}


def _raw() -> dict:
    return yaml.safe_load(PARAMS_YAML.read_text(encoding="utf-8"))


def _plain(value: object) -> object:
    """A raw YAML value in the loaded form: lists as tuples, and numbers YAML 1.1 reads as
    strings ("3.5e9") as floats."""
    if isinstance(value, list):
        return tuple(_plain(v) for v in value)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def _assert_same(got: object, expected: object, what: str) -> None:
    if isinstance(expected, frozenset):
        assert isinstance(got, tuple), what
        assert len(got) == len(expected) and set(got) == expected, what
    elif isinstance(expected, tuple):
        assert isinstance(got, tuple) and len(got) == len(expected), what
        for g, e in zip(got, expected):
            _assert_same(g, e, what)
    elif isinstance(expected, bool):
        assert got is expected, what
    elif isinstance(expected, (int, float)):
        assert isinstance(got, (int, float)) and not isinstance(got, bool), what
        assert math.isfinite(got) and got == expected, f"{what}: {got!r} != {expected!r}"
    else:
        assert got == expected, f"{what}: {got!r} != {expected!r}"


def _loaded(params, key: str) -> object:
    section, name = key.split(".")
    return getattr(getattr(params, section), name)


@pytest.fixture(scope="module")
def loaded():
    return {
        "load_params()": load_params(),
        "load_params(profile='full')": load_params(profile="full"),
    }


# --- the tests ------------------------------------------------------------------------------


def test_every_paper_value_is_pinned_to_the_paper(loaded):
    """Each paper-marked parameter, as loaded (plain and full profile) and as written in
    params.yaml, is the paper's literal."""
    raw = _raw()
    for key, expected in PAPER.items():
        section, name = key.split(".")
        _assert_same(_plain(raw[section][name]), expected, f"params.yaml {key}")
        for how, params in loaded.items():
            _assert_same(_loaded(params, key), expected, f"{how} {key}")


def test_documented_differences_from_the_paper(loaded):
    """Where the code departs from the paper on purpose, the code's value is pinned, and
    it stands in the documented relation to the paper's."""
    raw = _raw()
    for key, (code, paper, _where) in DIFFERENT.items():
        section, name = key.split(".")
        _assert_same(_plain(raw[section][name]), code, f"params.yaml {key}")
        for how, params in loaded.items():
            _assert_same(_loaded(params, key), code, f"{how} {key}")
        _documented_relation(key, code, paper)
    # docs/paper-settings.md: level_height_m is the one "paper/ours" key.
    keys, _ = _markers()
    assert {k for k, m in keys.items() if m == "paper/ours"} == {"scene.level_height_m"}


def test_every_paper_marked_key_has_a_pinned_value():
    """A parameter newly marked ``paper`` must get its literal here."""
    missing = _paper_marked() - set(PAPER) - set(DIFFERENT)
    assert not missing, f"paper-marked in params.yaml but not pinned here: {sorted(missing)}"


def test_every_pinned_value_is_marked_paper():
    """And the reverse: a pinned key that params.yaml no longer marks as the paper's (or no
    longer has) is an unannounced change."""
    stale = (set(PAPER) | set(DIFFERENT)) - _paper_marked()
    assert not stale, f"pinned here but not paper-marked in params.yaml: {sorted(stale)}"
    assert not set(PAPER) & set(DIFFERENT)


def test_the_marker_reader_sees_every_parameter(loaded):
    """The comment reader finds every key the loader knows (no key escapes the check by
    its layout), and a key without a marker of its own sits in an ``ours`` section."""
    keys, sections = _markers()
    params = loaded["load_params()"]
    known = {
        f"{f.name}.{g.name}"
        for f in dataclasses.fields(params)
        for g in dataclasses.fields(getattr(params, f.name))
    }
    assert set(keys) == known
    for key, marker in keys.items():
        if not marker:
            assert "ours" in sections[key.split(".")[0]], f"{key} has no paper/ours marker"


def test_the_full_profile_overrides_no_paper_value():
    """The ``full`` profile is the paper's settings: it lays nothing over a paper value."""
    profile = (
        yaml.safe_load((PARAMS_YAML.parent / "profiles" / "full.yaml").read_text(encoding="utf-8"))
        or {}
    )
    overridden = {f"{s}.{k}" for s, values in profile.items() for k in (values or {})}
    assert not overridden & (set(PAPER) | set(DIFFERENT))


def test_paper_derived_quantities():
    """Numbers the paper derives from these constants (Sec. II, III-B, V-B)."""
    p = load_params(profile="full")
    n_u, t = p.episode.n_users, p.episode.horizon
    # Sec. II "Observation 2": full observation is 150 x 5 = 750 user-step measurements.
    assert n_u * t == 750
    # Sec. III-B: rho_max = K_c K_u / N_u = 3 * 2 / 150 = 0.04 per step.
    assert p.probing.cells_per_step * p.probing.users_per_cell / n_u == pytest.approx(0.04)
    # At most K_c K_u T = 30 reports per episode; the paper's 23.21 is "about 3.1 %" of 750
    # (Abstract, Sec. V-B), below the cap.
    cap = p.probing.cells_per_step * p.probing.users_per_cell * t
    assert cap == 30 and 23.21 <= cap
    assert round(100 * 23.21 / (n_u * t), 1) == 3.1
    # Sec. III-C: u = 1 / sqrt(n + 1) is 1 before any probe: the initial uncertainty.
    assert p.belief.init[2] == 1 / math.sqrt(0 + 1)
