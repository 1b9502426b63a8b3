"""The baselines' env action modes on the Drake station (and the MuJoCo twin): delta motions move the
gripper by what they command, regress actions approach from the top, the state observation is the poses."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from hacman_drake.envs import make_env
from hacman_drake.envs.action_modes import pose6_to_matrix, pose7
from hacman_drake.envs.spaces import InvalidActionError


@pytest.fixture(scope="module")
def delta_env():
    e = make_env("single-planar", seed=0, action_mode="delta", ee_distance_weight=1.0, state_obs=True)
    yield e
    e.close()


def test_delta_env_passes_gymnasium_checker(delta_env):
    check_env(delta_env, skip_render_check=True)


def test_delta_starts_above_the_object_and_a_plus_x_delta_moves_the_gripper_plus_x(delta_env):
    obs, _ = delta_env.reset(seed=3)
    g0, X_WO = delta_env.backend.gripper_pose(), delta_env.object_pose()
    top = obs["points"][obs["object_mask"] > 0.5][:, 2].max()
    assert np.linalg.norm(g0[:2] - X_WO[:2, 3]) < 0.01  # right above the object ...
    assert g0[2] > top + 0.02  # ... and clear of it
    scale = delta_env.config.primitive.action_scale * delta_env.config.primitive.action_repeat  # 3 x 2 cm
    for axis in (0, 1):
        motion = np.zeros(3, np.float32)
        motion[axis] = 1.0
        before = delta_env.backend.gripper_pose()
        _, _, _, _, info = delta_env.step({"motion": motion})
        moved = delta_env.backend.gripper_pose()[:3] - before[:3]
        assert info["action_executed"]
        assert moved[axis] == pytest.approx(scale, abs=0.005)  # free-space motion: the commanded 6 cm
        assert np.abs(np.delete(moved, axis)).max() < 0.003
    # no pre-contact, no home: the gripper stays where the motion ended (the next starts there)
    assert delta_env.backend.gripper_pose()[2] == pytest.approx(g0[2], abs=0.003)


def test_delta_pushes_the_object_and_the_distance_term_penalises_straying(delta_env):
    obs, _ = delta_env.reset(seed=3)
    x0 = delta_env.object_pose()[0, 3]
    # 6 cm to the cube's -x side, down beside it, then push +x into it
    for motion in ([-1, 0, 0], [0, 0, -1], [0, 0, -1], [1, 0, 0]):
        obs, reward, term, trunc, info = delta_env.step({"motion": np.asarray(motion, np.float32)})
    assert delta_env.object_pose()[0, 3] - x0 > 0.01

    def d_min(o):
        pts = o["points"][(o["object_mask"] > 0.5) & (o["valid"] > 0.5)]
        return float(np.linalg.norm(pts - delta_env.backend.gripper_pose()[:3], axis=1).min())

    assert info["ee_distance_term"] == pytest.approx(-1.0 * max(d_min(obs) - 0.05, 0.0), abs=1e-9)
    near = info["ee_distance_term"]
    for _ in range(3):  # 18 cm up: farther from the object, penalised by lambda_dist (1) per metre beyond 5 cm
        obs, reward, term, trunc, info = delta_env.step({"motion": np.array([0.0, 0.0, 1.0], np.float32)})
    assert d_min(obs) > 0.1
    assert info["ee_distance_term"] == pytest.approx(-(d_min(obs) - 0.05), abs=1e-9) and info["ee_distance_term"] < near
    assert reward == pytest.approx(-info["goal_distance"] + info["ee_distance_term"])


def test_state_observation_is_object_goal_and_gripper_pose(delta_env):
    obs, _ = delta_env.reset(seed=5)
    s = obs["state"]
    assert s.shape == (21,) and s.dtype == np.float32
    np.testing.assert_allclose(s[:7], pose7(delta_env.object_pose()), atol=1e-5)
    np.testing.assert_allclose(s[7:14], pose7(delta_env.goal_pose), atol=1e-5)
    np.testing.assert_allclose(s[14:], pose7(pose6_to_matrix(delta_env.backend.gripper_pose())), atol=1e-5)
    obs, *_ = delta_env.step({"motion": np.array([0.0, 1.0, 0.0], np.float32)})
    np.testing.assert_allclose(obs["state"][14:17], delta_env.backend.gripper_pose()[:3], atol=1e-5)


def test_regress_approaches_the_box_location_from_the_top():
    env = make_env("single-planar", seed=0, action_mode="regress", state_obs=True)
    obs, _ = env.reset(seed=3)
    assert obs["state"].shape == (14,)  # object + goal pose, no gripper
    assert set(env.action_space.spaces) == {"location", "motion"}
    cmd = None
    real = env.backend.execute

    def spy(command):
        nonlocal cmd
        cmd = command
        return real(command)

    env.backend.execute = spy
    x0 = env.object_pose()[0, 3]
    # the box's -x face at half height, pushed +x: the cube moves +x
    _, _, _, _, info = env.step({"location": np.array([-1.0, 0.0, 0.0], np.float32), "motion": np.array([1.0, 0.0, 0.0], np.float32)})
    pts = obs["points"][obs["object_mask"] > 0.5]
    assert cmd.contact_W[0] == pytest.approx(pts[:, 0].min(), abs=1e-6)
    np.testing.assert_allclose(cmd.normal_W, [0, 0, 1])
    assert cmd.precontact_offset == pytest.approx((pts.max(0) - pts.min(0)).max(), abs=1e-6)
    assert info["action_executed"] and env.object_pose()[0, 3] - x0 > 0.005
    with pytest.raises(InvalidActionError, match="location"):
        env.step({"point": 0, "motion": np.zeros(3)})
    env.close()


def test_mode_options_are_checked():
    from hacman_drake.envs.pose_alignment import PoseAlignmentConfig

    with pytest.raises(ValueError, match="action_mode"):
        PoseAlignmentConfig(action_mode="teleport-the-object")
    with pytest.raises(ValueError, match="delta"):
        PoseAlignmentConfig(ee_distance_weight=1.0)


def test_delta_runs_in_the_mujoco_twin():
    env = make_env("single-planar", seed=0, action_mode="delta", engine="mujoco")
    env.reset(seed=3)
    g0 = env.backend.gripper_pose()
    env.step({"motion": np.array([1.0, 0.0, 0.0], np.float32)})
    assert env.backend.gripper_pose()[0] - g0[0] == pytest.approx(0.06, abs=0.005)
    env.close()
