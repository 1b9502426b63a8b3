"""The baselines' policy: one continuous action per observation from ContinuousTD3's actor.

The same interface as HybridPolicy (`observe`, `act(obs, mode, rng)`, `decide(obs)`), so the
trainer, `eval` and the experiment runner drive either. Env actions are the action mode's:
regress {"location", "motion"}, delta {"motion"} (envs/action_modes.py).
"""

from __future__ import annotations

import numpy as np

from hacman_drake.learning.continuous_td3 import ContinuousTD3, GlobalObs, env_action_mode, state_dim
from hacman_drake.learning.networks import check_dense_map
from hacman_drake.learning.observations import attach_fps, stack, to_learner_obs
from hacman_drake.policy.decision import Decision


def env_actions(a_ba: np.ndarray, mode: str) -> list[dict]:
    """Rows of the learner's action as env action dicts."""
    if mode == "regress":
        return [{"location": a[:3].astype(np.float32), "motion": a[3:].astype(np.float32)} for a in a_ba]
    return [{"motion": a.astype(np.float32)} for a in a_ba]


class ContinuousPolicy:
    def __init__(self, agent: ContinuousTD3, cfg, seed: int = 0, meta: dict | None = None):
        self.agent, self.cfg, self.meta = agent, cfg, meta or {}
        self.net_cfg, self.algo, self.obs_cfg = cfg.network, cfg.algo, cfg.obs
        self.mode = env_action_mode(cfg)
        self.layout = cfg.action.layout  # the push's options its motion follows
        self._rng = np.random.default_rng(seed)
        check_dense_map(cfg, cfg.obs.acting_only or cfg.algo.explore_map_subsamples > 1)

    def reset(self, seed: int) -> None:
        """Reseed decide()'s subsampling (as HybridPolicy.reset): an episode's decisions depend on its seed alone."""
        self._rng = np.random.default_rng(seed)

    @property
    def observes_state(self) -> bool:
        """A state baseline: its observation is the pose vector (envs/action_modes.state_vector)."""
        return self.obs_cfg.input == "state"

    @property
    def state_size(self) -> int:
        return state_dim(self.cfg)

    @classmethod
    def from_config(cls, agent: ContinuousTD3, cfg, seed: int = 0, meta: dict | None = None) -> "ContinuousPolicy":
        return cls(agent, cfg, seed=seed, meta=meta)

    def observe(self, env_obs: list[dict], rng: np.random.Generator) -> list[dict]:
        return [to_learner_obs(o, self.obs_cfg, rng) for o in env_obs]

    def act(self, obs_list: list[dict], mode: str, rng: np.random.Generator) -> tuple[list[dict], dict]:
        """mode: "random" (uniform actions, the initial steps), "explore" (actor + Gaussian noise),
        "greedy" (the actor's action). Extras: the learner action (B, A) the buffer stores, its Q."""
        b = len(obs_list)
        if mode == "random":
            a_ba = rng.uniform(-1.0, 1.0, size=(b, self.agent.action_dim))
            q = np.zeros(b, np.float32)
        else:
            obs_t = GlobalObs.from_arrays(stack(obs_list), self.cfg, self.agent.device)
            a_t, q_t = self.agent.act_values(obs_t)
            a_ba, q = a_t.cpu().numpy().astype(np.float64), q_t.cpu().numpy()
            if mode == "explore" and self.algo.exploration_noise > 0:
                a_ba = a_ba + rng.normal(0.0, self.algo.exploration_noise, size=a_ba.shape)
            elif mode not in ("explore", "greedy"):
                raise ValueError(f"unknown act mode {mode!r}")
        a_ba = np.clip(a_ba, -1.0, 1.0).astype(np.float32)
        return env_actions(a_ba, self.mode), {"learner_point": np.zeros(b, np.int64), "q": q, "action": a_ba}

    def decide(self, obs: dict[str, np.ndarray]) -> Decision:
        """Greedy on one env observation (no critic map: there is no per-point critic)."""
        lobs = self.observe([obs], self._rng)[0]
        attach_fps([lobs], self.net_cfg.backbone)
        (action,), _ = self.act([lobs], "greedy", self._rng)
        return Decision(action, None)
