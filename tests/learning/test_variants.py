"""Ablations run through the same update; impossible combinations are rejected with a clear message."""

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


@pytest.mark.parametrize("name", ["greedy", "random-location", "no-actor-map", "goal-pc", "goal-transform", "global-query"])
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


@pytest.mark.parametrize("name", ["regress-location", "no-location"])
def test_baselines_do_not_combine_with_point_ablations(tiny_cfg, name):
    with pytest.raises(ValueError, match="baseline of its own"):
        apply_overrides(tiny_cfg, ABLATIONS[name] + ["obs.goal_encoding=goal_pc"])
    with pytest.raises(ValueError, match="contact_mode regress or none"):
        apply_overrides(tiny_cfg, ["obs.input=state"])


def test_config_yaml_round_trip(tiny_cfg):
    assert config_from_dict(config_to_dict(tiny_cfg)) == tiny_cfg
    with pytest.raises(ValueError, match="unknown config key"):
        apply_overrides(tiny_cfg, ["algo.nope=1"])


def _rigid_obs(b=2, n=24, seed=0):
    """Object points (first half) with the flow of a known rigid motion: 90 deg about z, +3 cm x."""
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-0.05, 0.05, (b, n, 3)).astype(np.float32)
    mask = np.zeros((b, n), np.float32)
    mask[:, : n // 2] = 1
    R = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]], np.float32)
    flow = ((pts @ R.T + [0.03, 0, 0]) - pts) * mask[..., None]
    return {"points": pts, "flow": flow.astype(np.float32), "object_mask": mask, "valid": np.ones((b, n), np.float32)}


def test_goal_transform_encodes_the_rigid_goal_at_object_points(tiny_cfg):
    from hacman_drake.learning.networks import GOAL_ENCODINGS

    obs = _rigid_obs()
    batch = ObsBatch.from_arrays(obs, tiny_cfg.network, torch.device("cpu"), goal="goal_transform")
    x = batch.x_bnc
    assert x.shape[-1] == GOAL_ENCODINGS["goal_transform"] == 8
    obj = torch.as_tensor(obs["object_mask"]) > 0.5
    q = x[0, 0, 4:]  # quaternion of 90 deg about z: (cos 45, 0, 0, sin 45)
    torch.testing.assert_close(q, torch.tensor([np.sqrt(0.5), 0, 0, np.sqrt(0.5)], dtype=q.dtype), atol=1e-4, rtol=0)
    centroid = obs["points"][0][obs["object_mask"][0] > 0.5].mean(0)
    moved = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]]) @ centroid + [0.03, 0, 0] - centroid
    torch.testing.assert_close(x[0, 0, 1:4] * batch.plan.scale_b[0], torch.as_tensor(moved, dtype=x.dtype), atol=1e-5, rtol=0)
    assert torch.all(x[:, :, 1:][~obj] == 0)  # background points carry no goal
    assert torch.allclose(x[0, obj[0], 1:], x[0, :1, 1:].expand(int(obj[0].sum()), 7))  # the same 7 numbers


def test_goal_pc_appends_the_goal_cloud_as_non_candidates(tiny_cfg):
    obs = _rigid_obs()
    batch = ObsBatch.from_arrays(obs, tiny_cfg.network, torch.device("cpu"), goal="goal_pc")
    n = obs["points"].shape[1]
    assert batch.valid_bn.shape[1] == 2 * n and batch.x_bnc.shape[-1] == 2
    assert not batch.candidates_bn[:, n:].any()  # goal points are never contacts
    goal_label = batch.x_bnc[..., 1]
    assert torch.all(goal_label[:, :n] == 0) and torch.all(goal_label[:, n:n + n // 2] == 1)
    cfg = apply_overrides(tiny_cfg, ABLATIONS["goal-pc"])
    q, motion = HybridTD3(cfg).point_values(batch)
    assert q.shape == (2, n) and motion.shape == (2, n, 3)  # maps over the observed points only


def test_global_query_maps_see_only_the_global_feature_and_the_location(tiny_cfg):
    """Global feature + query location: moving one background point changes every point's Q the
    same way a global feature would, and two points at one location get the same Q."""
    cfg = apply_overrides(tiny_cfg, ABLATIONS["global-query"])
    agent = HybridTD3(cfg)
    obs = _rigid_obs(b=1)
    obs["points"][0, 1] = obs["points"][0, 0]  # two object points at one location
    q, motion = agent.point_values(ObsBatch.from_arrays(obs, cfg.network, torch.device("cpu")))
    torch.testing.assert_close(q[0, 0], q[0, 1])
    torch.testing.assert_close(motion[0, 0], motion[0, 1])
    f = agent.critic.features(ObsBatch.from_arrays(obs, cfg.network, torch.device("cpu")).x_bnc,
                              ObsBatch.from_arrays(obs, cfg.network, torch.device("cpu")).plan)
    g = agent.critic.backbone.global_dim
    assert f.shape[-1] == g + 3 and torch.allclose(f[0, :, :g], f[0, :1, :g].expand(f.shape[1], g))
