"""The four baselines (paper App. B): heads, bounding-box projection, state observation, the learner's
update, the replay layout, and each one trained on the toy and evaluated from its checkpoint."""

import json

import numpy as np
import pytest
import torch

from hacman_drake.envs import action_modes as modes
from hacman_drake.envs.spaces import InvalidActionError
from hacman_drake.envs.toy import ToyPushEnv
from hacman_drake.learning.agents import env_options, make_agent, make_policy, required_env_options
from hacman_drake.learning.configs import ABLATIONS, apply_overrides, config_from_dict, config_to_dict
from hacman_drake.learning.continuous_td3 import ContinuousTD3, GlobalObs, action_dim, state_dim, to_batch
from hacman_drake.learning.observations import attach_fps, stack, to_learner_obs
from hacman_drake.learning.replay_buffer import ReplayBuffer

BASELINES = ["regress-location", "regress-location-state", "no-location", "no-location-state"]


def _cfg(tiny_cfg, name):
    return apply_overrides(tiny_cfg, ABLATIONS[name])


def _toy_obs(cfg, b=8, seed=0):
    """Learner observations from the toy in the config's action mode (with its state when asked)."""
    env = ToyPushEnv(num_object_points=16, num_background_points=16, seed=seed,
                     **{k: v for k, v in required_env_options(cfg).items()})
    rng = np.random.default_rng(seed)
    out = []
    for i in range(b):
        obs, _ = env.reset(seed=seed + i)
        out.append(to_learner_obs(obs, cfg.obs, rng))
    attach_fps(out, cfg.network.backbone)
    return out


@pytest.mark.parametrize("name", BASELINES)
def test_baseline_heads_have_the_papers_shapes(tiny_cfg, name):
    cfg = _cfg(tiny_cfg, name)
    agent = make_agent(cfg, seed=0)
    assert isinstance(agent, ContinuousTD3)
    want_a = 6 if name.startswith("regress") else 3  # location 3 + motion 3, or motion 3
    want_s = {"regress-location-state": 14, "no-location-state": 21}.get(name, 0)  # 7 per pose
    assert action_dim(cfg) == want_a and state_dim(cfg) == want_s
    obs = GlobalObs.from_arrays(stack(_toy_obs(cfg)), cfg, torch.device("cpu"))
    a_ba, q_b = agent.act_values(obs)
    assert a_ba.shape == (8, want_a) and q_b.shape == (8,)
    assert float(a_ba.abs().max()) <= 1.0
    g = agent.critic.features(obs)
    assert g.shape == (8, want_s or cfg.network.backbone.global_mlp[-1])
    q1, q2 = agent.critic.q(g, a_ba)
    assert q1.shape == q2.shape == (8,)
    if want_s == 0:  # classification-style: no feature-propagation layers in the backbone
        assert not any(k.startswith("fp") for k, _ in agent.actor.encoder.backbone.named_parameters())


