"""The policy as a Drake system: closed-loop episodes inside one Simulator, with a real checkpoint."""

import dataclasses as dc

import numpy as np
import pytest

from hacman_drake.task.episodes import sample_episode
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
        # planar pushes slide the cube: one tilt per decision, each a few degrees at most
        assert len(res.tilt_deg) == res.steps and res.max_tilt_deg < 10.0


def test_tilt_counts_turning_over_not_spinning():
    """run's tilt is poses.turn_over_deg: a tip onto a side face is 90 deg; a spin about the vertical
    is 0, also for a cube already lying on its side (its own z axis then sweeps the table)."""
    from pydrake.math import RollPitchYaw, RotationMatrix

    from hacman_drake.poses import turn_over_deg

    R = lambda r, p, y: RotationMatrix(RollPitchYaw(r, p, y)).matrix()  # noqa: E731
    assert turn_over_deg(np.eye(3), R(0.0, np.pi / 2, 0.3)) == pytest.approx(90.0, abs=1e-6)
    assert turn_over_deg(np.eye(3), R(0.0, 0.0, 2.0)) == pytest.approx(0.0, abs=1e-6)
    on_side = R(np.pi / 2, 0.0, 0.0)
    assert turn_over_deg(on_side, R(0.0, 0.0, 1.2) @ on_side) == pytest.approx(0.0, abs=1e-6)


def test_checkpoint_policy_system_decides_once_per_primitive(untrained_checkpoint, tmp_path):
    from hacman_drake.policy.checkpoint_policy import load_greedy_policy
    from hacman_drake.viz.critic_map import plot_critic_map

    cfg, sc, eps = _episodes(1)
    policy = load_greedy_policy(untrained_checkpoint, device="cpu")
    runner = PolicyRunner(policy, cfg, sc)
    res = runner.run_episode(eps[0], keep_frames=True)
    world = runner.world_for(eps[0].spec)
    decisions = int(world.task.diagram.GetOutputPort("policy.decisions").Eval(world.root)[0])
    assert decisions == res.steps == 2  # budget: max_steps decisions, one per primitive
    cmap = res.critic_maps[0]
    obj = cmap.object_mask_k > 0.5
    assert obj.sum() >= min(16, policy.cfg.obs.num_object_points) and np.all(np.isfinite(cmap.q_k[obj]))
    # the critic map carries the learner's index of the chosen point and its env index
    np.testing.assert_array_equal(cmap.observation["points"][cmap.chosen_env_index], cmap.chosen_point)
    # greedy: the chosen point is the argmax of Q over object points
    assert cmap.q_k[cmap.chosen] == cmap.q_k[obj].max()
    png = plot_critic_map(cmap, tmp_path / "critic.png")
    assert png.stat().st_size > 10_000


def test_eval_and_run_choose_the_same_action_on_the_same_observation(untrained_checkpoint):
    """One greedy policy: `eval`'s batched act(greedy) and the Drake system's decide agree."""
    from hacman_drake.envs import make_env
    from hacman_drake.policy.checkpoint_policy import load_greedy_policy

    env = make_env("single-6d", seed=3)
    obs, _ = env.reset()
    env.close()
    run_policy = load_greedy_policy(untrained_checkpoint, device="cpu", seed=7)
    eval_policy = load_greedy_policy(untrained_checkpoint, device="cpu")
    rng = np.random.default_rng(7)  # the same subsampling stream decide() draws from
    (eval_action,), _ = eval_policy.act(eval_policy.observe([obs], rng), "greedy", rng)
    decision = run_policy.decide(obs)
    assert decision.action["point"] == eval_action["point"]
    np.testing.assert_array_equal(decision.action["motion"], eval_action["motion"])
    assert obs["object_mask"][decision.action["point"]] == 1.0


def test_missing_checkpoint_is_a_clear_error(tmp_path):
    from hacman_drake.learning.checkpoint import CheckpointError
    from hacman_drake.policy.checkpoint_policy import load_greedy_policy

    with pytest.raises(CheckpointError):
        load_greedy_policy(tmp_path / "nothing-here")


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


