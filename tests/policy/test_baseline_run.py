"""`hacman-drake run` closes the loop for the point-cloud baselines: their action modes run inside one
Simulator through the same command builder and executor as the env; state baselines observe the
poses through PoseState, as the env builds their "state"."""

import dataclasses as dc

import numpy as np
import pytest

from hacman_drake.envs.pose_alignment import PoseAlignmentConfig
from hacman_drake.objects.dataset import load_object_set
from hacman_drake.policy.decision import Decision
from hacman_drake.policy.run_loop import PolicyRunner
from hacman_drake.scenario import Scenario
from hacman_drake.task.episodes import sample_episode


class FixedPolicy:
    """Always the same action, in a baseline's action mode (as ContinuousPolicy.mode)."""

    def __init__(self, mode: str, action: dict):
        self.mode, self.action, self.seen = mode, action, []

    def decide(self, obs):
        self.seen.append(obs)
        return Decision(dict(self.action), None)


def _episode(seed=0):
    cfg = PoseAlignmentConfig(task="planar", max_steps=1)
    sc = Scenario()
    ep = sample_episode(load_object_set("single-cube"), cfg.task, sc.bin_bounds, cfg.placement_margin,
                        cfg.planar_goal_range, np.random.default_rng(seed))
    return cfg, sc, ep


def test_closed_loop_delta_starts_above_the_object_and_moves_the_gripper_plus_x():
    cfg, sc, ep = _episode()
    policy = FixedPolicy("delta", {"motion": np.array([1.0, 0.0, 0.0], np.float32)})
    runner = PolicyRunner(policy, dc.replace(cfg, action_mode="delta"), sc)
    res = runner.run_episode(ep)
    assert res.steps == 1 and res.executed == 1 and res.failure == ""
    world = runner.world_for(ep.spec)
    X_WO = world.object_pose()
    g = world.gripper_pose()
    # it started above the object (x, y of the cube) and ended 6 cm (3 x 2 cm) along +x, at the same height
    assert g[0] - X_WO[0, 3] == pytest.approx(0.06, abs=0.01)
    assert abs(g[1] - X_WO[1, 3]) < 0.01 and g[2] > X_WO[2, 3] + 0.05


def test_closed_loop_regress_pushes_the_box_face_it_names():
    cfg, sc, ep = _episode()
    policy = FixedPolicy("regress", {"location": np.array([-1.0, 0.0, 0.0], np.float32),
                                     "motion": np.array([1.0, 0.0, 0.0], np.float32)})
    runner = PolicyRunner(policy, cfg, sc)
    x0 = ep.X_WO0[0, 3]
    res = runner.run_episode(ep)
    assert res.steps == 1 and res.executed == 1
    assert runner.world_for(ep.spec).object_pose()[0, 3] - x0 > 0.005


class StatePolicy(FixedPolicy):
    """A FixedPolicy that observes poses, as a state baseline's ContinuousPolicy does."""

    observes_state = True

    @property
    def state_size(self):
        from hacman_drake.envs.action_modes import state_dim

        return state_dim(self.mode)


def test_pose_state_is_the_envs_state_vector():
    from pydrake.math import RigidTransform, RollPitchYaw
    from pydrake.systems.framework import DiagramBuilder

    from hacman_drake.envs.action_modes import pose6_to_matrix, state_vector
    from hacman_drake.policy.state_input import PoseState

    system = PoseState(object_body_index=1, with_gripper=True)
    ctx = system.CreateDefaultContext()
    X_WO = RigidTransform(RollPitchYaw(0.3, -0.2, 1.0), [0.1, -0.05, 0.03])
    X_WG = RigidTransform(RollPitchYaw(0.0, 1.2, 0.0), [-0.1, 0.02, 0.04])
    q6 = np.array([0.05, 0.0, 0.2, 0.1, 0.2, -0.3])
    system.GetInputPort("body_poses").FixValue(ctx, [RigidTransform(), X_WO])
    system.GetInputPort("goal_pose").FixValue(ctx, X_WG)
    system.GetInputPort("gripper.state").FixValue(ctx, np.r_[q6, np.zeros(6)])
    got = system.GetOutputPort("state").Eval(ctx)
    want = state_vector(X_WO.GetAsMatrix4(), X_WG.GetAsMatrix4(), pose6_to_matrix(q6))
    assert got.shape == (21,)
    np.testing.assert_allclose(got, want, atol=1e-6)


@pytest.mark.parametrize("mode", ["regress", "delta"])
def test_closed_loop_state_policy_sees_the_object_goal_and_gripper_poses(mode):
    from hacman_drake.envs.action_modes import pose7

    cfg, sc, ep = _episode()
    action = {"motion": np.array([1.0, 0.0, 0.0], np.float32)}
    if mode == "regress":
        action["location"] = np.array([-1.0, 0.0, 0.0], np.float32)
    policy = StatePolicy(mode, action)
    runner = PolicyRunner(policy, dc.replace(cfg, action_mode=mode), sc)
    res = runner.run_episode(ep)
    assert res.steps == 1 and res.executed == 1 and res.failure == ""
    (seen,) = policy.seen
    state = seen["state"]
    assert state.dtype == np.float32 and state.shape == ((21,) if mode == "delta" else (14,))
    # the object at rest where the episode put it (it settles on reset: mm, a small turn), the goal exactly
    np.testing.assert_allclose(state[:3], ep.X_WO0[:3, 3], atol=0.005)
    assert abs(np.dot(state[3:7], pose7(ep.X_WO0)[3:])) > 0.99
    np.testing.assert_allclose(state[7:14], pose7(ep.X_WG), atol=1e-6)
    if mode == "delta":  # the gripper where delta mode starts it: above the object
        assert np.linalg.norm(state[14:16] - ep.X_WO0[:2, 3]) < 0.01 and state[16] > ep.X_WO0[2, 3] + 0.05


def _state_checkpoint(tmp_path):
    import torch

    from hacman_drake.learning.agents import make_agent
    from hacman_drake.learning.checkpoint import save_checkpoint
    from hacman_drake.learning.configs import ABLATIONS, apply_overrides, named_config

    cfg = apply_overrides(named_config("cpu-small"), ABLATIONS["regress-location-state"])
    torch.manual_seed(0)
    sd = make_agent(cfg).state_dict()
    return save_checkpoint(tmp_path, "best", 0, cfg, {"actor": sd["actor"], "critic": sd["critic"]}, {})


def test_run_closes_the_loop_for_a_state_baseline_checkpoint(tmp_path):
    import json

    from hacman_drake.cli import main

    folder = _state_checkpoint(tmp_path)
    out = tmp_path / "o"
    assert main(["run", "--checkpoint", str(folder), "--episodes", "1", "--max-steps", "2", "--out", str(out)]) == 0
    (result,) = json.loads((out / "run_results.json").read_text())["episodes_detail"]
    assert result["failure"] in ("", "object_left_bin") and result["length"] >= 1


def test_run_refuses_a_state_baseline_without_goal_poses(tmp_path, capsys):
    from hacman_drake.cli import main

    folder = _state_checkpoint(tmp_path)
    argv = ["run", "--checkpoint", str(folder), "--episodes", "1", "--goal-source", "registration",
            "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    assert "--goal-source ground_truth" in capsys.readouterr().err
