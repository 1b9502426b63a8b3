"""Ablations run through the same update; unbuilt ones are rejected with a clear message."""

import numpy as np
import pytest
import torch

from hacman_drake.learning.configs import ABLATIONS, apply_overrides, config_to_dict, config_from_dict
from hacman_drake.learning.hybrid_td3 import HybridTD3
from hacman_drake.learning.networks import ObsBatch
from hacman_drake.learning.train import batch_to_tensors


def _raw(rng, b=8, n=32):
    def obs():
        pts = rng.uniform(-0.1, 0.1, (b, n, 3)).astype(np.float32)
        mask = np.zeros((b, n), np.float32)
        mask[:, : n // 2] = 1
        valid = np.ones((b, n), np.float32)
        valid[:, -3:] = 0  # padding
        flow = rng.normal(0, 0.05, (b, n, 3)).astype(np.float32) * mask[..., None]
        return {"points": pts, "flow": flow, "object_mask": mask, "valid": valid}
    return {"obs": obs(), "next_obs": obs(), "point": rng.integers(0, n // 2, b),
            "motion": rng.uniform(-1, 1, (b, 3)).astype(np.float32), "reward": -rng.random(b).astype(np.float32),
            "terminated": rng.random(b) < 0.2}


@pytest.mark.parametrize("name", ["greedy", "random-location", "no-actor-map"])
def test_built_ablations_update(tiny_cfg, name):
    cfg = apply_overrides(tiny_cfg, ABLATIONS[name])
    agent = HybridTD3(cfg)
    batch = batch_to_tensors(_raw(np.random.default_rng(0)), cfg, torch.device("cpu"))
    before = [p.clone() for p in agent.actor.parameters()]
    for _ in range(cfg.algo.policy_delay):
        out = agent.update(batch)
    assert np.isfinite(out["critic_loss"]) and "actor_loss" in out
    assert any(not torch.equal(a, b) for a, b in zip(before, agent.actor.parameters()))
    if name == "no-actor-map":
        _, motion = agent.point_values(batch.obs)
        cand = batch.obs.candidates_bn
        m0 = motion[0][cand[0]]
        torch.testing.assert_close(m0, m0[:1].expand_as(m0))


def test_greedy_target_ignores_next_state(tiny_cfg):
    cfg = apply_overrides(tiny_cfg, ABLATIONS["greedy"])
    agent = HybridTD3(cfg)
    raw = _raw(np.random.default_rng(1))
    batch = batch_to_tensors(raw, cfg, torch.device("cpu"))
    agent.update(batch)  # target = r exactly, so the reported target mean is the reward mean
    out = agent.update(batch)
    assert out["target_mean"] == pytest.approx(float(np.mean(raw["reward"])), abs=1e-6)


@pytest.mark.parametrize("name", ["goal-pc", "goal-transform", "regress-location", "no-location"])
def test_unbuilt_ablations_are_rejected(tiny_cfg, name):
    with pytest.raises(ValueError, match="not built yet"):
        apply_overrides(tiny_cfg, ABLATIONS[name])


def test_config_yaml_round_trip(tiny_cfg):
    assert config_from_dict(config_to_dict(tiny_cfg)) == tiny_cfg
    with pytest.raises(ValueError, match="unknown config key"):
        apply_overrides(tiny_cfg, ["algo.nope=1"])
