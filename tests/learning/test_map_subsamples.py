"""obs.map_subsamples: the dense maps averaged over several learner subsamples of one observation."""

import numpy as np
import pytest

from hacman_drake.learning.agents import make_agent, make_policy
from hacman_drake.learning.configs import apply_overrides, named_config
from hacman_drake.learning.observations import LEARNER_KEYS, stack, to_learner_obs

from tests.learning.test_dense_map import _env_obs


def test_the_first_subsample_is_the_one_drawn_without_the_option():
    """So an eval with the option pairs episode by episode with one without it."""
    obs = _env_obs(np.random.default_rng(1))
    plain = named_config("cpu-small").obs
    averaged = apply_overrides(named_config("cpu-small"), ["obs.map_subsamples=4", "obs.map_points=env"]).obs
    a = to_learner_obs(obs, plain, np.random.default_rng(5))
    b = to_learner_obs(obs, averaged, np.random.default_rng(5))
    for key in (*LEARNER_KEYS, "index"):
        np.testing.assert_array_equal(a[key], b[key])
    assert b["ensemble_points"].shape == (3, 64, 3) and b["ensemble_valid"].shape == (3, 64)
    env_object = set(np.flatnonzero((obs["valid"] > 0.5) & (obs["object_mask"] > 0.5)))
    draws = [a["index"]]
    for m in range(3):  # each further draw: 32 of the env's object points, not the first's
        on_object = b["ensemble_object_mask"][m] > 0.5
        assert on_object.sum() == 32
        points = b["ensemble_points"][m][on_object]
        rows = [int(np.argmin(np.abs(obs["points"] - p).sum(1))) for p in points]
        assert set(rows) <= env_object
        draws.append(np.array(rows))
    assert len({tuple(sorted(d[:32])) for d in draws}) == 4
    assert "query_points" in b  # it scores every env object point, as obs.dense_map does


