import numpy as np

from hacman_drake.perception.registration import register, registration_flow
from hacman_drake.poses import pose_error


def _l_shape(rng):
    """An asymmetric L of two boxes' surfaces, 4 mm sampling: no symmetry to confuse registration."""
    pts = []
    for lo, hi in (([0, 0, 0], [0.10, 0.03, 0.03]), ([0, 0.03, 0], [0.03, 0.08, 0.05])):
        lo, hi = np.array(lo, float), np.array(hi, float)
        for axis in range(3):
            for side in (lo[axis], hi[axis]):
                grid = rng.uniform(lo, hi, size=(600, 3))
                grid[:, axis] = side
                pts.append(grid)
    return np.concatenate(pts)


def test_registration_recovers_a_known_transform():
    rng = np.random.default_rng(0)
    src = _l_shape(rng)
    angle = np.radians(70)
    T = np.eye(4)
    T[:3, :3] = [[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]]
    T[:3, 3] = [0.12, -0.05, 0.01]
    dst = src @ T[:3, :3].T + T[:3, 3] + rng.normal(0, 0.0005, size=src.shape)
    res = register(src, dst)
    t_err, r_err = pose_error(res.T_goal_obs, T)
    assert t_err < 0.005 and r_err < 3.0, (t_err, r_err)
    assert res.fitness > 0.8
    flow = registration_flow(src[:5].astype(np.float32), np.array([1, 1, 1, 0, 0.0]), res.T_goal_obs)
    np.testing.assert_allclose(flow[:3], (src[:3] @ T[:3, :3].T + T[:3, 3]) - src[:3], atol=0.006)
    assert np.all(flow[3:] == 0)


def test_registration_rejects_empty_clouds():
    import pytest

    with pytest.raises(ValueError, match="at least|>= 10"):
        register(np.zeros((3, 3)), np.zeros((50, 3)))
