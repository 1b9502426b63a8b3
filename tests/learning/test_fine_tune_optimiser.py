"""What a fine-tune takes from a loaded checkpoint and what it takes from its own config: the
learning rate is the run's, and the actor may wait for the critic (algo.actor_warmup_updates)."""

import torch

from hacman_drake.learning.configs import apply_overrides
from hacman_drake.learning.hybrid_td3 import HybridTD3
from tests.learning.test_compile import _batch


def _params(net: torch.nn.Module) -> list[torch.Tensor]:
    return [p.detach().clone() for p in net.parameters()]


def _same(a: list[torch.Tensor], b: list[torch.Tensor]) -> bool:
    return all(torch.equal(x, y) for x, y in zip(a, b))


def test_a_loaded_optimiser_runs_at_this_runs_learning_rate(tiny_cfg):
    source = HybridTD3(apply_overrides(tiny_cfg, ["algo.lr=1e-3"]), "cpu", seed=0)
    source.update(_batch(tiny_cfg))
    agent = HybridTD3(apply_overrides(tiny_cfg, ["algo.lr=1e-4"]), "cpu", seed=1)
    agent.load_state_dict(source.state_dict())
    for opt in (agent.actor_opt, agent.critic_opt):
        assert [g["lr"] for g in opt.param_groups] == [1e-4]
    assert opt.state  # the moments came with it


def test_the_actor_waits_for_its_warmup_from_a_fine_tunes_start(tiny_cfg):
    tiny_cfg = apply_overrides(tiny_cfg, ["algo.policy_delay=2"])
    cfg = apply_overrides(tiny_cfg, ["algo.actor_warmup_updates=6"])
    batch = _batch(cfg)
    source = HybridTD3(tiny_cfg, "cpu", seed=0)
    for _ in range(4):
        source.update(batch)
    assert source.actor_updates == 2  # no warmup by default

    agent = HybridTD3(cfg, "cpu", seed=1)
    agent.load_state_dict(source.state_dict())
    agent.restart_actor_warmup()  # what train's --init-from does
    actor0, critic0 = _params(agent.actor), _params(agent.critic)
    for _ in range(6):
        agent.update(batch)
    assert agent.actor_updates == 2 and _same(actor0, _params(agent.actor))  # held
    assert not _same(critic0, _params(agent.critic))  # while the critic learns
    agent.update(batch), agent.update(batch)
    assert agent.actor_updates == 3 and not _same(actor0, _params(agent.actor))

    resumed = HybridTD3(cfg, "cpu", seed=2)  # a resume keeps the fine-tune's start
    resumed.load_state_dict(agent.state_dict())
    assert resumed.actor_start == agent.actor_start == 4 + 6


def test_checkpoints_with_two_counters_still_load(tiny_cfg):
    source = HybridTD3(tiny_cfg, "cpu", seed=0)
    sd = source.state_dict()
    sd["counters"] = sd["counters"][:2]
    agent = HybridTD3(tiny_cfg, "cpu", seed=1)
    agent.load_state_dict(sd)
    assert agent.actor_start == 0