def test_the_averaged_map_is_the_mean_of_each_subsamples_dense_map_and_the_policy_acts_on_its_argmax():
    cfg = apply_overrides(named_config("cpu-small"), ["obs.map_subsamples=3", "obs.map_points=env"])
    dense = apply_overrides(named_config("cpu-small"), ["obs.dense_map=true"])
    agent = make_agent(cfg, "cpu", seed=0)
    obs_list = [_env_obs(np.random.default_rng(s)) for s in (1, 2)]
    lobs = [to_learner_obs(o, cfg.obs, np.random.default_rng(7 + i)) for i, o in enumerate(obs_list)]
    actions, extra = make_policy(agent, cfg).act(lobs, "greedy", np.random.default_rng(0))
    one = make_policy(agent, dense)
    for b, lo in enumerate(lobs):  # each subsample on its own, as a dense_map policy scores it
        singles = [{**{k: lo[k] for k in ("index", *LEARNER_KEYS)}, **{k: lo[k] for k in lo if k.startswith("query")}}]
        singles += [{**{k: lo["ensemble_" + k][m] for k in LEARNER_KEYS}, "index": lo["index"],
                     **{k: lo[k] for k in lo if k.startswith("query")}} for m in range(2)]
        q = np.stack([one.maps_at_queries(stack([s]))[0][0] for s in singles])
        motion = np.stack([one.maps_at_queries(stack([s]))[1][0] for s in singles])
        np.testing.assert_allclose(extra["q_map"][b], q.mean(0), rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(extra["motion_map"][b], motion.mean(0), rtol=1e-5, atol=1e-6)
        valid = lo["query_valid"] > 0.5
        j = int(np.argmax(np.where(valid, q.mean(0), -np.inf)))
        assert actions[b]["point"] == lo["query_index"][j]
        np.testing.assert_allclose(actions[b]["motion"], np.clip(motion.mean(0)[j], -1, 1), atol=1e-6)
        assert not np.allclose(q[0], q[1])  # the subsamples do disagree: the mean is not one of them


def test_decide_shows_the_averaged_map_at_every_env_object_point():
    cfg = apply_overrides(named_config("cpu-small"), ["obs.map_subsamples=4", "obs.map_points=env"])
    decision = make_policy(make_agent(cfg, "cpu", seed=0), cfg, seed=3).decide(_env_obs(np.random.default_rng(1)))
    cmap = decision.critic_map
    assert len(cmap.q_k) == 113
    assert cmap.q_k[cmap.chosen] == cmap.q_k.max()


@pytest.mark.parametrize("value", ["0", "-2", "1.5"])
def test_a_map_subsamples_below_one_or_fractional_is_refused(value):
    with pytest.raises(ValueError, match="obs.map_subsamples"):
        apply_overrides(named_config("cpu-small"), [f"obs.map_subsamples={value}"])


def test_collection_explores_on_the_mean_map_at_the_stored_subsamples_own_points():
    """algo.explore_map_subsamples: the stored observation is the first subsample, the chosen point
    one of its own object points, and the map the softmax draws from the mean over subsamples."""
    cfg = apply_overrides(named_config("cpu-small"), ["algo.explore_map_subsamples=3"])
    agent = make_agent(cfg, "cpu", seed=0)
    policy = make_policy(agent, cfg)
    obs = _env_obs(np.random.default_rng(1))
    lo = to_learner_obs(obs, cfg.obs, np.random.default_rng(5), subsamples=3)
    plain = to_learner_obs(obs, cfg.obs, np.random.default_rng(5))
    np.testing.assert_array_equal(lo["index"], plain["index"])
    assert "query_points" not in lo and lo["ensemble_points"].shape[0] == 2
    actions, extra = policy.act([lo], "explore", np.random.default_rng(0))
    k = int(extra["learner_point"][0])
    assert lo["object_mask"][k] > 0.5 and actions[0]["point"] == lo["index"][k]
    own = (lo["valid"] > 0.5) & (lo["object_mask"] > 0.5)
    # the mean of each subsample's map at the first subsample's points (as queries)
    dense = make_policy(agent, apply_overrides(named_config("cpu-small"), ["obs.dense_map=true"]))
    query = {"query_points": lo["points"], "query_flow": lo["flow"], "query_valid": own.astype(np.float32)}
    rows = [{k2: lo[k2] for k2 in LEARNER_KEYS}] + [{k2: lo["ensemble_" + k2][m] for k2 in LEARNER_KEYS} for m in range(2)]
    q = np.stack([dense.maps_at_queries(stack([{**r, **query}]))[0][0] for r in rows]).mean(0)
    np.testing.assert_allclose(extra["q_map"][0][own], q[own], rtol=1e-5, atol=1e-6)
    # the plain map at its own points is the first row's: the average differs from it
    _, plain_extra = policy.act([plain], "greedy", np.random.default_rng(0))
    assert not np.allclose(plain_extra["q_map"][0][own], q[own])


def test_a_baseline_refuses_explore_map_subsamples():
    from hacman_drake.learning.configs import ABLATIONS

    cfg = apply_overrides(named_config("cpu-small"), [*ABLATIONS["regress-location"], "algo.explore_map_subsamples=2"])
    with pytest.raises(ValueError, match="per-point maps"):
        make_policy(make_agent(cfg, "cpu", seed=0), cfg)


def test_a_run_explores_on_averaged_maps_and_stores_the_first_subsample(tmp_path):
    from hacman_drake.learning.train import RunOptions, Trainer

    cfg = apply_overrides(named_config("cpu-small"), ["algo.explore_map_subsamples=3", "algo.initial_steps=0",
                                                      "train.buffer_size=200", "train.eval_every=1000",
                                                      "obs.num_object_points=8", "obs.num_background_points=8"])
    opts = RunOptions(variant="toy-planar", out_dir=tmp_path / "run", total_steps=12, num_workers=2,
                      processes=False, progress=False, tensorboard=False)
    trainer = Trainer(cfg, opts)
    trainer.run()
    assert trainer.env_steps == 12 and len(trainer.buffer) == 12
    batch = trainer.buffer.sample(6, np.random.default_rng(0))
    assert batch["obs"]["points"].shape[1] == 16  # the one stored subsample, not the ride-alongs


def test_map_points_subsample_averages_at_the_first_subsamples_own_points():
    """obs.map_points=subsample: no env-point queries; the chosen point is one of the first
    subsample's, by the mean of the subsamples' maps there (what collection does)."""
    cfg = apply_overrides(named_config("cpu-small"), ["obs.map_subsamples=3"])  # map_points=subsample, the default
    assert cfg.obs.map_points == "subsample" and not cfg.obs.scores_env_points
    assert cfg.obs.decision_rule == {"dense_map": False, "map_subsamples": 3, "map_points": "subsample"}
    agent = make_agent(cfg, "cpu", seed=0)
    obs = _env_obs(np.random.default_rng(1))
    lo = to_learner_obs(obs, cfg.obs, np.random.default_rng(5))
    assert "query_points" not in lo and lo["ensemble_points"].shape[0] == 2
    actions, extra = make_policy(agent, cfg).act([lo], "greedy", np.random.default_rng(0))
    k = int(extra["learner_point"][0])
    own = (lo["valid"] > 0.5) & (lo["object_mask"] > 0.5)
    assert own[k] and actions[0]["point"] == lo["index"][k]
    assert extra["q_map"][0][k] == extra["q_map"][0][own].max()
    collect = apply_overrides(named_config("cpu-small"), ["algo.explore_map_subsamples=3"])
    _, same = make_policy(agent, collect).act([lo], "greedy", np.random.default_rng(0))
    np.testing.assert_allclose(same["q_map"][0][own], extra["q_map"][0][own])
    decision = make_policy(agent, cfg, seed=3).decide(obs)
    assert len(decision.critic_map.q_k) == 64  # the subsample's points, as a plain policy shows
    with pytest.raises(ValueError, match="obs.map_points"):
        apply_overrides(named_config("cpu-small"), ["obs.map_points=everywhere"])