@pytest.mark.parametrize("name", BASELINES)
def test_baseline_update_trains_critic_and_actor(tiny_cfg, name):
    cfg = _cfg(tiny_cfg, name)
    agent = make_agent(cfg, seed=0)
    rng = np.random.default_rng(0)
    obs, nxt = stack(_toy_obs(cfg, seed=0)), stack(_toy_obs(cfg, seed=50))
    sample = {"obs": obs, "next_obs": nxt, "motion": rng.uniform(-1, 1, (8, action_dim(cfg))).astype(np.float32),
              "reward": -rng.random(8).astype(np.float32), "terminated": rng.random(8) < 0.3}
    before = [p.detach().clone() for p in agent.actor.parameters()]
    out = {}
    for _ in range(cfg.algo.policy_delay):
        out.update(agent.update(to_batch(sample, cfg, torch.device("cpu"))))
    assert np.isfinite(out["critic_loss"]) and np.isfinite(out["actor_loss"])
    assert agent.actor_updates == 1 and agent.critic_updates == cfg.algo.policy_delay
    assert any(not torch.equal(a, b) for a, b in zip(before, agent.actor.parameters()))
    # the paper's table: actor 0.25 per env step for the point-cloud ones (8 of 2 critic updates per
    # step), targets kept at 0.5 (every 4th); the state ones as HACMan (actor and targets every 4th)
    point_cloud = name in ("regress-location", "no-location")
    assert cfg.algo.policy_delay == (8 if point_cloud else 4)
    assert cfg.algo.target_update_every == (4 if point_cloud else 0)
    fresh = make_agent(cfg, seed=0)  # after 4 critic updates the targets have moved in both; the actor only
    target_before = [p.detach().clone() for p in fresh.critic_target.parameters()]  # in the state ones
    for _ in range(4):
        fresh.update(to_batch(sample, cfg, torch.device("cpu")))
    assert any(not torch.equal(a, b) for a, b in zip(target_before, fresh.critic_target.parameters()))
    assert fresh.actor_updates == (0 if point_cloud else 1)


def test_paper_baseline_hyperparameters(tiny_cfg):
    lam = {n: _cfg(tiny_cfg, n).algo.ee_distance_weight for n in BASELINES}
    assert lam == {"regress-location": 0.0, "regress-location-state": 0.0, "no-location": 1.0, "no-location-state": 5.0}
    assert required_env_options(_cfg(tiny_cfg, "no-location-state")) == {
        "action_mode": "delta", "ee_distance_weight": 5.0, "state_obs": True}
    assert required_env_options(_cfg(tiny_cfg, "regress-location")) == {"action_mode": "regress"}
    assert required_env_options(tiny_cfg) == {}  # HACMan: the env as it is
    with pytest.raises(ValueError, match="contradicts the method"):
        env_options(_cfg(tiny_cfg, "regress-location"), {"action_mode": "point"})
    assert env_options(_cfg(tiny_cfg, "regress-location"), {"max_steps": 5}) == {"max_steps": 5, "action_mode": "regress"}


def test_configs_without_the_new_keys_still_load(tiny_cfg):
    d = config_to_dict(tiny_cfg)
    for section, key in (("obs", "input"), ("algo", "ee_distance_weight"), ("algo", "target_update_every")):
        del d[section][key]
    cfg = config_from_dict(d, complete=True)
    assert cfg == tiny_cfg and cfg.obs.input == "points" and cfg.algo.target_update_every == 0


def test_bounding_box_projection():
    pts = np.array([[0.1, 0.2, 0.0], [0.2, 0.3, 0.06], [0.15, 0.2, 0.03], [5.0, 5.0, 5.0], [9.0, 9.0, 9.0]])
    mask = np.array([1, 1, 1, 0, 1.0])
    valid = np.array([1, 1, 1, 1, 0.0])  # background and padding are not the object
    centre, half = modes.object_bbox(pts, mask, valid)
    np.testing.assert_allclose(centre, [0.15, 0.25, 0.03])
    np.testing.assert_allclose(half, [0.05, 0.05, 0.03])
    for loc, want in (([0, 0, 0], [0.15, 0.25, 0.03]), ([1, -1, 1], [0.2, 0.2, 0.06]), ([-1, 1, -1], [0.1, 0.3, 0.0]),
                      ([0.5, 0, -0.5], [0.175, 0.25, 0.015])):
        contact, normal, offset = modes.regress_contact(np.array(loc, float), centre, half)
        np.testing.assert_allclose(contact, want, atol=1e-12)
        np.testing.assert_allclose(normal, [0, 0, 1])  # always approached from the top
        assert offset == pytest.approx(0.1)  # from the box's longest side above the location
    np.testing.assert_allclose(modes.delta_start(centre, half), [0.15, 0.25, 0.13, 0, 0, 0])
    with pytest.raises(InvalidActionError, match="no object points"):
        modes.object_bbox(pts, np.zeros(5), valid)
    with pytest.raises(InvalidActionError):
        modes.validate_regress({"location": [0, 0, 2], "motion": [0, 0, 0]})


