import numpy as np

from hacman_drake.control.primitive import Phase, PrimitiveCommand
from hacman_drake.control.driver import run_primitive


def test_gripper_tracks_commanded_pose_in_free_space(task_sim):
    task_sim.reset()
    target = np.array([0.1, -0.05, 0.45, 0.1, -0.1, 0.5])
    ex = task_sim.task.executor
    ex_ctx = ex.GetMyMutableContextFromRoot(task_sim.root)
    # Hold a desired state directly on the executor's state output (the controller's command).
    ex_ctx.get_mutable_discrete_state(0).SetFromVector(np.r_[target, np.zeros(6)])
    ex_ctx.get_mutable_discrete_state(1).SetAtIndex(0, float(Phase.HOME_REQUEST))  # parked: no updates
    task_sim.simulator.AdvanceTo(task_sim.root.get_time() + 2.0)
    q = task_sim.plant.GetPositions(task_sim.plant_context, task_sim.task.station.gripper)
    assert np.linalg.norm(q[:3] - target[:3]) < 2e-3
    assert np.max(np.abs(q[3:] - target[3:])) < np.radians(1.0)


def test_push_along_x_moves_cube_along_x(task_sim):
    task_sim.reset()
    x0 = task_sim.object_pose().translation()
    cmd = PrimitiveCommand(101, np.array([-0.03, 0.0, 0.03]), np.array([-1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    out = run_primitive(task_sim.world, cmd)
    assert out.executed
    dx = task_sim.object_pose().translation() - x0
    # Commanded 3 x 2 cm after contact; the fingertip reaches ~1 cm into the face on approach.
    assert 0.05 < dx[0] < 0.08, dx
    assert abs(dx[1]) < 5e-3 and abs(dx[2]) < 3e-3
    assert task_sim.task.executor.phase(task_sim.task.executor.GetMyContextFromRoot(task_sim.root)) == Phase.IDLE


def test_precontact_in_collision_is_not_executed(task_sim):
    task_sim.reset()
    x0 = task_sim.object_pose().translation()
    # Contact on the cube's bottom edge with the normal into the table: pre-contact is below the table.
    cmd = PrimitiveCommand(102, np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0]))
    out = run_primitive(task_sim.world, cmd)
    assert not out.executed and "collision" in out.reason
    assert np.linalg.norm(task_sim.object_pose().translation() - x0) < 1e-3
    q = task_sim.plant.GetPositions(task_sim.plant_context, task_sim.task.station.gripper)
    np.testing.assert_allclose(q, task_sim.task.station.scenario.gripper_home, atol=1e-9)


def test_move_mode_travels_through_free_space_without_a_driver():
    """Hardware-style primitive: no teleports, the executor moves up, over and down by itself."""
    from pydrake.math import RigidTransform

    from hacman_drake.control.primitive import PrimitiveConfig
    from hacman_drake.scenario import Scenario
    from hacman_drake.task.diagram import MakeTaskDiagram
    from hacman_drake.task.drake_world import DrakeTaskWorld

    cfg = PrimitiveConfig(precontact_mode="move", transit_duration=1.5)
    task = MakeTaskDiagram(Scenario(), primitive=cfg)
    world = DrakeTaskWorld(task)
    sim, root = world.simulator, world.root
    plant = task.station.plant
    pc = plant.GetMyMutableContextFromRoot(root)
    plant.SetFreeBodyPose(pc, task.station.object_body, RigidTransform([0.0, 0.0, 0.03]))
    world.set_gripper(np.asarray(task.station.scenario.gripper_home))
    cmd = PrimitiveCommand(1, np.array([-0.03, 0.0, 0.03]), np.array([-1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    world.command(cmd)
    sim.AdvanceTo(cfg.max_duration + 2 * cfg.transit_duration + 0.2)
    ex_ctx = task.executor.GetMyContextFromRoot(root)
    assert task.executor.phase(ex_ctx) == Phase.IDLE
    dx = plant.GetFreeBodyPose(pc, task.station.object_body).translation()[0]
    assert 0.04 < dx < 0.08, dx
    q = plant.GetPositions(pc, task.station.gripper)
    assert np.linalg.norm(q[:3] - np.asarray(task.station.scenario.gripper_home[:3])) < 0.02
