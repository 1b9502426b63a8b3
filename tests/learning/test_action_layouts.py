"""The learner sized by the action layout: wider Actor Maps for the App. C options, one head per primitive."""

import json

import numpy as np
import pytest
import torch

from hacman_drake import cli
from hacman_drake.learning.configs import apply_overrides, sync_action
from hacman_drake.learning.hybrid_td3 import Batch, HybridTD3
from hacman_drake.learning.networks import ObsBatch


def _obs(b, n, rng, prims=1):
    pts = rng.uniform(-0.1, 0.1, (b, n, 3)).astype(np.float32)
    mask = np.zeros((b, n), np.float32)
    mask[:, : n // 2] = 1
    obs = {"points": pts, "flow": (0.05 * mask[..., None] * np.ones(3)).astype(np.float32), "object_mask": mask,
           "valid": np.ones((b, n), np.float32)}
    if prims > 1:
        pv = np.ones((b, n, prims), np.float32)
        pv[:, ::2, 1] = 0.0  # the second primitive is invalid at every other point
        obs["primitive_valid"] = pv
    return obs


@pytest.mark.parametrize("opts,width", [([], 3), (["action.motion=6d"], 6), (["action.contact=6d"], 6),
                                        (["action.contact_offset=true"], 6),
                                        (["action.motion=6d", "action.contact=6d", "action.contact_offset=true"], 12)])
def test_actor_map_width_follows_the_options_and_the_critic_trains_on_it(tiny_cfg, opts, width):
    cfg = apply_overrides(tiny_cfg, opts)
    agent = HybridTD3(cfg, "cpu", seed=0)
    rng = np.random.default_rng(0)
    o = ObsBatch.from_arrays(_obs(4, 32, rng), cfg.network, torch.device("cpu"))
    q, m = agent.point_values(o)
    assert q.shape == (4, 32) and m.shape == (4, 32, width)
    batch = Batch(o, ObsBatch.from_arrays(_obs(4, 32, rng), cfg.network, torch.device("cpu")),
                  torch.zeros(4, dtype=torch.long), torch.zeros(4, width), torch.full((4,), -1.0), torch.zeros(4, dtype=torch.bool))
    for _ in range(cfg.algo.policy_delay):
        out = agent.update(batch)
    assert np.isfinite(out["critic_loss"]) and "actor_loss" in out


def test_env_options_and_the_learner_config_set_each_other(tiny_cfg):
    cfg, env = sync_action(tiny_cfg, {"motion": "6d", "max_steps": 30})
    assert cfg.action.motion == "6d" and cfg.action.layout.motion_dim == 6 and env == {"motion": "6d", "max_steps": 30}
    cfg, env = sync_action(apply_overrides(tiny_cfg, ["action.contact_offset=true"]), {})
    assert env == {"contact_offset": True}
    cfg, env = sync_action(tiny_cfg, {})
    assert env == {}  # HACMan's default records nothing new
    with pytest.raises(ValueError, match="motion must be one of"):
        sync_action(tiny_cfg, {"motion": "9d"})


def test_cli_trains_a_drake_variant_with_env_opt_motion_6d(tmp_path, tiny_cfg):
    """`--env-opt motion=6d` on the Drake env: the learner's maps are 6 wide, the run records the
    option in its config and meta, the buffer holds 6-D motions, and eval rebuilds the same env."""
    from hacman_drake.learning.configs import load_config, save_config
    from hacman_drake.learning.replay_buffer import ReplayBuffer

    save_config(apply_overrides(tiny_cfg, ["algo.initial_steps=4", "algo.batch_size=4", "train.eval_every=1000",
                                           "train.checkpoint_every=1000"]), tmp_path / "tiny.yaml")
    out = tmp_path / "run"
    rc = cli.main(["train", "--variant", "single-planar", "--env-opt", "motion=6d", "--steps", "6", "--workers", "1",
                   "--out", str(out), "--config", str(tmp_path / "tiny.yaml"), "--in-process", "--no-progress",
                   "--device", "cpu"])
    assert rc == 0
    assert load_config(out / "config.yaml").action.motion == "6d"
    latest = out / "checkpoints" / json.loads((out / "checkpoints" / "latest.json").read_text())["path"]
    meta = json.loads((latest / "meta.json").read_text())
    assert meta["env_overrides"]["motion"] == "6d"
    buf = ReplayBuffer.load(str(latest / "buffer.npz"))
    assert buf.motion.shape[1] == 6 and len(buf) == 6 and np.abs(buf.motion[:6, 3:]).max() > 0
    rc = cli.main(["eval", "--checkpoint", str(out), "--episodes", "1", "--max-steps", "1", "--workers", "1",
                   "--in-process", "--out", str(tmp_path / "ev"), "--device", "cpu"])
    assert rc == 0
    # an env that would take other actions than the networks give is refused before any episode
    assert cli.main(["eval", "--checkpoint", str(out), "--episodes", "1", "--env-opt", "motion=3d", "--in-process",
                     "--out", str(tmp_path / "ev2"), "--device", "cpu"]) == 2
    # the Drake policy system runs it too, with an executor built for 6-D motion
    from hacman_drake.policy.checkpoint_policy import load_greedy_policy
    from hacman_drake.task.diagram import MakeTaskDiagram
    from hacman_drake.scenario import Scenario

    policy = load_greedy_policy(latest, device="cpu")
    assert MakeTaskDiagram(Scenario(), policy=policy).executor.config.motion == "6d"
    rc = cli.main(["run", "--checkpoint", str(latest), "--episodes", "1", "--max-steps", "2", "--device", "cpu",
                   "--out", str(tmp_path / "run_out")])
    assert rc == 0 and (tmp_path / "run_out" / "run_results.json").exists()


def test_regress_contact_location_takes_6d_motion(tmp_path, tiny_cfg):
    """App. C's "6D motion for Regress Contact Location": the baseline's action is location 3 +
    motion 6, the env's regress action space and command follow, and a short Drake run trains."""
    from hacman_drake.envs import action_modes as modes, make_env
    from hacman_drake.envs.spaces import ActionLayout, InvalidActionError
    from hacman_drake.learning.configs import save_config
    from hacman_drake.learning.continuous_td3 import action_dim
    from hacman_drake.learning.replay_buffer import ReplayBuffer

    cfg = apply_overrides(tiny_cfg, ["algo.contact_mode=regress", "action.motion=6d"])
    assert action_dim(cfg) == 9
    with pytest.raises(ValueError, match="one primitive"):
        apply_overrides(tiny_cfg, ["algo.contact_mode=regress", "action.contact_offset=true"])
    with pytest.raises(ValueError, match="motion=3d only"):  # No Contact Location's delta motions stay 3-D
        apply_overrides(tiny_cfg, ["algo.contact_mode=none", "action.motion=6d"])
    with pytest.raises(ValueError, match="motion=3d only"):
        make_env("single-6d", action_mode="delta", motion="6d")
    env = make_env("single-6d", seed=0, action_mode="regress", motion="6d")
    assert env.action_space["motion"].shape == (6,) and env.action_space["location"].shape == (3,)
    obs, _ = env.reset(seed=1)
    cmd = modes.command_for("regress", {"location": np.zeros(3), "motion": np.r_[np.zeros(5), 1.0]}, obs, 1,
                            ActionLayout(motion="6d"))
    assert cmd.motion.shape == (6,) and cmd.precontact_offset > 0
    with pytest.raises(InvalidActionError, match="6 finite numbers"):
        env.step({"location": np.zeros(3, np.float32), "motion": np.zeros(3, np.float32)})
    env.close()
    save_config(apply_overrides(tiny_cfg, ["algo.initial_steps=4", "algo.batch_size=4", "train.eval_every=1000"]),
                tmp_path / "tiny.yaml")
    out = tmp_path / "run"
    assert cli.main(["train", "--variant", "single-6d", "--ablation", "regress-location", "--env-opt", "motion=6d",
                     "--steps", "6", "--workers", "1", "--out", str(out), "--config", str(tmp_path / "tiny.yaml"),
                     "--in-process", "--no-progress", "--device", "cpu"]) == 0
    latest = out / "checkpoints" / json.loads((out / "checkpoints" / "latest.json").read_text())["path"]
    assert ReplayBuffer.load(str(latest / "buffer.npz")).motion.shape[1] == 9
    assert json.loads((latest / "meta.json").read_text())["env_overrides"]["motion"] == "6d"
