"""A trained HACMan checkpoint as a plain decision function: observation -> action (+ critic map).

Used by the demo, the Drake policy system and the cross-check; evaluation uses the same greedy
location rule (argmax of Q over object points) through the learner's HybridPolicy.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hacman_drake import MODELS_DIR

DEFAULT_CHECKPOINT_DIRS = (MODELS_DIR / "checkpoints" / "single-planar",)


def find_default_checkpoint() -> Path | None:
    """The shipped single-cube planar checkpoint, if this checkout has one."""
    for d in DEFAULT_CHECKPOINT_DIRS:
        if (d / "weights.pt").exists() or (d / "best.json").exists() or any(d.glob("best-*/weights.pt")):
            return d
    return None


class GreedyCheckpointPolicy:
    """Greedy HACMan policy from a checkpoint folder, on CPU or CUDA ("auto" picks CUDA when present)."""

    def __init__(self, path: str | Path, device: str = "auto", seed: int = 0):
        import torch

        from hacman_drake.learning.checkpoint import load_policy

        if device == "auto":
            device = "cuda" if torch.cuda.is_available() else "cpu"
        self.path = Path(path)
        agent, cfg, meta = load_policy(self.path, device=device)
        self.cfg, self.meta, self.agent = cfg, meta, agent
        self._rng = np.random.default_rng(seed)

    def decide(self, obs: dict[str, np.ndarray]) -> tuple[dict, dict]:
        """(env action, critic map: learner points, Q per point, motion per point, chosen env index).

        Greedy as at evaluation: argmax of the critic map over valid object points, with the
        actor map's motion at that point; the maps are computed once and returned for display.
        """
        from hacman_drake.learning.location_policy import choose_points
        from hacman_drake.learning.observations import attach_fps, to_learner_obs

        lobs = to_learner_obs(obs, self.cfg.obs, self._rng)
        attach_fps([lobs], self.cfg.network.backbone)
        q_n, motion_n3 = self._maps(lobs)
        cand = (lobs["valid"] > 0.5) & (lobs["object_mask"] > 0.5)
        k = int(choose_points(q_n[None], cand[None], "greedy", self.cfg.algo.beta, 0.0, self._rng)[0])
        env_index = int(lobs["index"][k])
        action = {"point": env_index, "motion": np.clip(motion_n3[k], -1.0, 1.0).astype(np.float32)}
        keep = lobs["index"] >= 0
        critic_map = {
            "points": obs["points"][lobs["index"][keep]],
            "object_mask": lobs["object_mask"][keep],
            "q": q_n[keep],
            "motion": motion_n3[keep],
            "chosen": env_index,
            "chosen_point": obs["points"][env_index].copy(),
        }
        return action, critic_map

    def _maps(self, lobs: dict) -> tuple[np.ndarray, np.ndarray]:
        """(Q1 per point (N,), motion per point (N,3)) of the online networks."""
        import torch

        from hacman_drake.learning.networks import ObsBatch
        from hacman_drake.learning.observations import stack

        with torch.no_grad():
            q, m = self.agent.point_values(ObsBatch.from_arrays(stack([lobs]), self.cfg.network, self.agent.device))
        return q[0].cpu().numpy(), m[0].cpu().numpy()

    def __call__(self, obs: dict[str, np.ndarray]) -> dict:
        return self.decide(obs)[0]


def load_greedy_policy(path: str | Path, device: str = "auto") -> GreedyCheckpointPolicy:
    return GreedyCheckpointPolicy(path, device=device)
