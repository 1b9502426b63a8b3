"""The policy as a Drake system: closed-loop episodes inside one Simulator, with a real checkpoint."""

import numpy as np
import pytest

from hacman_drake.envs.episodes import sample_episode
from hacman_drake.envs.pose_alignment import PoseAlignmentConfig
from hacman_drake.objects.dataset import load_object_set
from hacman_drake.policy.run_loop import PolicyRunner
from hacman_drake.policy.scripted import ScriptedPolicy
from hacman_drake.scenario import Scenario


@pytest.fixture(scope="module")
def untrained_checkpoint(tmp_path_factory):
    """A freshly initialised cpu-small agent saved through the learner's own checkpoint writer."""
    import torch

    from hacman_drake.learning.checkpoint import save_checkpoint
    from hacman_drake.learning.configs import named_config
    from hacman_drake.learning.hybrid_td3 import HybridTD3

    torch.manual_seed(0)
    cfg = named_config("cpu-small")
    agent = HybridTD3(cfg, device="cpu", seed=0)
    sd = agent.state_dict()
    root = tmp_path_factory.mktemp("ckpt")
    return save_checkpoint(root, "best", 0, cfg, {"actor": sd["actor"], "critic": sd["critic"]}, {"note": "untrained"})


def _episodes(n, task="planar"):
    cfg = PoseAlignmentConfig(task=task, max_steps=2)
    sc = Scenario()
    objs = load_object_set("single-cube")
    eps = [sample_episode(objs, cfg.task, sc.bin_bounds, cfg.placement_margin, cfg.planar_goal_range, np.random.default_rng(s))
           for s in range(n)]
    return cfg, sc, eps


def test_scripted_policy_closes_the_loop_inside_the_simulator():
    cfg, sc, eps = _episodes(2)
    runner = PolicyRunner(ScriptedPolicy(), cfg, sc)
    for ep in eps:
        res = runner.run_episode(ep)
        assert res.steps >= 1 and res.executed >= 1 and res.failure == ""
        assert res.success and res.goal_distance < 0.03


def test_checkpoint_policy_system_decides_once_per_primitive(untrained_checkpoint, tmp_path):
    from hacman_drake.policy.checkpoint_policy import GreedyCheckpointPolicy
    from hacman_drake.viz.critic_map import plot_critic_map

    cfg, sc, eps = _episodes(1)
    policy = GreedyCheckpointPolicy(untrained_checkpoint, device="cpu")
    runner = PolicyRunner(policy, cfg, sc)
    res = runner.run_episode(eps[0], keep_frames=True)
    task = runner.task_for(eps[0].spec)
    root = runner._slot(eps[0].spec)[1].get_context()
    decisions = int(task.diagram.GetOutputPort("policy.decisions").Eval(root)[0])
    assert decisions == res.steps == 2  # budget: max_steps decisions, one per primitive
    cmap = res.critic_maps[0]
    obj = cmap["object_mask"] > 0.5
    assert obj.sum() >= min(16, policy.cfg.obs.num_object_points) and np.all(np.isfinite(cmap["q"][obj]))
    # greedy: the chosen point is the argmax of Q over object points
    chosen = res.observations[0]["points"][cmap["chosen"]]
    np.testing.assert_array_equal(chosen, cmap["chosen_point"])
    best = cmap["points"][obj][np.argmax(cmap["q"][obj])]
    np.testing.assert_allclose(chosen, best, atol=1e-3)
    png = plot_critic_map(cmap, res.observations[0], tmp_path / "critic.png")
    assert png.stat().st_size > 10_000


def test_missing_checkpoint_is_a_clear_error(tmp_path):
    from hacman_drake.learning.checkpoint import CheckpointError
    from hacman_drake.policy.checkpoint_policy import GreedyCheckpointPolicy

    with pytest.raises(CheckpointError):
        GreedyCheckpointPolicy(tmp_path / "nothing-here")


def test_registration_goal_flow_reports_flow_and_actual_success():
    import dataclasses as dc

    cfg, sc, eps = _episodes(1)
    runner = PolicyRunner(ScriptedPolicy(), dc.replace(cfg, goal_source="registration"), sc)
    res = runner.run_episode(eps[0])
    assert res.failure == "" and res.steps >= 1
    # Both measures are reported: flow success from the registered flow, actual from ground truth.
    # (Their agreement is measured, not asserted: Open3D's RANSAC is not bit-reproducible across
    # processes; see models/checkpoints/single-planar/REGISTRATION_EVAL.md and the benchmark.)
    assert np.isfinite(res.goal_distance) and np.isfinite(res.true_goal_distance)
    assert res.success == (res.goal_distance < cfg.success_threshold)
    assert res.true_success == (res.true_goal_distance < cfg.success_threshold)
    assert res.true_goal_distance < 0.06  # the scripted pushes did move the cube towards its goal (12 cm max)