def test_a_two_primitive_6d_motion_checkpoint_runs_as_a_drake_system(tmp_path):
    """The Drake policy system follows the checkpoint's action layout: it adds each primitive's
    precondition to the observation, the command names a valid primitive, and the executor is
    built for 6-D motion."""
    import dataclasses as dc

    import torch

    from hacman_drake.learning.checkpoint import save_checkpoint
    from hacman_drake.learning.configs import apply_overrides, named_config
    from hacman_drake.learning.hybrid_td3 import HybridTD3
    from hacman_drake.policy.checkpoint_policy import load_greedy_policy

    torch.manual_seed(0)
    cfg = apply_overrides(named_config("cpu-small"), ["action.primitives=[push, poke]", "action.motion=6d"])
    sd = HybridTD3(cfg, device="cpu", seed=0).state_dict()
    folder = save_checkpoint(tmp_path, "best", 0, cfg, {"actor": sd["actor"], "critic": sd["critic"]}, {})
    policy = load_greedy_policy(folder, device="cpu")
    env_cfg, sc, eps = _episodes(1)
    env_cfg = dc.replace(env_cfg, primitives=("push", "poke"), motion="6d")
    runner = PolicyRunner(policy, env_cfg, sc)
    res = runner.run_episode(eps[0], keep_frames=True)
    world = runner.world_for(eps[0].spec)
    assert world.task.executor.config.motion == "6d" and [p.name for p in world.task.executor.library] == ["push", "poke"]
    assert res.steps == 2 and np.all(np.isfinite(res.critic_maps[0].q_k[res.critic_maps[0].object_mask_k > 0.5]))
    obs = res.critic_maps[0].observation  # what the system handed the policy: with the preconditions
    assert obs["primitive_valid"].shape == (len(obs["points"]), 2)
    action = policy.decide(obs).action
    assert obs["primitive_valid"][action["point"], action["primitive"]] > 0.5 and action["motion"].shape == (6,)


def test_an_episode_runs_the_same_alone_and_after_others(untrained_checkpoint):
    """`run`'s episode k depends on its seed alone: the policy's subsampling is reseeded by the
    episode, so it plays out the same whether it comes first or after another episode."""
    from hacman_drake.policy.checkpoint_policy import load_greedy_policy

    cfg, sc, eps = _episodes(2)
    alone = PolicyRunner(load_greedy_policy(untrained_checkpoint, device="cpu"), cfg, sc).run_episode(eps[1])
    runner = PolicyRunner(load_greedy_policy(untrained_checkpoint, device="cpu"), cfg, sc)
    runner.run_episode(eps[0])
    second = runner.run_episode(eps[1])
    assert second.steps == alone.steps
    np.testing.assert_allclose([c.chosen_point for c in second.critic_maps],
                               [c.chosen_point for c in alone.critic_maps], atol=1e-9)
    assert second.goal_distance == pytest.approx(alone.goal_distance, abs=1e-3)


def test_run_takes_a_checkpoint_at_a_denser_observation(untrained_checkpoint, capsys):
    """`run --set obs.num_object_points=N` scores N object points per decision with the same
    weights (a denser critic map); keys that would change the networks are refused."""
    from hacman_drake.cli import main
    from hacman_drake.policy.checkpoint_policy import load_greedy_policy

    policy = load_greedy_policy(untrained_checkpoint, device="cpu", observation=["obs.num_object_points=96"])
    assert policy.obs_cfg.num_object_points == 96
    cfg, sc, eps = _episodes(1)
    res = PolicyRunner(policy, dc.replace(cfg, max_steps=1), sc).run_episode(eps[0])
    assert (res.critic_maps[0].object_mask_k > 0.5).sum() > 32  # cpu-small trains on 32
    assert main(["run", "--checkpoint", str(untrained_checkpoint), "--set", "network.backbone.sa1_mlp=[8]",
                 "--episodes", "1"]) == 2
    assert "only the observation" in capsys.readouterr().err
