"""`hacman-drake run` closes the loop for the point-cloud baselines: their action modes run inside one
Simulator through the same command builder and executor as the env; state baselines are refused."""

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


def test_run_refuses_a_state_baseline_with_a_clear_error(tmp_path, capsys):
    import torch

    from hacman_drake.cli import main
    from hacman_drake.learning.agents import make_agent
    from hacman_drake.learning.checkpoint import save_checkpoint
    from hacman_drake.learning.configs import ABLATIONS, apply_overrides, named_config

    cfg = apply_overrides(named_config("cpu-small"), ABLATIONS["no-location-state"])
    torch.manual_seed(0)
    sd = make_agent(cfg).state_dict()
    folder = save_checkpoint(tmp_path, "best", 0, cfg, {"actor": sd["actor"], "critic": sd["critic"]}, {})
    assert main(["run", "--checkpoint", str(folder), "--episodes", "1", "--out", str(tmp_path / "o")]) == 2
    assert "state-input baseline" in capsys.readouterr().err
