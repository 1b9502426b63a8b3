"""Turning actor/critic maps into env actions: softmax(Q/beta)+epsilon while training, argmax at eval.

The policy lives with the learner: envs only receive {"point", "motion"} actions.
"""

from __future__ import annotations

import numpy as np
import torch

from hacman_drake.learning.configs import AlgoConfig, NetworkConfig
from hacman_drake.learning.hybrid_td3 import HybridTD3, location_weights
from hacman_drake.learning.networks import ObsBatch
from hacman_drake.learning.observations import stack


def choose_points(q_bn: np.ndarray, cand_bn: np.ndarray, mode: str, beta: float, epsilon: float,
                  rng: np.random.Generator) -> np.ndarray:
    """Per-sample point index. mode: "greedy" (argmax), "explore" (eps-uniform else softmax), "uniform"."""
    out = np.zeros(len(q_bn), np.int64)
    for b in range(len(q_bn)):
        cand = np.flatnonzero(cand_bn[b])
        if len(cand) == 0:
            raise ValueError("observation has no valid object points to choose from")
        if mode == "uniform" or (mode == "explore" and rng.random() < epsilon):
            out[b] = rng.choice(cand)
        elif mode == "greedy":
            out[b] = cand[np.argmax(q_bn[b, cand])]
        elif mode == "explore":
            w = location_weights(torch.as_tensor(q_bn[b:b + 1]), torch.as_tensor(cand_bn[b:b + 1]), beta)[0]
            p = w.double().numpy()[cand]
            out[b] = cand[rng.choice(len(cand), p=p / p.sum())]
        else:
            raise ValueError(f"unknown location mode {mode!r}")
    return out


class HybridPolicy:
    """Acts on learner observations (see observations.to_learner_obs) with the learner's networks."""

    def __init__(self, agent: HybridTD3, net_cfg: NetworkConfig, algo: AlgoConfig):
        self.agent, self.net_cfg, self.algo = agent, net_cfg, algo

    def act(self, obs_list: list[dict], mode: str, rng: np.random.Generator) -> tuple[list[dict], dict]:
        """mode: "random" (initial steps), "explore" (training), "greedy" (evaluation).

        Returns env actions (point index mapped back to env indices) and per-sample extras
        (learner point index, Q of the chosen point) for logging and the buffer.
        """
        batch = stack(obs_list)
        cand = (batch["valid"] > 0.5) & (batch["object_mask"] > 0.5)
        b = len(obs_list)
        if mode == "random":
            q = np.zeros(cand.shape, np.float32)
            motion = rng.uniform(-1.0, 1.0, size=(b, cand.shape[1], 3)).astype(np.float32)
            loc_mode = "uniform"
        else:
            obs_t = ObsBatch.from_arrays(batch, self.net_cfg, self.agent.device)
            q_t, m_t = self.agent.point_values(obs_t)
            q, motion = q_t.cpu().numpy(), m_t.cpu().numpy()
            loc_mode = "greedy" if mode == "greedy" else "explore"
            if self.algo.location_policy == "random":
                loc_mode = "uniform"
        pts = choose_points(q, cand, loc_mode, self.algo.beta, self.algo.epsilon, rng)
        m_b3 = motion[np.arange(b), pts]
        if mode == "explore" and self.algo.exploration_noise > 0:
            m_b3 = m_b3 + rng.normal(0.0, self.algo.exploration_noise, size=m_b3.shape)
        m_b3 = np.clip(m_b3, -1.0, 1.0).astype(np.float32)
        actions = [{"point": int(obs_list[i]["index"][pts[i]]), "motion": m_b3[i]} for i in range(b)]
        return actions, {"learner_point": pts, "q": q[np.arange(b), pts]}
