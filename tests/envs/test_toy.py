"""The kinematic toy env honours the shared contract and its push model."""

import numpy as np
import pytest

from hacman_drake.envs import make_env
from hacman_drake.envs.spaces import InvalidActionError


def _side_point(obs, direction):
    """Index of the object point whose normal points most against `direction` (a side face)."""
    m = (obs["object_mask"] * obs["valid"]) > 0.5
    idx = np.flatnonzero(m)
    return int(idx[np.argmax(-(obs["normals"][idx] @ direction))])


@pytest.mark.parametrize("variant", ["toy-planar", "toy-6d"])
def test_contract_and_determinism(variant):
    env = make_env(variant, seed=3)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert set(info) >= {"success", "goal_distance", "action_executed"}
    assert np.all(obs["flow"][obs["object_mask"] < 0.5] == 0)
    env2 = make_env(variant, seed=3)
    obs2, _ = env2.reset(seed=3)
    for k in obs:
        np.testing.assert_array_equal(obs[k], obs2[k])
    a = {"point": _side_point(obs, np.array([1.0, 0, 0])), "motion": np.array([1.0, 0.0, 0.0], np.float32)}
    r1 = env.step(a)
    r2 = env2.step(a)
    assert r1[1] == r2[1] and r1[1] == pytest.approx(-r1[4]["goal_distance"])


def test_push_translates_along_motion_and_pulling_does_nothing():
    env = make_env("toy-planar", seed=0)
    obs, _ = env.reset(seed=0)
    start = env.pos.copy()
    idx = _side_point(obs, np.array([1.0, 0, 0]))
    _, _, _, _, info = env.step({"point": idx, "motion": np.array([-1.0, 0, 0], np.float32)})  # away from surface
    assert not info["action_executed"] and np.allclose(env.pos, start)
    obs = env._obs
    idx = _side_point(obs, np.array([1.0, 0, 0]))
    _, _, _, _, info = env.step({"point": idx, "motion": np.array([1.0, 0, 0], np.float32)})
    assert info["action_executed"] and env.pos[0] - start[0] > 0.03


def test_background_point_is_rejected():
    env = make_env("toy-planar", seed=0)
    obs, _ = env.reset(seed=0)
    bg = int(np.flatnonzero(obs["object_mask"] < 0.5)[0])
    with pytest.raises(InvalidActionError):
        env.step({"point": bg, "motion": np.zeros(3, np.float32)})


def test_6d_topples_when_pushed_high_on_a_side():
    env = make_env("toy-6d", seed=1)
    obs, _ = env.reset(seed=1)
    m = (obs["object_mask"] * obs["valid"]) > 0.5
    side = m & (np.abs(obs["normals"][:, 2]) < 0.1)
    idx = int(np.flatnonzero(side)[np.argmax(obs["points"][side][:, 2])])
    n = obs["normals"][idx]
    up_before = env.rot.T @ np.array([0, 0, 1.0])
    env.step({"point": idx, "motion": (-n).astype(np.float32)})
    up_after = env.rot.T @ np.array([0, 0, 1.0])
    assert abs(up_before @ up_after) < 1e-6  # rolled 90 degrees
    assert env.pos[2] == pytest.approx(env._height(env.rot))


def test_episode_truncates_at_max_steps():
    env = make_env("toy-planar", seed=0, max_steps=3)
    obs, _ = env.reset(seed=0)
    bg_free = int(np.flatnonzero(obs["object_mask"] > 0.5)[0])
    flags = []
    for _ in range(3):
        obs, _, term, trunc, _ = env.step({"point": bg_free, "motion": np.zeros(3, np.float32)})
        flags.append((term, trunc))
    assert flags[-1] == (False, True) and flags[0] == (False, False)


@pytest.mark.parametrize("variant", ["toy-planar", "toy-6d"])
def test_an_episode_is_the_same_whatever_the_earlier_ones_lengths(variant):
    """Episode k's start, goal and first observation come from the episode stream, not from how
    many observations earlier episodes drew: evals of two policies face the same episodes."""
    firsts = []
    for pushes in (1, 4):
        env = make_env(variant, seed=11)
        obs, _ = env.reset(seed=11)
        for _ in range(pushes):
            obs, *_ = env.step({"point": _side_point(obs, np.array([0.0, 1.0, 0.0])),
                                "motion": np.array([0.0, 0.5, 0.0], np.float32)})
        firsts.append(env.reset()[0])
    for k in firsts[0]:
        np.testing.assert_array_equal(firsts[0][k], firsts[1][k])
