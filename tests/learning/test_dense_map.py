"""obs.dense_map: the maps at every env object point, the learner's subsample as context."""

import numpy as np
import pytest
import torch

from hacman_drake.learning.agents import make_agent, make_policy
from hacman_drake.learning.configs import ABLATIONS, apply_overrides, named_config
from hacman_drake.learning.networks import ObsBatch
from hacman_drake.learning.observations import to_learner_obs


def _env_obs(rng: np.random.Generator, n_obj: int = 120, n_bg: int = 120, missing: int = 7) -> dict:
    """An env observation as perception lays it out: object slots first, some left empty."""
    n = n_obj + n_bg
    points = np.concatenate([rng.normal(0.0, 0.03, (n_obj, 3)) + [0.5, 0.0, 0.05],
                             rng.uniform(-0.2, 0.2, (n_bg, 3)) * [1, 1, 0] + [0.5, 0.0, 0.0]]).astype(np.float32)
    flow = np.zeros((n, 3), np.float32)
    flow[:n_obj] = rng.normal(0.0, 0.05, (n_obj, 3))
    mask = np.zeros(n, np.float32)
    mask[: n_obj - missing] = 1.0
    valid = np.ones(n, np.float32)
    valid[n_obj - missing: n_obj] = 0.0
    return {"points": points, "flow": flow, "object_mask": mask, "valid": valid, "normals": np.zeros_like(points)}


@pytest.mark.parametrize("name", ["cpu-small", "cpu"])
def test_queries_at_the_sets_own_points_reproduce_its_maps(name):
    cfg = apply_overrides(named_config(name), ["obs.num_object_points=48", "obs.num_background_points=48"])
    torch.manual_seed(0)
    agent = make_agent(cfg, "cpu", seed=0)
    rng = np.random.default_rng(0)
    lobs = [to_learner_obs(_env_obs(rng), cfg.obs, rng) for _ in range(3)]
    batch = {k: np.stack([o[k] for o in lobs]) for k in ("points", "flow", "object_mask", "valid")}
    obs_t = ObsBatch.from_arrays(batch, cfg.network, agent.device)
    q_bn, m_bn3 = agent.point_values(obs_t)
    own = torch.as_tensor(batch["valid"] * batch["object_mask"])
    query = obs_t.queries(torch.as_tensor(batch["points"]), torch.as_tensor(batch["flow"]), own)
    q_bq, m_bq3 = agent.point_values_at(obs_t, query)
    sel = own > 0.5
    torch.testing.assert_close(q_bq[sel], q_bn[sel], rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(m_bq3[sel], m_bn3[sel], rtol=1e-5, atol=1e-6)


def test_dense_decision_scores_every_env_object_point_and_acts_on_one():
    cfg = apply_overrides(named_config("cpu-small"), ["obs.dense_map=true"])
    agent = make_agent(cfg, "cpu", seed=0)
    policy = make_policy(agent, cfg, seed=3)
    obs = _env_obs(np.random.default_rng(1))
    decision = policy.decide(obs)
    env_object = np.flatnonzero((obs["valid"] > 0.5) & (obs["object_mask"] > 0.5))
    cmap = decision.critic_map
    assert len(cmap.q_k) == len(env_object) == 113  # all of them, not the learner's 32
    np.testing.assert_allclose(cmap.points_k3, obs["points"][env_object])
    assert decision.action["point"] == env_object[cmap.chosen]
    assert cmap.q_k[cmap.chosen] == cmap.q_k.max()  # greedy over the dense map
    np.testing.assert_allclose(decision.action["motion"], np.clip(cmap.motion_k3[cmap.chosen], -1, 1))
    # the subsample the networks saw is drawn as without the option, so evals pair episode by episode
    plain = apply_overrides(cfg, ["obs.dense_map=false"])
    a = to_learner_obs(obs, cfg.obs, np.random.default_rng(5))
    b = to_learner_obs(obs, plain.obs, np.random.default_rng(5))
    np.testing.assert_array_equal(a["index"], b["index"])


@pytest.mark.parametrize("option", ["obs.dense_map=true", "obs.map_subsamples=4"])
def test_training_refuses_dense_map(tmp_path, option):
    from hacman_drake.learning.train import RunOptions, Trainer

    cfg = apply_overrides(named_config("cpu-small"), [option])
    with pytest.raises(ValueError, match="are for acting"):
        Trainer(cfg, RunOptions(variant="toy-planar", out_dir=tmp_path / "run"))


@pytest.mark.parametrize("method", [["network.point_features=global_query"], ABLATIONS["regress-location"],
                                    ABLATIONS["no-location"]], ids=["global-query", "regress-location", "no-location"])
def test_dense_map_is_refused_where_no_per_point_map_exists(method):
    """A continuous baseline has one action, global_query no per-point features: the option is an
    error when the policy is built, not a silent no-op."""
    cfg = apply_overrides(named_config("cpu-small"), [*method, "obs.dense_map=true"])
    agent = make_agent(cfg, "cpu", seed=0)
    with pytest.raises(ValueError, match="per-point maps"):
        make_policy(agent, cfg)
    plain = apply_overrides(cfg, ["obs.dense_map=false"])
    make_policy(make_agent(plain, "cpu", seed=0), plain)  # the same method without it builds


def test_run_turns_dense_maps_on_only_for_a_subsampling_learner_without_a_word_from_the_user():
    from hacman_drake.policy.commands import _wants_dense_map

    def config(name, *over):
        return apply_overrides(named_config(name), list(over))

    small = config("cpu-small")
    assert _wants_dense_map(small, [])
    assert not _wants_dense_map(small, ["obs.dense_map=false"])
    assert not _wants_dense_map(config("cpu"), [])  # sees all 400 object points already
    assert not _wants_dense_map(config("cpu-small", "network.point_features=global_query"), [])
    assert not _wants_dense_map(config("cpu-small", *ABLATIONS["regress-location"]), [])  # one action, no map


@pytest.mark.parametrize("over", [[], ["obs.map_subsamples=3"]], ids=["one-map", "mean-of-3"])
def test_show_dense_displays_every_env_object_point_and_keeps_the_learners_decision(over):
    """`run`'s default for a subsampling learner: the same action as eval's rule, the map shown at
    every env object point (scored with the same subsample(s) as context)."""
    cfg = apply_overrides(named_config("cpu-small"), over)
    agent = make_agent(cfg, "cpu", seed=0)
    obs = _env_obs(np.random.default_rng(1))
    plain = make_policy(agent, cfg, seed=3).decide(obs)
    shown_policy = make_policy(agent, cfg, seed=3)
    shown_policy.show_dense = True
    shown = shown_policy.decide(obs)
    assert shown.action["point"] == plain.action["point"]
    np.testing.assert_allclose(shown.action["motion"], plain.action["motion"])
    env_object = np.flatnonzero((obs["valid"] > 0.5) & (obs["object_mask"] > 0.5))
    cmap = shown.critic_map
    assert len(cmap.q_k) == len(env_object) == 113 and len(plain.critic_map.q_k) == 64
    assert env_object[cmap.chosen] == shown.action["point"] == cmap.chosen_env_index
    # at the learner's own object points the displayed map is the learner's map
    own = plain.critic_map
    rows = [int(np.flatnonzero(env_object == e)[0]) for e in
            [int(np.argmin(np.abs(obs["points"] - p).sum(1))) for p in own.points_k3[own.object_mask_k > 0.5]]]
    np.testing.assert_allclose(cmap.q_k[rows], own.q_k[own.object_mask_k > 0.5], rtol=1e-3, atol=1e-3)
