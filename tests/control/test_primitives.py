"""The primitive library interface: push as one implementation, plans as the executor runs them."""

import numpy as np
import pytest

from hacman_drake.control.driver import run_primitive
from hacman_drake.control.primitive import Phase, PrimitiveCommand, PrimitiveConfig, PrimitiveExecutor
from hacman_drake.control.primitives import PRIMITIVES, Primitive, PrimitivePlan, PushPrimitive, Segment, make_library


def test_default_library_is_hacmans_push():
    (push,) = make_library(PrimitiveConfig())
    assert isinstance(push, PushPrimitive) and push.name == "push" and push.param_dim == 3
    assert push.is_valid(np.zeros((4, 3)), np.tile([0.0, 0.0, 1.0], (4, 1))).all()


def test_push_plan_is_the_papers_contact_then_push():
    """Pre-contact 2 cm out along the normal, approach, a * 2 cm three times, retreat; fingers
    down, turned so their narrow side faces a sideways normal."""
    cfg = PrimitiveConfig()
    push = PushPrimitive(cfg)
    c, n, a = np.array([0.1, -0.02, 0.03]), np.array([0.0, -1.0, 0.0]), np.array([0.5, 1.0, -0.2])
    plan = push.plan(c, n, a)
    yaw = np.arctan2(-1.0, 0.0)
    np.testing.assert_array_equal(plan.precontact, np.r_[c + 0.02 * n, 0.0, 0.0, yaw])
    phases = [s.phase for s in plan.segments]
    assert phases == [Phase.APPROACH] + [Phase.PUSH] * cfg.action_repeat + [Phase.RETREAT]
    np.testing.assert_array_equal(plan.segments[0].end, np.r_[c, 0.0, 0.0, yaw])
    np.testing.assert_allclose(plan.segments[-2].end[:3], c + 3 * 0.02 * a, atol=1e-15)
    assert all(np.array_equal(s.start[3:], [0.0, 0.0, yaw]) for s in plan.segments)
    assert plan.segments[-1].end[2] > plan.segments[-1].start[2]  # retreat goes up


class _Hover(Primitive):
    """A test primitive through the public interface only: hover 3 cm above the point and stay."""

    name = "hover"
    param_dim = 0
    max_segments = 1

    def plan(self, contact_W, normal_W, params):
        up = np.r_[contact_W + [0.0, 0.0, 0.05], 0.0, 0.0, 0.0]
        end = np.r_[contact_W + [0.0, 0.0, 0.03], 0.0, 0.0, 0.0]
        return PrimitivePlan(up, (Segment(Phase.PUSH, up, end, 0.3),))


def test_a_new_primitive_runs_through_the_executor_and_driver():
    """The executor runs any library entry: the gripper ends the segment where the plan says."""
    from hacman_drake.scenario import Scenario
    from hacman_drake.task.diagram import MakeTaskDiagram
    from hacman_drake.task.drake_world import DrakeTaskWorld

    task = MakeTaskDiagram(Scenario(), library=[_Hover(PrimitiveConfig())])
    world = DrakeTaskWorld(task)
    assert [p.name for p in task.executor.library] == ["hover"]
    X = np.eye(4)
    X[:3, 3] = (0.1, 0.1, 0.03)
    from hacman_drake.task.world import reset_episode

    reset_episode(world, X, 0, Scenario().gripper_home, 0.1)
    seen = []
    real = world.set_gripper
    world.set_gripper = lambda pose6: (seen.append(np.array(pose6)), real(pose6))[1]
    out = run_primitive(world, PrimitiveCommand(1, np.array([-0.1, 0.0, 0.05]), np.array([0.0, 0.0, 1.0]), np.zeros(0)))
    assert out.executed
    np.testing.assert_allclose(seen[0], [-0.1, 0.0, 0.10, 0, 0, 0])  # the plan's pre-contact pose
    np.testing.assert_allclose(seen[1], Scenario().gripper_home)  # then home after the plan


def test_a_command_naming_a_missing_primitive_or_too_few_params_is_refused(task_sim):
    task_sim.reset()
    with pytest.raises(ValueError, match="names primitive 3"):
        run_primitive(task_sim.world, PrimitiveCommand(8, np.zeros(3), np.array([1.0, 0, 0]), np.zeros(3), primitive=3))
    task_sim.reset()
    with pytest.raises(ValueError, match="needs 3 parameters"):
        run_primitive(task_sim.world, PrimitiveCommand(9, np.zeros(3), np.array([1.0, 0, 0]), np.zeros(2)))


@pytest.fixture(scope="module")
def sim_two():
    from tests.conftest import TaskSim

    return TaskSim(primitive=PrimitiveConfig(primitives=("push", "poke")))


