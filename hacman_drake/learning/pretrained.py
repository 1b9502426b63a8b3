"""A trained HACMan policy as a plain callable `obs -> action`, for the demo and other users.

    from hacman_drake.learning.pretrained import CheckpointPolicy
    policy = CheckpointPolicy.load()            # the shipped single-planar checkpoint
    action = policy(obs)                        # {"point": int, "motion": float32 (3,)}
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hacman_drake.learning.checkpoint import load_policy
from hacman_drake.learning.location_policy import HybridPolicy
from hacman_drake.learning.observations import to_learner_obs

MODELS = Path(__file__).resolve().parents[2] / "models" / "checkpoints"
DEFAULT_CHECKPOINT = MODELS / "single-planar"


class CheckpointPolicy:
    """Greedy (argmax over object points) policy from a checkpoint; `explore=True` samples as in training."""

    def __init__(self, path: str | Path = DEFAULT_CHECKPOINT, device: str = "cpu", seed: int = 0,
                 explore: bool = False):
        self.agent, self.cfg, self.meta = load_policy(path, device)
        self.policy = HybridPolicy(self.agent, self.cfg.network, self.cfg.algo)
        self.rng = np.random.default_rng(seed)
        self.mode = "explore" if explore else "greedy"

    @classmethod
    def load(cls, path: str | Path | None = None, **kw) -> "CheckpointPolicy":
        return cls(path or DEFAULT_CHECKPOINT, **kw)

    def __call__(self, obs: dict) -> dict:
        actions, _ = self.policy.act([to_learner_obs(obs, self.cfg.obs, self.rng)], self.mode, self.rng)
        return actions[0]
