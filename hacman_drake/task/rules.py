"""What the task defines, as functions: success, reward, the out-of-bin failure and episode end.

Every way of running an episode (the gym env, `hacman-drake run` with the policy inside one
Simulator, the MuJoCo twin, the cross-check) judges a step with these and nothing else.
"""

from __future__ import annotations

import numpy as np

from hacman_drake.scenario import BinBounds

# Why an episode ended early ("" while it runs or when it ends by success or step budget).
FAILURES = ("object_left_bin", "object_not_observed", "registration_failed", "simulation_error",
            "policy_made_no_decision")


def is_success(goal_distance: float, threshold: float) -> bool:
    """The paper's success: mean goal-flow distance below the threshold (3 cm)."""
    return bool(np.isfinite(goal_distance) and goal_distance < threshold)


def reward(goal_distance: float) -> float:
    """Minus the mean goal-flow norm; -1 when the distance is unknown (no object points, failed registration)."""
    return -float(goal_distance) if np.isfinite(goal_distance) else -1.0


def object_in_bin(p_WO: np.ndarray, bounds: BinBounds, margin: float) -> bool:
    """The object's origin is inside the bin interior grown by `margin`, and above the table."""
    return bool(bounds.contains(np.asarray(p_WO), margin=margin) and p_WO[2] > -0.01)


def step_failure(p_WO: np.ndarray, bounds: BinBounds, margin: float, object_points: int,
                 registration_failed: bool = False) -> str:
    """The failure a finished primitive ends the episode with, or "" to go on."""
    if not object_in_bin(p_WO, bounds, margin):
        return "object_left_bin"
    if object_points == 0:
        return "object_not_observed"
    if registration_failed:
        return "registration_failed"
    return ""
