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