def test_poke_strikes_along_the_inward_normal_harder_with_strength(sim_two):
    """A poke on the cube's -x face moves it along +x, further the stronger the strike."""
    moved = []
    for strength in (-1.0, 1.0):
        sim_two.reset()
        x0 = sim_two.object_pose().translation()
        out = run_primitive(sim_two.world, PrimitiveCommand(1, np.array([-0.03, 0.0, 0.03]), np.array([-1.0, 0.0, 0.0]),
                                                            np.array([strength]), primitive=1))
        assert out.executed
        d = sim_two.object_pose().translation() - x0
        assert abs(d[1]) < 3e-3 and abs(d[2]) < 3e-3
        moved.append(d[0])
    assert 0.005 < moved[0] < moved[1] - 0.015, moved  # strike depth 1.5 cm vs 4.5 cm past the face


def test_poke_precondition_skips_a_top_face_strike(sim_two):
    (_, poke) = sim_two.task.executor.library
    assert list(poke.is_valid(np.zeros((3, 3)), np.array([[0, 0, 1.0], [1.0, 0, 0], [0.6, 0, 0.8]]))) == [False, True, False]
    sim_two.reset()
    x0 = sim_two.object_pose().translation()
    out = run_primitive(sim_two.world, PrimitiveCommand(2, np.array([0.0, 0.0, 0.06]), np.array([0.0, 0.0, 1.0]),
                                                        np.array([0.0]), primitive=1))
    assert not out.executed and "precondition" in out.reason
    assert np.linalg.norm(sim_two.object_pose().translation() - x0) < 1e-3


def test_env_with_two_primitives_reports_their_preconditions_and_runs_a_poke():
    from hacman_drake.envs import make_env
    from hacman_drake.envs.spaces import InvalidActionError

    env = make_env("single-planar", seed=0, primitives=["push", "poke"])
    assert env.action_space["primitive"].n == 2 and env.action_space["motion"].shape == (3,)
    obs, _ = env.reset(seed=3)
    pv = obs["primitive_valid"]
    obj = obs["object_mask"] > 0.5
    assert pv[obj, 0].all() and not pv[~obj].any()
    np.testing.assert_array_equal(pv[obj, 1] > 0.5, np.abs(obs["normals"][obj, 2]) < 0.5)
    with pytest.raises(InvalidActionError, match="primitive"):
        env.step({"point": int(np.flatnonzero(obj)[0]), "motion": np.zeros(3, np.float32)})
    cand = np.flatnonzero(pv[:, 1] > 0.5)  # a side point at mid-height (low rows put the palm on the table)
    side = int(cand[np.argmin(np.abs(obs["points"][cand, 2] - obs["points"][obj, 2].mean()))])
    x0 = env.object_pose()[:3, 3]
    obs, _, _, _, info = env.step({"point": side, "motion": np.ones(3, np.float32), "primitive": 1})
    assert info["action_executed"] and np.linalg.norm(env.object_pose()[:3, 3] - x0) > 0.01
    env.close()


def test_gripper_joint_angles_round_trip_and_stay_continuous():
    """ZYX orientations -> the gripper's serial roll-pitch-yaw joints and back, at random and at the
    paper's limits (y, x = +-pi/2: gimbal lock), with yaw unwrapped next to the previous waypoint."""
    from hacman_drake.poses import gimbal_to_matrix, matrix_to_gimbal, zyx_to_matrix

    rng = np.random.default_rng(0)
    lim = np.array([np.pi, np.pi / 2, np.pi / 2])
    for zyx in [*rng.uniform(-1, 1, (200, 3)) * lim, *(np.array(c) * lim for c in ([1, 1, 1], [-1, 1, 0], [0, -1, 1]))]:
        R = zyx_to_matrix(zyx)
        np.testing.assert_allclose(gimbal_to_matrix(matrix_to_gimbal(R)), R, atol=1e-9)
    near = np.array([0.0, 0.0, 3.1])
    q = matrix_to_gimbal(zyx_to_matrix([-3.1, 0.0, 0.0]), near=near)  # yaw -3.1 is 0.08 rad from 3.1
    assert abs(q[2] - (2 * np.pi - 3.1)) < 1e-9


def test_6d_motion_plan_rotates_by_the_delta_each_repeat_about_the_fingertip():
    from hacman_drake.poses import gimbal_to_matrix, zyx_to_matrix

    cfg = PrimitiveConfig(motion="6d", contact="6d")
    push = PushPrimitive(cfg)
    assert push.param_dim == 9
    params = np.array([0.2, 0.0, -0.5, 0.3, -0.6, 0.9, 0.1, 0.4, -0.2])
    c = np.array([0.05, 0.0, 0.04])
    plan = push.plan(c, np.array([0.0, 0.0, 1.0]), params)
    R0 = zyx_to_matrix(np.array([np.pi, np.pi / 2, np.pi / 2]) * params[6:9])
    np.testing.assert_allclose(gimbal_to_matrix(plan.precontact[3:]), R0, atol=1e-9)
    dR = zyx_to_matrix(cfg.rotation_scale * params[3:6])
    pushes = [s for s in plan.segments if s.phase == Phase.PUSH]
    for k, seg in enumerate(pushes):
        np.testing.assert_allclose(gimbal_to_matrix(seg.end[3:]), np.linalg.matrix_power(dR, k + 1) @ R0, atol=1e-9)
        np.testing.assert_allclose(seg.end[:3], c + (k + 1) * cfg.action_scale * params[:3], atol=1e-12)