def test_ee_distance_term():
    obj = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    m = v = np.ones(2)
    assert modes.ee_distance_term(np.array([0.0, 0.0, 0.04]), obj, m, v, 5.0) == 0.0  # within 5 cm
    assert modes.ee_distance_term(np.array([0.0, 0.0, 0.15]), obj, m, v, 5.0) == pytest.approx(-5.0 * 0.10)
    assert modes.ee_distance_term(np.array([0.2, 0.0, 0.0]), obj, m, v, 1.0) == pytest.approx(-0.05)


def test_toy_state_observation_and_modes():
    env = ToyPushEnv(num_object_points=16, num_background_points=16, seed=0, action_mode="delta", state_obs=True,
                     ee_distance_weight=1.0)
    obs, _ = env.reset(seed=3)
    s = obs["state"]
    assert s.shape == (21,) and env.observation_space.contains(obs)
    np.testing.assert_allclose(s[:3], env.pos, atol=1e-6)
    np.testing.assert_allclose(s[7:10], env.goal_pos, atol=1e-6)
    np.testing.assert_allclose(s[14:17], env.gripper, atol=1e-6)
    assert env.gripper[2] > env.pos[2] + env.h[2]  # starts above the box
    for q in (s[3:7], s[10:14], s[17:21]):
        assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-5) and q[0] >= 0
    g0 = env.gripper.copy()
    _, r, *_ , info = env.step({"motion": np.array([1.0, 0.0, 0.0])})
    np.testing.assert_allclose(env.gripper - g0, [env.action_scale, 0, 0])
    assert r <= -env.goal_distance() + 1e-9 and "ee_distance_term" in info
    env = ToyPushEnv(num_object_points=16, num_background_points=16, seed=0, action_mode="regress")
    obs, _ = env.reset(seed=3)
    assert "state" not in obs and set(env.action_space.spaces) == {"location", "motion"}
    p0 = env.pos.copy()  # a location on the box's -x side pushed +x moves it +x
    env.step({"location": np.array([-1.0, 0.0, 0.0]), "motion": np.array([1.0, 0.0, 0.0])})
    assert env.pos[0] - p0[0] > 0.01


def test_replay_buffer_stores_state_and_whole_actions(tmp_path, tiny_cfg):
    cfg = _cfg(tiny_cfg, "no-location-state")
    obs = _toy_obs(cfg, b=3)
    buf = ReplayBuffer(10, 32, backbone=cfg.network.backbone, state_dim=21, action_dim=3)
    hs = [buf.add_obs(dict(o)) for o in obs]
    buf.add(hs[0], 0, np.array([0.1, -0.2, 0.3], np.float32), -0.5, False, hs[1])
    buf.add(hs[1], 0, np.array([0.4, 0.5, -0.6], np.float32), -0.4, True, hs[2])
    buf.save(str(tmp_path / "b.npz"))
    back = ReplayBuffer.load(str(tmp_path / "b.npz"), backbone=cfg.network.backbone)
    assert back.state_dim == 21 and back.action_dim == 3
    s = back.sample(16, np.random.default_rng(0))
    assert s["obs"]["state"].shape == (16, 21) and s["motion"].shape == (16, 3)
    first = s["motion"][:, 0] == np.float32(0.1)
    np.testing.assert_allclose(s["obs"]["state"][first], np.broadcast_to(obs[0]["state"], (int(first.sum()), 21)))
    regress = ReplayBuffer(10, 32, backbone=cfg.network.backbone, action_dim=6)
    assert regress.motion.shape == (10, 6) and not hasattr(regress, "state")


