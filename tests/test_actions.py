"""What a learned policy's action means (``sac.action``, ``sac.action_gain``): training's
wrapper and evaluation's map give the environment the same displacement."""

import json

import numpy as np
import pytest

from sparsepilot.agents.actions import ActionMap, PolicyAction, scaled_action
from sparsepilot.env.sparsepilot_env import SparsePilotEnv
from sparsepilot.env.view import NetworkView
from sparsepilot.errors import ConfigError
from sparsepilot.evaluation.methods import LearnedPolicy
from sparsepilot.planning.registry import fixed_deployment_for
from sparsepilot.studies.profile_training import _same_inputs

LIMITS = np.array([100.0, 100.0, 20.0])


def _view(uavs):
    uavs = np.asarray(uavs, float)
    return NetworkView(uavs, np.zeros((0, 2)), np.zeros(0, bool), LIMITS, 1000.0, (50.0, 250.0))


def test_scaled_action_multiplies_then_clips():
    got = scaled_action(np.array([0.2, -0.6, 0.9, -0.1]), 2.0)
    np.testing.assert_allclose(got, [0.4, -1.0, 1.0, -0.2], rtol=1e-6)
    assert got.dtype == np.float32


def test_a_target_is_the_output_scaled_to_the_region_and_flown_towards_within_limits():
    view = _view([[0.0, 0.0, 100.0], [950.0, -20.0, 245.0]])
    # UAV 0: target (500, -50, 150) -> a full step in x, half a step in y, +1 limit in z;
    # UAV 1: target (1000, -20, 250) -> 50 m in x, none in y, 5 m up.
    got = ActionMap("target").apply(np.array([0.5, -0.05, 0.0, 1.0, -0.02, 1.0]), view)
    np.testing.assert_allclose(got, [1.0, -0.5, 1.0, 0.5, 0.0, 0.25], atol=1e-6)
    assert got.dtype == np.float32


def test_a_constant_target_is_reached_and_held():
    view = _view([[-700.0, 300.0, 60.0]])
    output = np.array([0.2, -0.1, 0.5])  # (200, -100, 200)
    uav = view.uavs[0].copy()
    for _ in range(12):
        uav = uav + ActionMap("target").apply(output, _view([uav])) * LIMITS
    np.testing.assert_allclose(uav, [200.0, -100.0, 200.0], atol=1e-3)


def test_a_residual_is_an_offset_from_the_anchor_clipped_to_the_region():
    view = _view([[0.0, 0.0, 100.0], [900.0, 0.0, 240.0]])
    anchor = np.array([[50.0, -50.0, 120.0], [990.0, 0.0, 240.0]])
    action_map = ActionMap("residual", reach_m=(100.0, 100.0, 40.0))
    # UAV 0: target (50 + 50, -50 - 100, 120 + 10) = (100, -150, 130) -> a full step in x,
    # -1 (clipped from -1.5) in y, +1 in z (30 m, clipped from 1.5); UAV 1: target x
    # 990 + 100 clipped to the region's 1000, z 240 + 40 clipped to 250 -> 100 m = 1 step
    # in x, 10 m = 0.5 in z.
    got = action_map.apply(np.array([0.5, -1.0, 0.25, 1.0, 0.0, 1.0]), view, anchor)
    np.testing.assert_allclose(got, [1.0, -1.0, 1.0, 1.0, 0.0, 0.5], atol=1e-6)


def test_a_residual_without_vertical_reach_holds_the_anchors_altitude():
    view = _view([[0.0, 0.0, 100.0]])
    anchor = np.array([[50.0, -50.0, 110.0]])
    flat = ActionMap("residual", reach_m=(100.0, 100.0, 0.0))
    # target (50 + 50, -50, 110) whatever the vertical output: 10 m up = half a step.
    for z in (-1.0, 0.0, 1.0):
        got = flat.apply(np.array([0.5, 0.0, z]), view, anchor)
        np.testing.assert_allclose(got, [1.0, -0.5, 0.5], atol=1e-6)
    # The cloning target of a point off the anchor's altitude asks for no vertical output.
    out = flat.output_for(np.zeros(3), np.array([[100.0, -50.0, 200.0]]), view, anchor)
    np.testing.assert_allclose(out, [0.5, 0.0, 0.0], atol=1e-6)
    assert np.isfinite(out).all()


def test_a_zero_residual_flies_the_anchor_and_output_for_inverts_it():
    view = _view([[-700.0, 300.0, 60.0], [10.0, 10.0, 200.0]])
    anchor = np.array([[200.0, -100.0, 200.0], [0.0, 0.0, 210.0]])
    action_map = ActionMap("residual")
    zero = np.zeros(6)
    np.testing.assert_allclose(
        action_map.apply(zero, view, anchor),
        ActionMap("target").apply(ActionMap("target").output_for(zero, anchor, view), view),
        atol=1e-6,
    )
    assert not action_map.output_for(zero, anchor, view, anchor).any()
    with pytest.raises(TypeError, match="anchor"):
        action_map.apply(zero, view)


