"""TD3 on one global feature: the learner of the Regress / No Contact Location baselines (App. B).

The actor maps the observation's global feature to one continuous action in [-1, 1]^A (regress:
location 3 + motion 3; none: motion 3) and the twin critic scores Q(s, a) on the same kind of
feature. The feature is a classification-style PointNet++'s (point-cloud input) or the flat
pose vector itself (state input). Standard TD3 (Fujimoto et al.): clipped double-Q target with
target policy smoothing, delayed actor; what it shares with HACMan's learner (targets, soft
update, optimisers, state dicts, the Q clamp, reward scale and update schedule) is inherited
from HybridTD3, so the two learners differ only in their networks and losses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from hacman_drake.envs.action_modes import state_dim as env_state_dim
from hacman_drake.learning.configs import Config
from hacman_drake.learning.hybrid_td3 import Batch, HybridTD3, with_preact_penalty
from hacman_drake.learning.networks import IN_FEATURES, ObsBatch, autocast
from hacman_drake.learning.pointnet2 import PointNet2Cls, mlp


def action_dim(cfg: Config) -> int:
    """Length of the baseline's continuous action: location + motion (regress) or motion (none); the
    motion is the push's parameters (3, or 6 with the App. C option motion=6d: "6D motion for Regress
    Contact Location")."""
    return (3 if cfg.algo.contact_mode == "regress" else 0) + cfg.action.layout.param_dims[0]


def env_action_mode(cfg: Config) -> str:
    """The env action mode a learner config acts in (envs/action_modes.py)."""
    return {"point": "point", "regress": "regress", "none": "delta"}[cfg.algo.contact_mode]


def state_dim(cfg: Config) -> int:
    """Length of obs["state"] the learner reads (0 with point-cloud input)."""
    return env_state_dim(env_action_mode(cfg)) if cfg.obs.input == "state" else 0


@dataclass
class GlobalObs:
    """A batch as the global-feature networks read it: the point cloud (ObsBatch) or the state."""

    points: ObsBatch | None
    state_bs: torch.Tensor | None

    @classmethod
    def from_arrays(cls, obs: dict, cfg: Config, device: torch.device) -> "GlobalObs":
        if cfg.obs.input == "state":
            return cls(None, torch.as_tensor(obs["state"], device=device).float())
        return cls(ObsBatch.from_arrays(obs, cfg.network, device, "flow"), None)


class GlobalEncoder(nn.Module):
    """Observation -> one feature vector (B, out_dim): PointNet++ set abstractions, or the state as is."""

    def __init__(self, cfg: Config):
        super().__init__()
        self.state = cfg.obs.input == "state"
        if self.state:
            self.out_dim = state_dim(cfg)
        else:
            self.backbone = PointNet2Cls(IN_FEATURES, cfg.network.backbone)
            self.out_dim = self.backbone.global_dim

    def forward(self, obs: GlobalObs) -> torch.Tensor:
        if self.state:
            return obs.state_bs
        return self.backbone(obs.points.x_bnc, obs.points.plan)


class GlobalActor(nn.Module):
    """a = tanh(MLP(g(s))) in [-1, 1]^A."""

    def __init__(self, cfg: Config, act_dim: int):
        super().__init__()
        self.encoder = GlobalEncoder(cfg)
        self.head = mlp([self.encoder.out_dim] + cfg.network.actor_mlp + [act_dim], last_act=False)
        self.precision = cfg.network.precision

    def forward(self, obs: GlobalObs, preact: bool = False):
        """Actions (B, A); with `preact`, (actions, pre-tanh outputs) for the actor's update."""
        device = obs.state_bs.device if obs.points is None else obs.points.x_bnc.device
        with autocast(device, self.precision):
            z = self.head(self.encoder(obs)).float()
            return (torch.tanh(z), z) if preact else torch.tanh(z)


