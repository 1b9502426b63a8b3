"""Goal flow from ground-truth correspondences (simulation), and the reward/success it defines."""

from __future__ import annotations

import numpy as np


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
