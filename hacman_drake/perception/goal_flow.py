"""Goal flow: per-point displacement to the goal, from ground truth (simulation) or registration (hardware)."""

from __future__ import annotations

import dataclasses as dc

import numpy as np

from hacman_drake.perception.observation import Observation


def ground_truth_flow(points_W_n3: np.ndarray, X_WO: np.ndarray, X_WG: np.ndarray, object_mask_n: np.ndarray) -> np.ndarray:
    """Flow of each object point to where it sits when the object is at the goal pose; zero elsewhere.

    A point p on the object at X_WO corresponds to X_WG X_WO^-1 p at the goal.
    """
    X_GO = X_WG @ np.linalg.inv(X_WO)
    target = points_W_n3 @ X_GO[:3, :3].T + X_GO[:3, 3]
    flow = (target - points_W_n3) * (object_mask_n[:, None] > 0.5)
    return flow.astype(np.float32)


def mean_flow_distance(flow_n3: np.ndarray, object_mask_n: np.ndarray) -> float:
    """Mean goal-flow norm over the object points: the paper's distance to goal (reward = -this)."""
    m = object_mask_n > 0.5
    if not np.any(m):
        return float("nan")
    return float(np.linalg.norm(flow_n3[m], axis=1).mean())


@dc.dataclass
class FlowEstimate:
    """Goal flow on one observation, and what it says of the distance to goal."""

    flow_n3: np.ndarray
    distance: float  # mean flow norm (m); inf when the flow is unknown, nan without object points
    registration: object | None = None  # perception.registration.RegistrationResult when registered
    failed: bool = False  # registration was impossible (too few points): the step counts as a failure


def estimate_goal_flow(obs: Observation, X_WO: np.ndarray | None = None, X_WG: np.ndarray | None = None,
                       goal_cloud_m3: np.ndarray | None = None, registration_config=None) -> FlowEstimate:
    """Ground-truth flow from the object and goal poses, or, given `goal_cloud_m3`, flow from
    registering the observed object cloud to it (as on the real robot).

    A failed registration leaves the flow unknown: zero flow with an infinite distance, so the
    step is never a success (the paper counts it as a failure), never a zero-distance "success".
    """
    if goal_cloud_m3 is None:
        flow = ground_truth_flow(obs.points_n3, X_WO, X_WG, obs.object_mask_n)
        return FlowEstimate(flow, mean_flow_distance(flow, obs.object_mask_n))
    from hacman_drake.perception.registration import register, registration_flow

    try:
        result = register(obs.object_points(), goal_cloud_m3, registration_config)
    except ValueError:  # too few points to register
        return FlowEstimate(np.zeros_like(obs.points_n3, np.float32), float("inf"), None, failed=True)
    flow = registration_flow(obs.points_n3, obs.object_mask_n, result.T_goal_obs)
    return FlowEstimate(flow, mean_flow_distance(flow, obs.object_mask_n), result)


def goal_cloud_of(obs: Observation) -> np.ndarray:
    """The goal cloud a real setup records: the valid object points of the object seen at its goal."""
    return obs.object_points().copy()