class GlobalCritic(nn.Module):
    """Twin Q_k(g(s), a), each an MLP over [g, a], on one shared encoder (as the critic map)."""

    def __init__(self, cfg: Config, act_dim: int):
        super().__init__()
        self.encoder = GlobalEncoder(cfg)
        d = self.encoder.out_dim + act_dim
        self.q1 = mlp([d] + cfg.network.critic_mlp + [1], last_act=False)
        self.q2 = mlp([d] + cfg.network.critic_mlp + [1], last_act=False)
        self.precision = cfg.network.precision

    def features(self, obs: GlobalObs) -> torch.Tensor:
        device = obs.state_bs.device if obs.points is None else obs.points.x_bnc.device
        with autocast(device, self.precision):
            return self.encoder(obs)

    def q(self, g_bd: torch.Tensor, a_ba: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        with autocast(g_bd.device, self.precision):
            h = torch.cat([g_bd, a_ba.to(g_bd.dtype)], dim=-1)
            return self.q1(h).squeeze(-1).float(), self.q2(h).squeeze(-1).float()

    def q1_only(self, g_bd: torch.Tensor, a_ba: torch.Tensor) -> torch.Tensor:
        with autocast(g_bd.device, self.precision):
            return self.q1(torch.cat([g_bd, a_ba.to(g_bd.dtype)], dim=-1)).squeeze(-1).float()


class ContinuousTD3(HybridTD3):
    """TD3 with GlobalActor / GlobalCritic; `update` takes a Batch whose obs are GlobalObs and whose
    motion_b3 holds the whole action (B, A)."""

    def _networks(self) -> tuple[nn.Module, nn.Module]:
        self.action_dim = action_dim(self.cfg)
        return GlobalActor(self.cfg, self.action_dim), GlobalCritic(self.cfg, self.action_dim)

    @torch.no_grad()
    def act_values(self, obs: GlobalObs) -> tuple[torch.Tensor, torch.Tensor]:
        """(actor action (B, A), its Q1 (B,)) of the online networks."""
        a_ba = self.actor(obs)
        return a_ba, self.critic.q1_only(self.critic.features(obs), a_ba)

    def point_values(self, obs):  # the hybrid learner's per-point maps do not exist here
        raise TypeError("a global-feature learner has no per-point maps; use act_values")

    def _target(self, batch: Batch) -> torch.Tensor:
        """Clipped double-Q with target policy smoothing."""
        a = self.cfg.algo
        a_next = self._smoothed(self.actor_target(batch.next_obs))
        q1n, q2n = self.critic_target.q(self.critic_target.features(batch.next_obs), a_next)
        y_b = batch.reward_b + a.gamma * (1.0 - batch.terminated_b.float()) * torch.minimum(q1n, q2n)
        return y_b.clamp(*a.target_clamp)

    def _critic_q(self, batch: Batch) -> tuple[torch.Tensor, torch.Tensor]:
        return self.critic.q(self.critic.features(batch.obs), batch.motion_b3)

    def _actor_loss(self, obs: GlobalObs) -> tuple[torch.Tensor, dict[str, float]]:
        with torch.no_grad():  # the critic's feature does not depend on the actor
            g_bd = self.critic.features(obs)
        a_ba, z_ba = self.actor(obs, preact=True)
        loss = -self.critic.q1_only(g_bd, a_ba).mean()
        return with_preact_penalty(loss, z_ba, None, self.cfg.algo.actor_preact_l2)


def to_batch(s: dict, cfg: Config, device: torch.device) -> Batch:
    """A replay sample as the continuous learner's Batch (the whole action in motion_b3)."""
    t = lambda v: torch.as_tensor(v, device=device)  # noqa: E731
    return Batch(obs=GlobalObs.from_arrays(s["obs"], cfg, device), next_obs=GlobalObs.from_arrays(s["next_obs"], cfg, device),
                 point_b=t(np.zeros(len(s["reward"]), np.int64)), motion_b3=t(s["motion"]).float(),
                 reward_b=t(s["reward"]).float(), terminated_b=t(s["terminated"]))
