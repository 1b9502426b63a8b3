"""The task core written once: goal flow and its failure rule, the rules, one observe() for both engines."""

import numpy as np
import pytest

from hacman_drake.perception.goal_flow import estimate_goal_flow
from hacman_drake.perception.observation import Observation
from hacman_drake.task import rules
from hacman_drake.task.summary import summarize, wilson_interval


def _obs_with_object_points(k: int, n: int = 20) -> Observation:
    obs = Observation.empty(n)
    rng = np.random.default_rng(0)
    obs.points_n3[:k] = rng.uniform(-0.03, 0.03, (k, 3))
    obs.object_mask_n[:k] = 1.0
    obs.valid_n[:k] = 1.0
    return obs


def test_failed_registration_is_not_a_success():
    """Too few object points to register: the flow is unknown, never a zero-distance success."""
    est = estimate_goal_flow(_obs_with_object_points(3), goal_cloud_m3=np.zeros((50, 3)))
    assert est.failed and est.distance == float("inf")
    assert not rules.is_success(est.distance, 0.03) and rules.reward(est.distance) == -1.0


def test_goal_flow_system_reports_failed_registration_as_infinite_distance():
    from hacman_drake.perception.goal_flow_system import GoalFlow

    system = GoalFlow("registration")
    ctx = system.CreateDefaultContext()
    system.GetInputPort("observation").FixValue(ctx, _obs_with_object_points(3))
    system.GetInputPort("goal_cloud").FixValue(ctx, np.zeros((50, 3)))
    assert system.GetOutputPort("goal_distance").Eval(ctx)[0] == float("inf")
    assert np.all(system.GetOutputPort("observation").Eval(ctx).flow_n3 == 0.0)


def test_step_failure_rules():
    from hacman_drake.scenario import Scenario

    bounds = Scenario().bin_bounds
    assert rules.step_failure(np.zeros(3), bounds, 0.02, object_points=10) == ""
    assert rules.step_failure(np.array([5.0, 0, 0]), bounds, 0.02, object_points=10) == "object_left_bin"
    assert rules.step_failure(np.zeros(3), bounds, 0.02, object_points=0) == "object_not_observed"
    assert rules.step_failure(np.zeros(3), bounds, 0.02, 10, registration_failed=True) == "registration_failed"


def test_one_summary_for_every_runner():
    recs = [{"success": True, "goal_distance": 0.01, "category": "a"},
            {"success": False, "goal_distance": 0.05, "category": "b", "true_success": True}]
    s = summarize(recs)
    assert s["successes"] == 1 and s["actual_successes"] == 2 and s["ci95"] == list(wilson_interval(1, 2))
    assert set(s["per_category"]) == {"a", "b"}


@pytest.fixture(scope="module")
def twin_world():
    from hacman_drake.control.primitive import PrimitiveConfig
    from hacman_drake.scenario import Scenario
    from hacman_drake.twin.backend import MujocoBackend

    def make(perception):
        b = MujocoBackend(Scenario(), perception, PrimitiveConfig(), 0.1)
        b.load_object_sdf(Scenario().object_sdf)
        X = np.eye(4)
        X[:3, 3] = [0.0, 0.0, 0.03]
        b.reset(X, 5)
        return b

    return make


def test_twin_observation_applies_the_configured_noise(twin_world):
    """One observe() for both engines: the twin no longer skips depth dropout and point noise."""
    from hacman_drake.perception.point_cloud import PerceptionConfig

    clean = twin_world(PerceptionConfig()).observe()
    noisy = twin_world(PerceptionConfig(point_noise_std=0.005)).observe()
    dropped = twin_world(PerceptionConfig(depth_dropout_patches=40, depth_dropout_size=30)).observe()
    v = clean.valid_n > 0.5
    np.testing.assert_array_equal(v, noisy.valid_n > 0.5)  # same sampling seed and time: same points
    jitter = np.linalg.norm(noisy.points_n3[v] - clean.points_n3[v], axis=1)
    assert 0.003 < jitter.mean() < 0.015
    assert not np.array_equal(dropped.points_n3, clean.points_n3)