def _train_cli(tmp_path, name, steps=160):
    from hacman_drake.cli import main

    out = tmp_path / name
    argv = ["train", "--variant", "toy-planar", "--steps", str(steps), "--workers", "2", "--out", str(out),
            "--config", "cpu-small", "--ablation", name, "--in-process", "--no-progress", "--device", "cpu",
            "--set", "algo.initial_steps=60", "--set", "train.eval_every=80", "--set", "train.eval_episodes=4",
            "--set", "train.checkpoint_every=80", "--set", "train.log_every=40", "--set", "algo.batch_size=16",
            "--set", "obs.num_object_points=32", "--set", "obs.num_background_points=32"]
    assert main(argv) == 0
    return out


def _check_eval(tmp_path, out, name):
    from hacman_drake.cli import main

    ev = tmp_path / f"eval-{name}"
    assert main(["eval", "--checkpoint", str(out), "--episodes", "4", "--workers", "2", "--in-process",
                 "--device", "cpu", "--out", str(ev)]) == 0
    res = json.loads((ev / "results.json").read_text())
    assert res["episodes"] == 4 and 0.0 <= res["success_rate"] <= 1.0
    assert res["env_overrides"]["action_mode"] == ("regress" if name.startswith("regress") else "delta")
    from hacman_drake.policy.checkpoint_policy import load_greedy_policy

    policy = load_greedy_policy(out, device="cpu")
    env = ToyPushEnv(num_object_points=32, num_background_points=32, seed=5, **required_env_options(policy.cfg))
    obs, _ = env.reset(seed=5)
    action = policy.decide(obs).action
    assert env.action_space.contains({k: np.asarray(v, np.float32) for k, v in action.items()})
    env.step(action)


@pytest.mark.parametrize("name", BASELINES)
def test_baselines_train_on_the_toy_and_their_checkpoints_evaluate_and_resume(tmp_path, name):
    from hacman_drake.cli import main

    out = _train_cli(tmp_path, name)
    rows = (out / "progress.csv").read_text().splitlines()
    assert len(rows) >= 4 and (out / "checkpoints" / "latest.json").exists()
    _check_eval(tmp_path, out, name)
    assert main(["train", "--resume", "--out", str(out), "--steps", "200", "--in-process", "--no-progress",
                 "--device", "cpu"]) == 0  # resume restores the learner, its buffer layout and env options
    assert json.loads((out / "checkpoints" / "latest.json").read_text())["step"] == 200
    if not name.endswith("-state"):  # point-cloud baselines also close the loop in one Drake Simulator
        assert main(["run", "--checkpoint", str(out), "--episodes", "1", "--max-steps", "2", "--device", "cpu",
                     "--out", str(tmp_path / "run")]) == 0
        run = json.loads((tmp_path / "run" / "run_results.json").read_text())
        assert run["episodes"] == 1 and run["episodes_detail"][0]["failure"] in ("", "object_left_bin")


def test_make_policy_picks_the_learner(tiny_cfg):
    from hacman_drake.learning.continuous_policy import ContinuousPolicy
    from hacman_drake.learning.location_policy import HybridPolicy

    assert isinstance(make_policy(make_agent(tiny_cfg), tiny_cfg), HybridPolicy)
    cfg = _cfg(tiny_cfg, "regress-location")
    policy = make_policy(make_agent(cfg), cfg)
    assert isinstance(policy, ContinuousPolicy)
    acts, extra = policy.act(_toy_obs(cfg, b=2), "random", np.random.default_rng(0))
    assert set(acts[0]) == {"location", "motion"} and extra["action"].shape == (2, 6)


def test_train_help_lists_every_baseline(capsys, monkeypatch):
    from hacman_drake.cli import main

    monkeypatch.setenv("COLUMNS", "1000")  # one line per option: no hyphenated wraps
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    text = capsys.readouterr().out
    for name in BASELINES:
        assert f"| {name} " in text or f"| {name} (" in text