def test_an_unknown_action_is_refused_by_name():
    with pytest.raises(ValueError, match="'waypoint'.*displacement, target, residual"):
        ActionMap("waypoint")  # type: ignore[arg-type]


def test_the_params_refuse_an_unknown_action(small):
    with pytest.raises(ConfigError, match="action"):
        small.replace("sac", action="waypoint")


@pytest.mark.parametrize(
    "action_map", [ActionMap("displacement", 2.5), ActionMap("target"), ActionMap("residual")]
)
def test_the_wrapper_moves_the_uavs_as_the_map_says(town, small, tmp_path, action_map):
    p = small.replace("radio", uav_lattice_xy_m=250.0, uav_lattice_z_m=80.0)
    p = p.replace("perfect_information", train_episodes=2)
    raw = SparsePilotEnv(town, p, uav_cache_dir=str(tmp_path))
    wrapped = PolicyAction(SparsePilotEnv(town, p, uav_cache_dir=str(tmp_path)), action_map)
    raw.reset(seed=3)
    wrapped.reset(seed=3)
    anchor = None
    if action_map.anchored:
        # The city's fixed deployment, matched to the UAVs where this episode starts.
        deployment = fixed_deployment_for(raw)
        raw.reset(seed=3)
        deployment.reset(np.random.default_rng(0), raw.network_view())
        anchor = deployment.assigned
        np.testing.assert_allclose(wrapped.anchor.assigned, anchor)
    rng = np.random.default_rng(0)
    for _ in range(small.episode.horizon):
        output = rng.uniform(-0.5, 0.5, 3 * small.episode.n_uavs)
        _, r_raw, *_ = raw.step(action_map.apply(output, raw.network_view(), anchor))
        _, r_wrapped, *_ = wrapped.step(output)
        np.testing.assert_allclose(wrapped.unwrapped._uavs, raw._uavs)
        assert r_wrapped == pytest.approx(r_raw)


class _Fixed:
    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        return np.array([0.3, -0.8, 0.0], np.float32), None


def test_a_learned_policy_maps_its_output_as_in_training():
    view = _view([[0.0, 0.0, 100.0]])
    np.testing.assert_allclose(LearnedPolicy("x", _Fixed()).act(np.zeros(1), view), [0.3, -0.8, 0])
    np.testing.assert_allclose(
        LearnedPolicy("x", _Fixed(), ActionMap("displacement", 2.0)).act(np.zeros(1), view),
        [0.6, -1.0, 0.0],
        rtol=1e-6,
    )
    # Target (300, -800, 150): a full step in x and y, +50 m in z = 2.5 limits, clipped.
    np.testing.assert_allclose(
        LearnedPolicy("x", _Fixed(), ActionMap("target")).act(np.zeros(1), view), [1, -1, 1]
    )


class _Anchor:
    """A stand-in fixed deployment: the UAV's anchor is (100, 0, 150)."""

    def reset(self, rng, view):
        self.assigned = np.array([[100.0, 0.0, 150.0]])

    def act(self, observation, view):
        raise AssertionError("an anchor is not flown itself")


def test_a_residual_policy_is_anchored_at_reset():
    view = _view([[0.0, 0.0, 100.0]])
    policy = LearnedPolicy(
        "x", _Fixed(), ActionMap("residual", reach_m=(100.0, 100.0, 40.0)), _Anchor()
    )
    policy.reset(np.random.default_rng(0), view)
    # Target (100 + 30, 0 - 80, 150): 1.3 steps in x (clipped to 1), -0.8 in y, +50 m in z.
    np.testing.assert_allclose(policy.act(np.zeros(1), view), [1.0, -0.8, 1.0], atol=1e-6)
    with pytest.raises(TypeError, match="anchor"):
        LearnedPolicy("x", _Fixed(), ActionMap("residual"))


def test_a_model_trained_before_the_action_param_counts_as_a_displacement_model(tmp_path, small):
    import dataclasses

    from sparsepilot.agents.train import MODEL_SECTIONS

    params = json.loads(
        json.dumps({k: dataclasses.asdict(getattr(small, k)) for k in MODEL_SECTIONS})
    )
    del params["sac"]["action"]
    manifest = tmp_path / "manifest.json"
    city = small.sac.train_city
    manifest.write_text(
        json.dumps({"params": params, "inputs": {"city": city}, "summary": {"steps": 10}})
    )
    assert _same_inputs(manifest, small, city, 10)
    assert not _same_inputs(manifest, small.replace("sac", action="target"), city, 10)
