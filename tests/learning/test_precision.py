"""bf16 autocast at the paper's network sizes (the `paper` config): the critic's Q values and the
gradients of both losses agree with fp32 on the same weights and batch, to bf16's rounding.

The toy runs (test_learns_toy, slow) compare learning at small sizes; this checks what could
differ at large ones: long reductions (K = 1024 global features, 64 neighbours) in bf16."""

import copy
import sys
from pathlib import Path

import pytest
import torch
import torch.nn.functional as F

from hacman_drake.learning.configs import apply_overrides, named_config
from hacman_drake.learning.hybrid_td3 import HybridTD3
from hacman_drake.learning.train import batch_to_tensors

sys.path.insert(0, str(Path(__file__).parents[2] / "scripts"))
from bench_learner import make_raw  # noqa: E402  (the benchmark's replay batch: a cube on a table)


def _flat_grad(net: torch.nn.Module) -> torch.Tensor:
    return torch.cat([p.grad.flatten() for p in net.parameters() if p.grad is not None])


def _cosine(a: torch.Tensor, b: torch.Tensor) -> float:
    return float(F.cosine_similarity(a, b, dim=0))


def test_paper_networks_in_bf16_match_fp32():
    cfg = apply_overrides(named_config("paper"), ["algo.batch_size=8", "train.compile=false", "network.precision=bf16",
                                                  "obs.num_object_points=200", "obs.num_background_points=200"])
    torch.manual_seed(0)
    bf16 = HybridTD3(cfg, "cpu", seed=0)
    fp32 = HybridTD3(apply_overrides(cfg, ["network.precision=fp32"]), "cpu", seed=0)
    fp32.load_state_dict(copy.deepcopy(bf16.state_dict()))
    batch = batch_to_tensors(make_raw(cfg, 200, 200), cfg, torch.device("cpu"))
    y_b = torch.linspace(-15.0, -1.0, cfg.algo.batch_size)  # fixed targets: compare the critic alone

    out = {}
    for name, agent in (("bf16", bf16), ("fp32", fp32)):
        q1, q2 = agent._critic_q(batch)
        (F.mse_loss(q1, y_b) + F.mse_loss(q2, y_b)).backward()
        critic_grad = _flat_grad(agent.critic)
        agent.critic.zero_grad(set_to_none=True)
        agent._actor_loss(batch.obs)[0].backward()
        out[name] = (torch.cat([q1, q2]).detach(), critic_grad, _flat_grad(agent.actor))

    (q_b, gc_b, ga_b), (q_f, gc_f, ga_f) = out["bf16"], out["fp32"]
    scale = q_f.abs().max()
    assert scale > 0
    assert (q_b - q_f).abs().max() <= 0.02 * scale + 1e-3, (q_b, q_f)
    assert _cosine(gc_b, gc_f) > 0.99, _cosine(gc_b, gc_f)
    assert _cosine(ga_b, ga_f) > 0.99, _cosine(ga_b, ga_f)
    assert gc_b.norm() / gc_f.norm() == pytest.approx(1.0, rel=0.05)
