"""A scripted contact-then-push policy for planar goals: push from behind, along the goal flow.

It is the demo's policy and the floor any learned policy must beat on planar goals.
"""

from __future__ import annotations

import numpy as np

from hacman_drake.policy.decision import Decision


def scripted_push_action(obs: dict[str, np.ndarray], reach_overshoot: float = 0.01, push_span: float = 0.06) -> dict:
    """Pick the object point whose normal faces most against the mean horizontal goal flow, at mid-height,
    and push along the flow by the remaining distance (3 x 2 cm at |a| = 1, plus ~1 cm of approach)."""
    m = (obs["object_mask"] > 0.5) & (obs["valid"] > 0.5)
    idx = np.flatnonzero(m)
    if len(idx) == 0:
        raise ValueError("no object points observed")
    flow = obs["flow"][idx]
    d = flow.mean(axis=0)
    d[2] = 0.0
    dist = float(np.linalg.norm(d))
    if dist < 1e-6:
        return {"point": int(idx[0]), "motion": np.zeros(3, np.float32)}
    d_hat = d / dist
    pts, normals = obs["points"][idx], obs["normals"][idx]
    z_mid = 0.5 * (pts[:, 2].min() + pts[:, 2].max())
    # Score: normal against the push direction, point behind the centroid, close to mid-height.
    facing = -normals @ d_hat
    behind = -(pts - pts.mean(axis=0)) @ d_hat
    score = facing + 5.0 * behind - 10.0 * np.abs(pts[:, 2] - z_mid)
    best = int(idx[int(np.argmax(score))])
    scale = float(np.clip((dist - reach_overshoot) / push_span, 0.05, 1.0))
    return {"point": best, "motion": (d_hat * scale).astype(np.float32)}


class ScriptedPolicy:
    """The scripted push with the `decide` interface of learned policies (no critic map)."""

    def decide(self, obs: dict[str, np.ndarray]) -> Decision:
        return Decision(scripted_push_action(obs))
