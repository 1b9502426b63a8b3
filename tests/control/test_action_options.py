"""The push's action-space options (paper App. C), asserted on the physics: 6-D motion, 6-D contact, contact offset."""

import numpy as np
import pytest

from hacman_drake.control import driver
from hacman_drake.control.primitive import Phase, PrimitiveCommand, PrimitiveConfig
from hacman_drake.poses import gimbal_to_matrix, zyx_to_matrix
from tests.conftest import TaskSim


def _gripper_q(world) -> np.ndarray:
    station = world.task.station
    return station.plant.GetPositions(station.plant.GetMyContextFromRoot(world.root), station.gripper).copy()


def _recording(world, act):
    """Run act() with every driver advance recorded as (executor phase after it, gripper joints)."""
    rec, real = [], world.advance_to

    def advance(t):
        real(t)
        rec.append((world.executor.phase(world.executor_context()), _gripper_q(world)))

    world.advance_to = advance
    try:
        out = act()
    finally:
        world.advance_to = real
    return out, rec


def _at_contact(rec) -> np.ndarray:
    """Gripper joints when the approach has ended (the first push segment starts)."""
    return next(q for phase, q in rec if phase == Phase.PUSH)


def _angle_deg(R: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0))))


@pytest.fixture(scope="module")
def sim_6d_motion() -> TaskSim:
    return TaskSim(primitive=PrimitiveConfig(motion="6d"))


@pytest.fixture(scope="module")
def sim_6d_contact() -> TaskSim:
    return TaskSim(primitive=PrimitiveConfig(contact="6d"))


def test_commanded_roll_during_a_push_rotates_the_gripper_by_that_angle(sim_6d_motion):
    """Push the cube along +x while rolling about x: 3 repeats x 0.25 rad = 43 deg, reached within 6 deg."""
    sim = sim_6d_motion
    sim.reset()
    x0 = sim.object_pose().translation()
    params = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 1.0])  # translation | ZYX delta (z, y, x): roll only
    cmd = PrimitiveCommand(1, np.array([-0.03, 0.0, 0.03]), np.array([-1.0, 0.0, 0.0]), params)
    out, rec = _recording(sim.world, lambda: driver.run_primitive(sim.world, cmd))
    assert out.executed
    q_contact = _at_contact(rec)
    q_end = next(q for phase, q in rec if phase == Phase.RETREAT)  # the last repeat has ended
    R_rel = gimbal_to_matrix(q_end[3:]) @ gimbal_to_matrix(q_contact[3:]).T  # world-frame rotation
    roll = 3 * PrimitiveConfig().rotation_scale
    assert abs(_angle_deg(R_rel) - np.degrees(roll)) < 6.0
    assert _angle_deg(R_rel @ zyx_to_matrix([0.0, 0.0, roll]).T) < 6.0  # and about x
    assert sim.object_pose().translation()[0] - x0[0] > 0.01  # it pushed while rolling


def test_3d_motion_keeps_the_orientation():
    sim = TaskSim()
    sim.reset()
    cmd = PrimitiveCommand(1, np.array([-0.03, 0.0, 0.03]), np.array([-1.0, 0.0, 0.0]), np.array([0.5, 0.0, 0.0]))
    out, rec = _recording(sim.world, lambda: driver.run_primitive(sim.world, cmd))
    q_end = next(q for phase, q in rec if phase == Phase.RETREAT)
    assert _angle_deg(gimbal_to_matrix(q_end[3:]) @ gimbal_to_matrix(_at_contact(rec)[3:]).T) < 3.0


def test_6d_contact_reaches_its_orientation(sim_6d_contact):
    """Contact on the cube's -x face with the hand pitched 72 deg away from the cube (ZYX y = -0.8 pi/2)."""
    sim = sim_6d_contact
    sim.reset()
    zyx = np.array([0.0, -0.8, 0.0])
    cmd = PrimitiveCommand(1, np.array([-0.03, 0.0, 0.03]), np.array([-1.0, 0.0, 0.0]), np.r_[np.zeros(3), zyx])
    out, rec = _recording(sim.world, lambda: driver.run_primitive(sim.world, cmd))
    assert out.executed
    q = _at_contact(rec)
    target = zyx_to_matrix(np.array([np.pi, np.pi / 2, np.pi / 2]) * zyx)
    assert _angle_deg(gimbal_to_matrix(q[3:]) @ target.T) < 2.0
    assert np.linalg.norm(q[:3] - [-0.03, 0.0, 0.03]) < 5e-3


def test_6d_contact_precontact_check_uses_the_orientation(sim_6d_contact):
    """The same contact with the hand pitched towards the cube puts the palm inside it: skipped."""
    sim = sim_6d_contact
    sim.reset()
    cmd = PrimitiveCommand(2, np.array([-0.03, 0.0, 0.03]), np.array([-1.0, 0.0, 0.0]), np.r_[np.zeros(3), 0.0, 0.8, 0.0])
    out = driver.run_primitive(sim.world, cmd)
    assert not out.executed and "collision" in out.reason


def _top_centre_point(obs) -> int:
    obj = np.flatnonzero(obs["object_mask"] > 0.5)
    top = obj[obs["normals"][obj, 2] > 0.95]
    centre = obs["points"][obj].mean(0)
    return int(top[np.argmin(np.linalg.norm(obs["points"][top, :2] - centre[:2], axis=1))])


def test_contact_offset_moves_the_actual_contact_by_the_expected_amount():
    """Offset (0.6, -0.4, 0) on the top face's centre: the fingertip lands 0.6 and -0.4 half-extents away."""
    from hacman_drake.envs import make_env
    from hacman_drake.envs.action_modes import object_bbox

    landed = {}
    for offset in (False, True):
        env = make_env("single-planar", seed=0, contact_offset=offset)
        obs, _ = env.reset(seed=3)
        i = _top_centre_point(obs)
        m = np.zeros(env.action_space["motion"].shape, np.float32)
        if offset:
            m[3:] = [0.6, -0.4, 0.0]
        out, rec = _recording(env.backend.world, lambda: env.step({"point": i, "motion": m}))
        assert out[4]["action_executed"]
        landed[offset] = _at_contact(rec)[:3] - obs["points"][i]
        half = object_bbox(obs["points"], obs["object_mask"], obs["valid"])[1]
        env.close()
    assert np.linalg.norm(landed[False][:2]) < 1e-3
    np.testing.assert_allclose(landed[True][:2], [0.6 * half[0], -0.4 * half[1]], atol=2e-3)
    assert abs(landed[True][2] - landed[False][2]) < 2e-3  # still on the top face


def test_env_options_grow_the_action_space_and_combine():
    from hacman_drake.envs import make_env

    def width(**opts):
        env = make_env("single-planar", **opts)
        w = env.action_space["motion"].shape
        env.close()
        return w

    assert width() == (3,)
    assert width(motion="6d") == (6,)
    assert width(contact="6d") == (6,)
    assert width(contact_offset=True) == (6,)
    assert width(motion="6d", contact="6d", contact_offset=True) == (12,)
    with pytest.raises(ValueError, match="motion must be one of"):
        make_env("single-planar", motion="7d")
