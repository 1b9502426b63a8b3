"""Widening a trained policy's layers (`train --init-from` a narrower checkpoint, learning/widen.py):
the wider networks compute the same maps at the first step, and their new units then learn."""

import json

import pytest
import torch

from hacman_drake.learning.configs import apply_overrides
from hacman_drake.learning.hybrid_td3 import HybridTD3
from hacman_drake.learning.widen import WidenError, widen_agent_state
from tests.learning.test_compile import _batch

WIDER = ["network.backbone.sa1_mlp=[24,48]", "network.backbone.sa2_mlp=[40,80]",
         "network.backbone.global_mlp=[72,136]", "network.backbone.fp3_mlp=[80]", "network.backbone.fp2_mlp=[72]",
         "network.backbone.fp1_mlp=[96]", "network.critic_mlp=[80,72]", "network.actor_mlp=[88]"]


def _maps(agent: HybridTD3, obs) -> list[torch.Tensor]:
    with torch.no_grad():
        out = []
        for actor, critic in ((agent.actor, agent.critic), (agent.actor_target, agent.critic_target)):
            m = actor(obs.x_bnc, obs.plan)
            out += [m, *critic.q(critic.features(obs.x_bnc, obs.plan), m)]
        return out


def _trained(cfg, updates: int = 3) -> HybridTD3:
    agent = HybridTD3(apply_overrides(cfg, ["algo.policy_delay=1"]), "cpu", seed=0)
    batch = _batch(cfg)
    for _ in range(updates):  # moments in both optimisers, targets apart from the online networks
        agent.update(batch)
    return agent


def test_wider_networks_start_with_the_narrow_ones_maps_and_moments(tiny_cfg):
    narrow = _trained(tiny_cfg)
    wide = HybridTD3(apply_overrides(tiny_cfg, ["algo.policy_delay=1", *WIDER]), "cpu", seed=1)
    wide.load_state_dict(widen_agent_state(narrow.state_dict(), wide, narrow.cfg.network))
    obs = _batch(tiny_cfg, seed=3).obs
    for a, b in zip(_maps(narrow, obs), _maps(wide, obs)):
        torch.testing.assert_close(b, a, rtol=1e-5, atol=1e-5)
    # the old units' moments are kept; the new ones start at m = 0 and at the tensor's mean v
    w_old = narrow.critic_opt.state_dict()["state"][0]
    w_new = wide.critic_opt.state_dict()["state"][0]
    rows, cols = w_old["exp_avg"].shape
    torch.testing.assert_close(w_new["exp_avg"][:rows, :cols], w_old["exp_avg"])
    assert torch.all(w_new["exp_avg"][rows:] == 0)
    torch.testing.assert_close(w_new["exp_avg_sq"][rows:], torch.full_like(w_new["exp_avg_sq"][rows:],
                                                                           float(w_old["exp_avg_sq"].mean())))
    assert wide.critic_updates == narrow.critic_updates


def test_the_new_units_learn_from_the_first_update(tiny_cfg):
    narrow = _trained(tiny_cfg)
    cfg = apply_overrides(tiny_cfg, ["algo.policy_delay=1", *WIDER])
    wide = HybridTD3(cfg, "cpu", seed=1)
    wide.load_state_dict(widen_agent_state(narrow.state_dict(), wide, narrow.cfg.network))
    out_layer = wide.critic.q1[-1].weight  # Q's last layer: weights from the new units start at 0
    old_width = narrow.critic.q1[-1].weight.shape[1]
    assert torch.all(out_layer[:, old_width:] == 0)
    wide.update(_batch(cfg))
    # every new unit that is active on the batch gets a weight out of it (a ReLU may be off for all rows)
    assert torch.count_nonzero(out_layer[:, old_width:]) >= (out_layer.shape[1] - old_width) // 2
    assert all(torch.isfinite(p).all() for p in wide.critic.parameters())


@pytest.mark.parametrize("override, message", [
    ("network.backbone.sa1_mlp=[8,32]", "only be widened"),          # a narrower layer
    ("network.critic_mlp=[64,64,64]", "only be widened"),             # a deeper head
])
def test_narrowing_or_deepening_is_refused(tiny_cfg, override, message):
    narrow = HybridTD3(tiny_cfg, "cpu", seed=0)
    other = HybridTD3(apply_overrides(tiny_cfg, [override]), "cpu", seed=1)
    with pytest.raises(WidenError, match=message):
        widen_agent_state(narrow.state_dict(), other, narrow.cfg.network)


def test_train_init_from_a_narrower_run_widens_it_and_keeps_its_buffer(tmp_path, tiny_cfg, capsys):
    """Through the CLI: `train --init-from A --init-buffer --set <wider widths>` starts from A's maps
    and transitions, records the widened keys, checkpoints and resumes at the new widths."""
    from hacman_drake import cli
    from tests.learning.test_collect_and_checkpoint import CLI_COMMON, _train_tiny

    a = _train_tiny(tmp_path, tiny_cfg, "a", 50)
    b = tmp_path / "b"
    wider = [x for kv in WIDER for x in ("--set", kv)]
    assert cli.main(["train", "--variant", "toy-planar", "--steps", "20", "--out", str(b), "--init-from", str(a),
                     "--init-buffer", "--set", "algo.initial_steps=0", *wider, *CLI_COMMON]) == 0
    meta = json.loads((b / "checkpoints" / "ckpt-000000020" / "meta.json").read_text())
    assert meta["init_from"]["buffer_transitions"] == 50 and meta["init_from"]["optimiser"] is True
    assert meta["init_from"]["changed"]["network.critic_mlp"] == [[64, 64], [80, 72]]
    assert cli.main(["train", "--resume", "--steps", "30", "--out", str(b), *CLI_COMMON]) == 0
    capsys.readouterr()
    assert cli.main(["train", "--variant", "toy-planar", "--steps", "20", "--out", str(tmp_path / "c"),
                     "--init-from", str(a), "--set", "network.actor_mlp=[32]", *CLI_COMMON]) == 2
    assert "only be widened" in capsys.readouterr().err
