import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pydrake.math import RigidTransform

from hacman_drake.envs import make_env
from hacman_drake.envs.spaces import InvalidActionError
from hacman_drake.perception.goal_flow import mean_flow_distance


@pytest.fixture(scope="module")
def env():
    e = make_env("single-planar", seed=0)
    yield e
    e.close()


def _object_action(obs, k=0, motion=(1.0, 0.0, 0.0)):
    idx = np.flatnonzero(obs["object_mask"] > 0.5)[k]
    return {"point": int(idx), "motion": np.asarray(motion, np.float32)}


def test_env_passes_gymnasium_checker(env):
    check_env(env, skip_render_check=True)


def test_gym_make_registered_id():
    import gymnasium as gym

    e = gym.make("hacman_drake/PoseAlignment-v0", task="planar", max_steps=3)
    obs, _ = e.reset(seed=1)
    assert obs["points"].shape == (800, 3)
    e.close()


def test_reward_and_success_follow_the_flow(env):
    obs, info = env.reset(seed=3)
    d = mean_flow_distance(obs["flow"], obs["object_mask"])
    assert info["goal_distance"] == pytest.approx(d)
    # Hand-computed: planar goal = pure translation, so every object point's flow is that translation.
    X_WO, X_WG = env.unwrapped.object_pose(), env.unwrapped.goal_pose
    shift = X_WG[:3, 3] - X_WO[:3, 3]
    obj = obs["object_mask"] > 0.5
    np.testing.assert_allclose(obs["flow"][obj], np.tile(shift, (obj.sum(), 1)), atol=2e-3)
    assert np.all(obs["flow"][~obj] == 0.0)
    obs, reward, terminated, truncated, info = env.step(_object_action(obs))
    assert reward == pytest.approx(-mean_flow_distance(obs["flow"], obs["object_mask"]))
    assert info["success"] == (info["goal_distance"] < 0.03)
    assert {"success", "goal_distance", "action_executed"} <= set(info)


def test_same_seed_same_episode(env):
    traj = []
    for _ in range(2):
        obs, _ = env.reset(seed=11)
        obs2, r, *_ = env.step(_object_action(obs, 5, (0.3, -0.5, 0.0)))
        traj.append((obs["points"].copy(), obs2["points"].copy(), r))
    np.testing.assert_array_equal(traj[0][0], traj[1][0])
    np.testing.assert_array_equal(traj[0][1], traj[1][1])
    assert traj[0][2] == traj[1][2]


def test_make_envs_seed_starts_one_stream_whether_or_not_the_first_reset_names_it():
    """make_env(seed=s) then reset(seed=s): the second reset goes on to a new episode (it used to
    apply the pending s again and repeat the first), the same stream as reset() then reset()."""
    def starts(e, first_seed):
        first, _ = e.reset(seed=first_seed)
        second, _ = e.reset()
        return [mean_flow_distance(o["flow"], o["object_mask"]) for o in (first, second)]

    with make_env("single-planar", seed=5) as named, make_env("single-planar", seed=5) as pending:
        a, b = starts(named, 5), starts(pending, None)
    assert a[0] != pytest.approx(a[1], abs=1e-4)
    assert a == pytest.approx(b, abs=1e-9)


def test_bad_actions_are_clear_errors(env):
    obs, _ = env.reset(seed=2)
    background = int(np.flatnonzero((obs["object_mask"] < 0.5) & (obs["valid"] > 0.5))[0])
    with pytest.raises(InvalidActionError, match="not a valid object point"):
        env.step({"point": background, "motion": np.zeros(3, np.float32)})
    with pytest.raises(InvalidActionError, match="outside"):
        env.step({"point": 10_000, "motion": np.zeros(3, np.float32)})
    with pytest.raises(InvalidActionError, match="non-finite"):
        env.step({"point": 0, "motion": np.array([np.nan, 0, 0], np.float32)})
    with pytest.raises(InvalidActionError, match=r"\[-1, 1\]"):
        env.step({"point": 0, "motion": np.array([2.0, 0, 0], np.float32)})
    # The episode goes on after a rejected action.
    env.step(_object_action(obs))


def test_object_leaving_the_bin_ends_the_episode(env):
    obs, _ = env.reset(seed=4)
    e = env.unwrapped
    e.backend.set_object_pose(RigidTransform([0.6, 0.0, 0.03]).GetAsMatrix4())  # off the table
    obs, reward, terminated, truncated, info = env.step(_object_action(obs))
    assert terminated and not info["success"]
    assert info["failure"] in ("object_left_bin", "object_not_observed")


def test_six_d_variant_samples_goals_in_the_bin():
    from hacman_drake.poses import turn_over_deg

    e = make_env("single-6d", seed=0)
    turns = []
    for seed in range(4):
        obs, info = e.reset(seed=seed)
        p = e.unwrapped.goal_pose[:3, 3]
        assert np.all(np.abs(p[:2]) < 0.2) and info["object_points"] > 50
        # the info says how far the goal is turned over from where the cube rests
        R_start, R_goal = e.unwrapped.object_pose()[:3, :3], e.unwrapped.goal_pose[:3, :3]
        assert info["goal_turn_deg"] == pytest.approx(turn_over_deg(R_start, R_goal), abs=3.0)
        turns.append(info["goal_turn_deg"])
    e.close()
    # a cube's stable goals: on the start face (0 deg), a neighbouring face (90) or the opposite one (180)
    assert all(min(abs(t - a) for a in (0.0, 90.0, 180.0)) < 5.0 for t in turns), turns


def test_size_randomisation_scales_the_observed_object():
    e = make_env("single-6d", seed=0, size_scale_range=(0.8, 1.2), size_scale_bins=3)
    seen = {}
    for seed in range(8):
        obs, info = e.reset(seed=seed)
        obj = obs["object_mask"] > 0.5
        top = obs["points"][obj][:, 2].max()  # a resting cube's top face: its edge length
        seen.setdefault(info["object_scale"], []).append(top)
    assert set(seen) <= {0.8, 1.0, 1.2} and len(seen) >= 2
    for scale, tops in seen.items():
        np.testing.assert_allclose(tops, 0.06 * scale, atol=0.006)
    e.close()


def test_drake_time_step_option_sets_the_plant_step_and_pushes_still_run():
    """`--env-opt drake_time_step=0.002`: the finer Drake reference the tipping comparison uses."""
    from hacman_drake.config_checks import ConfigError

    e = make_env("single-6d", seed=0, drake_time_step=0.002)
    assert e.unwrapped.scenario.plant_config.time_step == 0.002
    assert make_env("single-6d", seed=0).unwrapped.scenario.plant_config.time_step == 0.01
    obs, _ = e.reset(seed=1)
    obs, reward, terminated, truncated, info = e.step(_object_action(obs))
    assert np.isfinite(reward) and info["failure"] in ("", "out_of_bin")
    e.close()
    with pytest.raises(ConfigError, match="drake_time_step"):
        make_env("single-6d", drake_time_step=0.0)
