"""Cluttered bins (issue 12, paper Appendix C): scene objects in the Drake station and the MuJoCo twin."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest
from pydrake.geometry import Role

from hacman_drake.control.primitive import PrimitiveCommand
from hacman_drake.envs import make_env
from hacman_drake.objects.dataset import load_object_set
from hacman_drake.scenario import BinBounds
from hacman_drake.task.clutter import (
    ClutterError,
    choose_scene_objects,
    collision_vertices,
    footprint,
    parking_pose,
    polygons_overlap,
    sample_scene_poses,
)
from hacman_drake.task.episodes import place

K = 5
HALF = 0.03  # the single-cube set's 6 cm cube
SETTLE_MAX = 1.5


@pytest.fixture(scope="module")
def cube():
    return load_object_set("single-cube")[0]


@pytest.fixture(scope="module")
def env():
    e = make_env("single-6d", seed=0, scene_objects=K)
    yield e
    e.close()


def _in_frame(points_n3: np.ndarray, X: np.ndarray) -> np.ndarray:
    return (points_n3 - X[:3, 3]) @ X[:3, :3]


# -- sampling (no physics) ---------------------------------------------------------------------------
def test_polygon_overlap_is_the_separating_axis_test():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert polygons_overlap(square, square + [0.5, 0.5])
    assert not polygons_overlap(square, square + [1.2, 0.0])
    assert polygons_overlap(square, square + [1.2, 0.0], clearance=0.3)  # closer than the clearance
    diamond = np.array([[0, -1], [1, 0], [0, 1], [-1, 0]], float) * 0.5 + [1.6, 1.6]
    assert not polygons_overlap(square, diamond)  # bounding boxes overlap, the shapes do not


def test_scene_poses_lie_in_the_bin_clear_of_the_target_and_each_other(cube):
    bounds = BinBounds()
    X0 = place(cube.stable_poses[0], np.zeros(2), 0.3)
    verts = collision_vertices(cube.sdf_path)
    for seed in range(5):
        poses = sample_scene_poses((cube,) * K, cube, X0, bounds, np.random.default_rng(seed), clearance=0.01)
        again = sample_scene_poses((cube,) * K, cube, X0, bounds, np.random.default_rng(seed), clearance=0.01)
        np.testing.assert_array_equal(np.array(poses), np.array(again))  # seeded
        polys = [footprint(verts, X0)] + [footprint(verts, X) for X in poses]
        for i, a in enumerate(polys):
            assert np.all(np.abs(a) <= 0.20 - 0.01 + 1e-9)  # inside the walls
            for b in polys[:i]:
                assert not polygons_overlap(a, b, clearance=0.0099)
        for X in poses:  # resting on a stable pose: the cube's bottom face on the table
            assert X[2, 3] == pytest.approx(HALF, abs=1e-4)


def test_too_many_scene_objects_is_a_clear_error(cube):
    with pytest.raises(ClutterError, match="could not place 40 scene objects"):
        sample_scene_poses((cube,) * 40, cube, np.eye(4), BinBounds(), np.random.default_rng(0), tries=20, restarts=2)


def test_scene_objects_are_other_objects_where_the_set_has_them(cube):
    assert [s.name for s in choose_scene_objects(cube, [cube], 3)] == ["cube"] * 3  # single-cube: more cubes
    others = [dc.replace(cube, name=f"o{i}") for i in range(6)]
    picked = choose_scene_objects(others[0], others, 4, seed=1)
    assert len({s.name for s in picked}) == 4 and "o0" not in {s.name for s in picked}
    assert picked == choose_scene_objects(others[0], others, 4, seed=1)
    assert choose_scene_objects(cube, [cube], 0) == ()
    scaled = dc.replace(others[0], name="o0@1.100")  # a size level of o0 is still o0: never its own clutter
    assert choose_scene_objects(scaled, others, 4, seed=1) == picked


# -- the Drake station ---------------------------------------------------------------------------------
def test_reset_puts_k_scene_objects_at_rest_in_the_bin(env):
    _, info = env.reset(seed=4)
    e = env.unwrapped
    station = e.task_diagram.station
    assert len(station.scene_object_bodies) == K
    assert info["scene_objects"] == K and info["scene_objects_in_bin"] == K
    plant, ctx = station.plant, station.plant.GetMyContextFromRoot(e.backend.world.root)
    poses = e.scene_object_poses()
    for body, X in zip(station.scene_object_bodies, poses):
        assert np.all(np.abs(X[:2, 3]) < 0.20 - HALF + 1e-3)
        assert X[2, 3] == pytest.approx(HALF, abs=2e-3)  # resting on a face after the settle
        V = plant.EvalBodySpatialVelocityInWorld(ctx, body)
        assert np.linalg.norm(V.translational()) < 0.01 and np.linalg.norm(V.rotational()) < 0.1
    inspector = station.scene_graph.model_inspector()  # drawn brown, as the paper's clutter figure
    for body in station.scene_object_bodies:
        for gid in inspector.GetGeometries(plant.GetBodyFrameIdOrThrow(body.index()), Role.kIllustration):
            rgba = inspector.GetIllustrationProperties(gid).GetProperty("phong", "diffuse")
            np.testing.assert_allclose([rgba.r(), rgba.g(), rgba.b()], [0.45, 0.3, 0.15])
    # No interpenetration: every pair of cubes (target included) at least a cube apart, centre to centre.
    centres = np.array([X[:3, 3] for X in [e.object_pose(), *poses]])
    gaps = np.linalg.norm(centres[:, None] - centres[None], axis=-1)[np.triu_indices(K + 1, 1)]
    assert gaps.min() > 2 * HALF - 1e-3


def test_object_mask_covers_the_target_only(env):
    obs, _ = env.reset(seed=5)
    e = env.unwrapped
    valid, obj = obs["valid"] > 0.5, obs["object_mask"] > 0.5
    assert obj.sum() > 50
    local = _in_frame(obs["points"][obj], e.object_pose())
    assert np.all(np.abs(local) <= HALF + 2e-3)  # every masked point is on the target
    on_scene = 0
    for X in e.scene_object_poses():  # the scene objects are seen, as background points
        local = _in_frame(obs["points"], X)
        near = np.all(np.abs(local) <= HALF + 0.012, axis=1) & (obs["points"][:, 2] > 0.015) & valid
        assert not np.any(near & obj)
        on_scene += int(near.sum())
    assert on_scene >= 2 * K


def test_goal_flow_and_success_concern_the_target_only(env):
    obs, info = env.reset(seed=6)
    e = env.unwrapped
    obj = obs["object_mask"] > 0.5
    X_WO, X_WG = e.object_pose(), e.goal_pose
    p = obs["points"][obj].astype(float)
    expected = (p @ (X_WG @ np.linalg.inv(X_WO))[:3, :3].T + (X_WG @ np.linalg.inv(X_WO))[:3, 3]) - p
    np.testing.assert_allclose(obs["flow"][obj], expected, atol=1e-5)
    assert np.all(obs["flow"][~obj] == 0.0)  # scene-object points carry no flow
    assert info["goal_distance"] == pytest.approx(np.linalg.norm(expected, axis=1).mean(), abs=1e-6)
    # A goal at the start pose is met at reset, wherever the scene objects are.
    with make_env("single-planar", seed=0, scene_objects=K, planar_goal_range=0.0) as met:
        _, info = met.reset(seed=7)
        assert info["scene_objects_in_bin"] == K
        assert info["success"] and info["goal_distance"] < 0.005


def test_scene_object_out_of_the_bin_does_not_end_the_episode_the_target_does(env):
    obs, _ = env.reset(seed=8)
    e = env.unwrapped
    poses = e.scene_object_poses()
    out = poses[0].copy()
    out[:3, 3] = [0.33, 0.0, HALF]  # on the table, outside the bin wall
    e.backend.world.set_scene_object_poses([out, *poses[1:]])
    idx = int(np.flatnonzero(obs["object_mask"] > 0.5)[0])
    obs, _, terminated, truncated, info = env.step({"point": idx, "motion": np.zeros(3, np.float32)})
    assert info["scene_objects_in_bin"] == K - 1
    assert info["failure"] == "" and not terminated and not truncated
    X = e.object_pose().copy()
    X[:3, 3] = [0.0, 0.33, HALF]  # the target out of the bin ends it
    e.backend.set_object_pose(X)
    obs, _, terminated, _, info = env.step({"point": idx, "motion": np.zeros(3, np.float32)})
    assert terminated and info["failure"] == "object_left_bin"


def _precontact_into_scene_object(backend) -> tuple[bool, bool]:
    """A command whose pre-contact pose lies inside scene object 0 (contact at its centre, normal up:
    the fingertips 1 cm below its top face): skipped; the same with the object parked: executed."""
    world = backend.world
    poses = world.scene_object_poses()
    cmd = PrimitiveCommand(101, poses[0][:3, 3].copy(), np.array([0.0, 0.0, 1.0]), np.zeros(3))
    blocked = backend.execute(cmd).executed
    world.set_scene_object_poses([parking_pose(0), *poses[1:]])
    world.initialize()
    cmd.command_id = 102
    free = backend.execute(cmd).executed
    return blocked, free


def test_precontact_check_treats_scene_objects_as_obstacles(env):
    env.reset(seed=9)
    blocked, free = _precontact_into_scene_object(env.unwrapped.backend)
    assert not blocked and free


# -- the MuJoCo twin -------------------------------------------------------------------------------------
def test_twin_builds_the_same_cluttered_scene(env):
    pytest.importorskip("mujoco")
    twin = make_env("single-6d", seed=0, scene_objects=K, engine="mujoco")
    try:
        obs_t, info_t = twin.reset(seed=10)
        env.reset(seed=10)
        assert info_t["scene_objects_in_bin"] == K
        assert twin.unwrapped.backend.world.xml.count('<freejoint name="scene') == K
        drake_poses, twin_poses = env.unwrapped.scene_object_poses(), twin.unwrapped.scene_object_poses()
        for Xd, Xt in zip(drake_poses, twin_poses):  # the same draws, both at rest after the settle
            np.testing.assert_allclose(Xt[:3, 3], Xd[:3, 3], atol=2e-3)
            np.testing.assert_allclose(Xt[:3, :3], Xd[:3, :3], atol=1e-2)
        obj = obs_t["object_mask"] > 0.5
        assert np.all(np.abs(_in_frame(obs_t["points"][obj], twin.unwrapped.object_pose())) <= HALF + 2e-3)
        blocked, free = _precontact_into_scene_object(twin.unwrapped.backend)
        assert not blocked and free
    finally:
        twin.close()


def test_registration_goal_cloud_is_the_target_alone():
    """The registration goal cloud holds the target at its goal only (scene objects parked meanwhile)."""
    with make_env("single-6d", seed=0, scene_objects=2, goal_source="registration") as e:
        _, info = e.reset(seed=12)
        cloud = e.unwrapped._goal_cloud
        assert len(cloud) > 50 and info["scene_objects_in_bin"] == 2
        assert np.all(np.abs(_in_frame(cloud, e.unwrapped.goal_pose)) <= HALF + 2e-3)


def test_clutter_leaves_the_episodes_as_they_are():
    """The same seed gives the same targets, starts and goals with and without clutter (paired)."""
    with make_env("single-6d", seed=3) as plain, make_env("single-6d", seed=3, scene_objects=2) as cluttered:
        for _ in range(3):
            plain.reset()
            cluttered.reset()
            np.testing.assert_array_equal(plain.unwrapped.goal_pose, cluttered.unwrapped.goal_pose)
            np.testing.assert_allclose(plain.unwrapped.object_pose(), cluttered.unwrapped.object_pose(), atol=2e-3)


def test_default_env_has_no_clutter():
    with make_env("single-planar", seed=0) as e:
        _, info = e.reset(seed=1)
        assert "scene_objects" not in info
        assert e.unwrapped.task_diagram.station.scene_object_bodies == []
        assert e.unwrapped.scene_object_poses() == []


def test_policy_runner_runs_a_cluttered_episode(cube):
    """`hacman-drake run --env-opt scene_objects=K`: the closed loop inside one Simulator, with clutter."""
    from hacman_drake.envs.pose_alignment import PoseAlignmentConfig
    from hacman_drake.policy.run_loop import PolicyRunner
    from hacman_drake.policy.scripted import ScriptedPolicy
    from hacman_drake.scenario import Scenario
    from hacman_drake.task.clutter import with_clutter
    from hacman_drake.task.episodes import sample_episode

    config = PoseAlignmentConfig(task="planar", max_steps=2, scene_objects=3)
    scenario = Scenario()
    rng = np.random.default_rng(2)
    episode = sample_episode([cube], "planar", scenario.bin_bounds, 0.07, 0.12, rng)
    episode = with_clutter(episode, [cube], 3, scenario.bin_bounds)
    runner = PolicyRunner(ScriptedPolicy(), config, scenario)
    result = runner.run_episode(episode)
    world = runner.world_for(cube, episode.scene_specs)
    assert len(world.task.station.scene_object_bodies) == 3
    assert result.steps >= 1 and result.failure == ""
    # The scene objects were placed (not left parked) and are still on the table near their start.
    for X0, X in zip(episode.X_WS, world.scene_object_poses()):
        assert np.all(np.abs(X[:2, 3]) < 0.25) and np.linalg.norm(X[:2, 3] - X0[:2, 3]) < 0.1


def test_reset_settles_the_clutter_until_still(env):
    """A scene cube let go tilted on an edge falls flat during the reset's extended settle."""
    from hacman_drake.poses import rpy_to_matrix
    from hacman_drake.task.world import reset_episode

    env.reset(seed=11)
    e = env.unwrapped
    world, poses = e.backend.world, e.scene_object_poses()
    tilted = poses[0].copy()
    tilted[:3, :3] = rpy_to_matrix(np.array([0.5, 0.0, 0.0]))
    tilted[2, 3] = HALF * (np.cos(0.5) + np.sin(0.5)) + 1e-3  # resting on an edge, off balance
    reset_episode(world, e.object_pose(), 0, e.scenario.gripper_home, 0.1, [tilted, *poses[1:]], settle_max=SETTLE_MAX)
    assert 0.1 < world.time < SETTLE_MAX and world.object_is_still()
    X = world.scene_object_poses()[0]
    assert X[2, 3] == pytest.approx(HALF, abs=2e-3)  # flat on a face
    assert np.abs(X[2, :3]).max() > 0.99  # one of its axes vertical


def test_crosscheck_runs_the_same_clutter_in_both_engines():
    pytest.importorskip("mujoco")
    from hacman_drake.twin.crosscheck import CrosscheckConfig, run_crosscheck

    result = run_crosscheck(CrosscheckConfig(episodes=1, seed=5, env_overrides={"scene_objects": 2}), log=lambda s: None)
    d, m = result.episodes["drake"][0], result.episodes["mujoco"][0]
    assert len(d.X_WS0) == len(m.X_WS0) == 2
    for Xd, Xm in zip(d.X_WS0, m.X_WS0):  # the same clutter from the same seed, at rest in each engine
        np.testing.assert_allclose(Xd[:3, 3], Xm[:3, 3], atol=2e-3)
    assert all(len(s.X_WS) == 2 for s in d.steps)
