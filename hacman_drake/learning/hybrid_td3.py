"""Hybrid TD3 (HACMan Section 5.2): critic map + actor map with a softmax location policy.

The location policy enters the update in two places, both over valid object points only:
  actor loss  J = -sum_i pi_loc(x_i|s) Q1(f_i(s), pi_i(s))
  target      y = r + gamma (1 - terminated) sum_i pi_loc(x_i|s') min_k Q'_k(f'_i(s'), pi'_i(s') + eps)
with y clamped to the return bounds. Truncated episodes bootstrap; terminated ones do not.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import torch
import torch.nn.functional as F

from hacman_drake.learning.configs import Config
from hacman_drake.learning.networks import GOAL_ENCODINGS, ActorMap, CriticMap, ObsBatch, QueryPoints


def location_weights(q_bn: torch.Tensor, candidates_bn: torch.Tensor, beta: float, mode: str = "softmax") -> torch.Tensor:
    """pi_loc over candidate points: softmax(Q/beta) ("softmax") or uniform ("random"); 0 elsewhere.

    A sample without candidates gets all-zero weights (it then contributes nothing).
    """
    if mode == "random":
        w = candidates_bn.to(q_bn.dtype)
        return w / w.sum(-1, keepdim=True).clamp_min(1.0)
    logits = (q_bn / beta).masked_fill(~candidates_bn, float("-inf"))
    any_b1 = candidates_bn.any(-1, keepdim=True)
    logits = torch.where(any_b1, logits, torch.zeros_like(logits))
    return torch.softmax(logits, dim=-1) * any_b1.to(q_bn.dtype)


def hybrid_target(q1_next_bn: torch.Tensor, q2_next_bn: torch.Tensor, candidates_next_bn: torch.Tensor,
                  reward_b: torch.Tensor, terminated_b: torch.Tensor, gamma: float, beta: float,
                  q_clamp: tuple[float, float], mode: str = "softmax") -> torch.Tensor:
    """y = clamp(r + gamma (1-terminated) E_{pi_loc(s')}[min(Q1', Q2')], q_clamp)."""
    qmin_bn = torch.minimum(q1_next_bn, q2_next_bn)
    w_bn = location_weights(qmin_bn, candidates_next_bn, beta, mode)
    v_b = (w_bn * qmin_bn.masked_fill(~candidates_next_bn, 0.0)).sum(-1)
    y_b = reward_b + gamma * (1.0 - terminated_b.float()) * v_b
    return y_b.clamp(q_clamp[0], q_clamp[1])


def hybrid_actor_loss(q1_bn: torch.Tensor, candidates_bn: torch.Tensor, beta: float, mode: str = "softmax") -> torch.Tensor:
    """-mean_b sum_i pi_loc_i Q1_i with pi_loc treated as a constant (it weights, it is not trained)."""
    w_bn = location_weights(q1_bn.detach(), candidates_bn, beta, mode)
    return -(w_bn * q1_bn.masked_fill(~candidates_bn, 0.0)).sum(-1).mean()


SATURATED_PREACT = 5.0  # |z| past which tanh'(z) < 2e-4


def with_preact_penalty(loss: torch.Tensor, z: torch.Tensor, mask: torch.Tensor | None,
                        weight: float) -> tuple[torch.Tensor, dict[str, float]]:
    """The actor loss plus `weight` * mean z^2 over the (masked) pre-tanh outputs z, and the share of
    outputs past +-SATURATED_PREACT, where tanh' < 2e-4 leaves them no gradient (`actor_saturation`).

    A tanh output pushed far past its bound has no gradient left (tanh'(15) ~ 4e-13): the all-6d run
    from scratch put every motion of every point at one corner within ~250 actor steps and never moved
    again (actor grad norm ~1e-10, models/checkpoints/all-6d/RESULTS.md). The penalty's pull, 2 * weight * z,
    beats the vanished Q gradient there and is small near z = 0, where Q's gradient passes."""
    m = (torch.ones_like(z) if mask is None
         else mask.to(z.dtype).reshape(*mask.shape, *(1,) * (z.dim() - mask.dim())).expand_as(z))
    n = m.sum().clamp_min(1.0)
    share = float(((z.detach().abs() > SATURATED_PREACT).to(z.dtype) * m).sum() / n)
    if weight > 0:
        loss = loss + weight * (z.pow(2) * m).sum() / n
    return loss, {"actor_saturation": share}


@dataclass
class Batch:
    obs: ObsBatch
    next_obs: ObsBatch  # B rows, or K * B (copy-major) with algo.target_subsamples = K
    point_b: torch.Tensor  # long, index into the learner's points
    motion_b3: torch.Tensor
    reward_b: torch.Tensor
    terminated_b: torch.Tensor
    primitive_b: torch.Tensor | None = None  # long, the chosen primitive (libraries of more than one)


def _grad_norm(params) -> float:
    """Global L2 norm of the gradients (one device sync, not one per tensor)."""
    norms = [p.grad.detach().float().norm() for p in params if p.grad is not None]
    return float(torch.stack(norms).norm()) if norms else 0.0


class HybridTD3:
    """Owns actor/critic maps, their targets and optimisers; `update` does one critic step (+ delayed actor).

    The TD3 skeleton (targets, schedule, optimiser steps, soft update, state) is here once; a learner
    with other networks (continuous_td3.ContinuousTD3, the baselines') overrides `_networks`,
    `_target`, `_critic_q` and `_actor_loss`.
    """

    def __init__(self, cfg: Config, device: torch.device | str = "cpu", seed: int = 0):
        self.cfg = cfg
        self.device = torch.device(device)
        torch.manual_seed(seed)
        self.num_primitives = cfg.action.layout.num_primitives
        self.actor, self.critic = (net.to(self.device) for net in self._networks())
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg.algo.lr)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=cfg.algo.lr)
        self.gen = torch.Generator(device=self.device).manual_seed(seed + 1)
        self.critic_updates = 0
        self.actor_updates = 0
        self.actor_start = cfg.algo.actor_warmup_updates

    def restart_actor_warmup(self) -> None:
        """A fine-tune (`--init-from`): the actor waits `algo.actor_warmup_updates` critic updates
        from here, while the critic re-fits to the new task's returns."""
        self.actor_start = self.critic_updates + self.cfg.algo.actor_warmup_updates

    def _networks(self) -> tuple[torch.nn.Module, torch.nn.Module]:
        width, layout = GOAL_ENCODINGS[self.cfg.obs.goal_encoding], self.cfg.action.layout
        return ActorMap(self.cfg.network, width, layout), CriticMap(self.cfg.network, width, layout)

    # ------------------------------------------------------------------ acting
    @torch.no_grad()
    def point_values(self, obs: ObsBatch) -> tuple[torch.Tensor, torch.Tensor]:
        """(Q1 map (B,N[,P]), motion map (B,N[,P],D)) of the online networks, for acting and logging."""
        motion_bc3 = self.actor(obs.x_bnc, obs.plan)
        q1_bc = self.critic.q1_only(self.critic.features(obs.x_bnc, obs.plan), motion_bc3)
        return obs.to_full(q1_bc), obs.to_full(motion_bc3)

    @torch.no_grad()
    def point_values_at(self, obs: ObsBatch, query: QueryPoints) -> tuple[torch.Tensor, torch.Tensor]:
        """(Q1 (B,q), motion (B,q,D)) at query points scored beside the set (obs.dense_map)."""
        motion_bq3 = self.actor.forward_at(obs.x_bnc, obs.plan, query)
        return self.critic.q1_only(self.critic.features_at(obs.x_bnc, obs.plan, query), motion_bq3), motion_bq3

    def _flat(self, q_bc: torch.Tensor, obs: ObsBatch) -> tuple[torch.Tensor, torch.Tensor]:
        """Q over the location policy's choices and their candidate mask: points, or (point,
        primitive) pairs flattened, invalid primitives masked out (B, C' * P)."""
        if self.num_primitives == 1:
            return q_bc, obs.candidates_bc
        cand = obs.candidates_bcp
        if cand is None:
            raise ValueError("a multi-primitive learner needs observations with 'primitive_valid'")
        return q_bc.flatten(1), cand.flatten(1)

    # ------------------------------------------------------------------ learning
    def _smoothed(self, action: torch.Tensor) -> torch.Tensor:
        """TD3's target policy smoothing: clipped Gaussian noise, then back into [-1, 1]."""
        a = self.cfg.algo
        noise = torch.randn(action.shape, generator=self.gen, device=self.device) * a.target_noise
        return (action + noise.clamp(-a.target_noise_clip, a.target_noise_clip)).clamp(-1.0, 1.0)

    def _target(self, batch: Batch) -> torch.Tensor:
        """y_b, under no_grad: the location policy's expectation over the next state's points."""
        a, nxt = self.cfg.algo, batch.next_obs
        m_next = self._smoothed(self.actor_target(nxt.x_bnc, nxt.plan))
        if self.num_primitives > 1:
            m_next = m_next * self.actor.used_pd  # entries a primitive does not read stay 0
        q1n, q2n = self.critic_target.q(self.critic_target.features(nxt.x_bnc, nxt.plan), m_next)
        q1n, cand_next = self._flat(q1n, nxt)
        q2n, _ = self._flat(q2n, nxt)
        # algo.target_subsamples = K: next_obs holds K subsamples of each s' (copy-major, K * B rows)
        b = batch.reward_b.shape[0]
        k = q1n.shape[0] // b
        y_kb = hybrid_target(q1n, q2n, cand_next, batch.reward_b.repeat(k), batch.terminated_b.repeat(k),
                             a.gamma, a.beta, a.target_clamp, a.location_policy)
        return y_kb.view(k, b).mean(0)

    def _critic_q(self, batch: Batch) -> tuple[torch.Tensor, torch.Tensor]:
        # Q(s, a) is only needed at the chosen point: the last FP layer runs on that point alone
        f_bc = self.critic.features(batch.obs.x_bnc, batch.obs.plan, batch.point_b.view(-1, 1))[:, 0]
        return self.critic.q_chosen(f_bc, batch.motion_b3, batch.primitive_b)

    def _actor_loss(self, obs: ObsBatch) -> torch.Tensor:
        a = self.cfg.algo
        with torch.no_grad():  # critic features do not depend on the actor
            f_bnc = self.critic.features(obs.x_bnc, obs.plan)
        m_bnd, z_bnd = self.actor(obs.x_bnc, obs.plan, preact=True)
        q1_bn, cand = self._flat(self.critic.q1_only(f_bnc, m_bnd), obs)
        loss = hybrid_actor_loss(q1_bn, cand, a.beta, a.location_policy)
        # over the object points the policy chooses among (valid, on the object)
        return with_preact_penalty(loss, z_bnd, obs.candidates_bc, a.actor_preact_l2)

    def update(self, batch: Batch) -> dict[str, float]:
        a = self.cfg.algo
        with torch.no_grad():
            y_b = self._target(batch)
        q1_b, q2_b = self._critic_q(batch)
        critic_loss = F.mse_loss(q1_b, y_b) + F.mse_loss(q2_b, y_b)
        critic_gn = self._optimise(self.critic_opt, self.critic, critic_loss)
        self.critic_updates += 1
        out = {"critic_loss": float(critic_loss.detach()), "q_mean": float(q1_b.detach().mean()),
               "target_mean": float(y_b.mean()),
               "critic_grad_norm": critic_gn}
        if self.critic_updates % a.policy_delay == 0 and self.critic_updates > self.actor_start:
            out.update(self._actor_step(batch.obs))
        if self.critic_updates % (a.target_update_every or a.policy_delay) == 0:
            self._soft_update()
        return out

    def _actor_step(self, obs) -> dict[str, float]:
        loss, stats = self._actor_loss(obs)
        gn = self._optimise(self.actor_opt, self.actor, loss)
        self.critic.zero_grad(set_to_none=True)  # the actor pass left grads on the Q head
        self.actor_updates += 1
        return {"actor_loss": float(loss.detach()), "actor_grad_norm": gn, **stats}

    def _optimise(self, opt: torch.optim.Optimizer, net: torch.nn.Module, loss: torch.Tensor) -> float:
        """One optimiser step on `loss`; returns the gradient norm before any clipping."""
        opt.zero_grad(set_to_none=True)
        loss.backward()
        gn = _grad_norm(net.parameters())
        if self.cfg.algo.grad_clip > 0:
            torch.nn.utils.clip_grad_norm_(net.parameters(), self.cfg.algo.grad_clip)
        opt.step()
        return gn

    @torch.no_grad()
    def _soft_update(self) -> None:
        tau = self.cfg.algo.tau
        for net, tgt in ((self.actor, self.actor_target), (self.critic, self.critic_target)):
            for p, tp in zip(net.parameters(), tgt.parameters()):
                tp.lerp_(p, tau)

    # ------------------------------------------------------------------ state
    def state_dict(self) -> dict:
        return {
            "actor": self.actor.state_dict(), "critic": self.critic.state_dict(),
            "actor_target": self.actor_target.state_dict(), "critic_target": self.critic_target.state_dict(),
            "actor_opt": self.actor_opt.state_dict(), "critic_opt": self.critic_opt.state_dict(),
            "counters": torch.tensor([self.critic_updates, self.actor_updates, self.actor_start]),
            "gen": self.gen.get_state(),
        }

    def load_state_dict(self, sd: dict, weights_only: bool = False) -> None:
        """Load networks (and, unless weights_only, optimisers, counters and noise RNG)."""
        self.actor.load_state_dict(sd["actor"])
        self.critic.load_state_dict(sd["critic"])
        self.actor_target.load_state_dict(sd.get("actor_target", sd["actor"]))
        self.critic_target.load_state_dict(sd.get("critic_target", sd["critic"]))
        if weights_only:
            return
        for opt, key in ((self.actor_opt, "actor_opt"), (self.critic_opt, "critic_opt")):
            opt.load_state_dict(sd[key])
            for group in opt.param_groups:  # torch restores the saved lr; this run's config sets it
                group["lr"] = self.cfg.algo.lr
        counters = [int(v) for v in sd["counters"]]
        self.critic_updates, self.actor_updates = counters[:2]
        # The first critic update at which the actor may step (algo.actor_warmup_updates); absent
        # from checkpoints written before it existed.
        self.actor_start = counters[2] if len(counters) > 2 else 0
        self.gen.set_state(sd["gen"])
