"""train.compile: the networks as torch.compile'd kernels compute what eager does (to float
rounding) and learn as eager does; checkpoints are unaffected."""

import numpy as np
import pytest
import torch

from hacman_drake.learning.configs import apply_overrides, named_config
from hacman_drake.learning.hybrid_td3 import HybridTD3
from hacman_drake.learning.compile import compile_agent, compile_networks


def _batch(cfg, seed=0):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parents[2] / "scripts"))
    from bench_learner import make_raw  # the learner benchmark's replay batch: a cube on a table

    from hacman_drake.learning.train import batch_to_tensors

    n_obj, n_bg = cfg.obs.num_object_points, cfg.obs.num_background_points
    return batch_to_tensors(make_raw(cfg, n_obj, n_bg), cfg, torch.device("cpu"))


@pytest.mark.slow  # ~100 s of compiling on a 2-core CPU; train.compile=auto compiles only where bf16 is native
def test_compiled_networks_match_eager_and_leave_the_weights_alone(tiny_cfg):
    cfg = apply_overrides(tiny_cfg, ["algo.policy_delay=1"])
    torch.manual_seed(0)
    eager = HybridTD3(cfg, "cpu", seed=0)
    torch.manual_seed(0)
    compiled = HybridTD3(cfg, "cpu", seed=0)
    assert compile_agent(compiled)
    assert compiled.critic_target.backbone._compiled_call_impl is not None  # what Module.compile sets
    batch = _batch(cfg)
    from torch._dynamo.utils import counters

    counters.clear()
    for _ in range(3):  # critic, actor and target updates
        le, lc = eager.update(batch), compiled.update(batch)
    # each network pass is one graph: the plan's numba k-NN searches run before the compiled
    # backbones (inside, each was a break that split the fused kernels: 15 graphs -> 4 at 400+400)
    assert sum(counters["graph_break"].values()) == 0, dict(counters["graph_break"])
    assert lc["critic_loss"] == pytest.approx(le["critic_loss"], rel=1e-3, abs=1e-5)
    assert lc["actor_loss"] == pytest.approx(le["actor_loss"], rel=1e-3, abs=1e-5)
    for (name, pe), pc in zip(eager.state_dict()["critic"].items(), compiled.state_dict()["critic"].values()):
        np.testing.assert_allclose(pc.numpy(), pe.numpy(), rtol=1e-3, atol=1e-5, err_msg=name)
    # each target runs its own weights through its compiled modules, not the online net's
    with torch.no_grad():
        for p in compiled.critic.parameters():
            p.zero_()
        obs = batch.next_obs
        f_c = compiled.critic_target.features(obs.x_bnc, obs.plan).float()
        f_e = eager.critic_target.features(obs.x_bnc, obs.plan).float()
    np.testing.assert_allclose(f_c.numpy(), f_e.numpy(), rtol=1e-3, atol=1e-4)
    assert f_c.abs().max() > 0
    # and the weights still save and load as plain state dicts, under the same keys
    fresh = HybridTD3(cfg, "cpu", seed=0)
    assert list(compiled.state_dict()["critic"]) == list(fresh.state_dict()["critic"])
    fresh.load_state_dict(compiled.state_dict())


def test_cpu_and_paper_configs_compile_where_it_pays_and_cpu_small_does_not():
    assert named_config("cpu").train.compile == "auto" and named_config("paper").train.compile == "auto"
    assert named_config("cpu-small").train.compile is False  # test_precision_by_machine: what "auto" resolves to


@pytest.mark.slow
def test_compiled_learner_learns_the_toy_like_eager(tmp_path):
    """Same seed, same short toy run as test_learns_toy, eager and compiled: both learn, and the
    greedy success agrees within the noise of 30 episodes."""
    from tests.learning.test_learns_toy import _run

    out = {}
    for flag in ("false", "true"):
        before, after, wall = _run(tmp_path / flag, steps=1000, extra=[f"train.compile={flag}"])
        out[flag] = after
        print(f"compile={flag}: greedy success {before:.2f} -> {after:.2f} in {wall:.0f} s")
    assert out["false"] >= 0.3 and out["true"] >= 0.3
    assert abs(out["false"] - out["true"]) <= 0.33  # two binomial(30): 2.5 sd of the difference


def test_without_a_compiler_the_networks_stay_eager(tiny_cfg, monkeypatch):
    import shutil

    monkeypatch.setattr(shutil, "which", lambda name: None)
    agent = HybridTD3(tiny_cfg, "cpu", seed=0)
    with pytest.warns(UserWarning, match="no C\\+\\+ compiler"):
        assert not compile_networks(agent.actor, agent.critic)
    assert agent.actor.backbone._compiled_call_impl is None
