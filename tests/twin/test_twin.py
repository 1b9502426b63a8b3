"""The MuJoCo twin against the Drake station: model, physics and observations agree.

Both engines are driven through their backends (the env's engine layer) with the same object
SDF, initial pose and commands; the tolerances are what the twin is expected to hold.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from scipy.spatial import cKDTree

from hacman_drake.control.primitive import PrimitiveCommand, PrimitiveConfig
from hacman_drake.envs.drake_backend import DrakeBackend
from hacman_drake.objects.dataset import load_object_set
from hacman_drake.perception.point_cloud import PerceptionConfig
from hacman_drake.scenario import Scenario
from hacman_drake.twin.backend import MujocoBackend
from hacman_drake.twin.mjcf import combined_friction, emit_mjcf
from hacman_drake.twin.scene import rpy_to_matrix, scene_from_scenario, to_sdf

CUBE_HALF = 0.03


def _pose(xyz, rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    X = np.eye(4)
    X[:3, :3] = rpy_to_matrix(np.asarray(rpy, float))
    X[:3, 3] = xyz
    return X


def _angle_deg(Ra: np.ndarray, Rb: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(Ra.T @ Rb) - 1.0) / 2.0, -1.0, 1.0))))


@pytest.fixture(scope="module")
def cube():
    return load_object_set("single-cube")[0]


@pytest.fixture(scope="module")
def engines(cube):
    sc = Scenario()
    out = {}
    for name, cls in (("drake", DrakeBackend), ("mujoco", MujocoBackend)):
        b = cls(sc, PerceptionConfig(), PrimitiveConfig(), 0.25)
        b.load_object(cube)
        out[name] = b
    return out


def _advance(backend, t: float) -> None:
    if isinstance(backend, DrakeBackend):
        backend.simulator.AdvanceTo(t)
    else:
        backend.world.advance_to(t)


# -- the model -------------------------------------------------------------------------------------
def test_mjcf_carries_the_sdf_masses_inertias_and_joints():
    scene = scene_from_scenario(Scenario())
    m = mujoco.MjModel.from_xml_string(emit_mjcf(scene))
    hand = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "gripper/hand")
    obj = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object/base_link")
    assert m.body_mass[hand] == pytest.approx(0.73)
    np.testing.assert_allclose(m.body_ipos[hand], [0, 0, 0.075])
    assert sorted(m.body_inertia[hand]) == pytest.approx(sorted([0.0032, 0.00095, 0.0027]))
    assert m.body_mass[obj] == pytest.approx(0.108)
    np.testing.assert_allclose(m.body_inertia[obj], 6.48e-5)
    types = [int(m.jnt_type[j]) for j in range(6)]
    assert types == [mujoco.mjtJoint.mjJNT_SLIDE] * 3 + [mujoco.mjtJoint.mjJNT_HINGE] * 3
    np.testing.assert_allclose(m.jnt_axis[:6], np.vstack([np.eye(3), np.eye(3)]))
    assert m.nu == 6 and m.nq == 13
    fingers = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "gripper/fingers")
    np.testing.assert_allclose(m.geom_size[fingers], [0.01, 0.02, 0.027])
    np.testing.assert_allclose(m.geom_pos[fingers], [0, 0, 0.027])


def test_pairs_carry_drakes_combined_friction():
    m = mujoco.MjModel.from_xml_string(emit_mjcf(scene_from_scenario(Scenario())))
    name = lambda g: mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, int(g))  # noqa: E731
    pairs = {frozenset((name(a), name(b))): f[0] for a, b, f in zip(m.pair_geom1, m.pair_geom2, m.pair_friction)}
    assert pairs[frozenset(("object/collision", "table/collision"))] == pytest.approx(0.5)
    assert pairs[frozenset(("object/collision", "bin/wall_px"))] == pytest.approx(combined_friction(0.5, 0.3))
    assert pairs[frozenset(("object/collision", "gripper/fingers"))] == pytest.approx(combined_friction(0.5, 0.6))
    assert combined_friction(0.5, 0.3) == pytest.approx(0.375)


def test_scene_writes_sdf_that_drake_loads_the_same():
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    scene = scene_from_scenario(Scenario())
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModelsFromString(to_sdf(scene.gripper), "sdf")
    plant.Finalize()
    hand = plant.GetBodyByName("hand")
    assert hand.default_mass() == pytest.approx(0.73)
    np.testing.assert_allclose(hand.default_com(), [0, 0, 0.075])
    assert plant.num_positions() == 6 and plant.num_actuators() == 6


# -- physics ---------------------------------------------------------------------------------------
def _rest_poses(backends: dict, X0: np.ndarray, t_end: float = 1.5) -> dict:
    rest = {}
    for name, b in backends.items():
        b.reset(X0, 0)
        _advance(b, t_end)
        rest[name] = b.object_pose()
    return rest


def test_flat_dropped_cube_rests_at_the_same_pose(engines):
    rest = _rest_poses(engines, _pose((0.02, -0.01, 0.05), (0.0, 0.0, 0.3)))  # 2 cm fall, yawed
    d, m = rest["drake"], rest["mujoco"]
    assert abs(m[2, 3] - CUBE_HALF) < 1e-3 and abs(d[2, 3] - CUBE_HALF) < 1e-3
    assert np.linalg.norm(d[:3, 3] - m[:3, 3]) < 1e-3
    assert _angle_deg(d[:3, :3], m[:3, :3]) < 0.5


@pytest.fixture(scope="module")
def engines_2ms(cube, engines):
    # Tilted drops need Drake at 2 ms: at the station's 10 ms step an edge landing is chaotic
    # (1e-9 m of initial offset moves the rest pose by mm) and the cube can rattle for seconds.
    sc = Scenario()
    sc.plant_config.time_step = 0.002
    sc.object_dissipation = None  # the SDF's material value: the default 10 s/m compensates the 10 ms step
    drake = DrakeBackend(sc, PerceptionConfig(), PrimitiveConfig(), 0.25)
    drake.load_object(cube)
    return {"drake": drake, "mujoco": engines["mujoco"]}


@pytest.mark.parametrize("rpy, z", [((0.2, 0.0, 0.0), 0.06), ((0.1, 0.05, 0.3), 0.045), ((0.15, 0.1, 0.0), 0.05)])
def test_tilted_dropped_cube_rests_on_the_same_face_nearby(engines_2ms, rpy, z):
    rest = _rest_poses(engines_2ms, _pose((0.01, 0.0, z), rpy))
    d, m = rest["drake"], rest["mujoco"]
    for X in (d, m):  # flat on a face
        assert abs(X[2, 3] - CUBE_HALF) < 1e-3 and X[2, 2] > np.cos(np.radians(0.5))
    assert np.linalg.norm(d[:3, 3] - m[:3, 3]) < 3e-3
    # The yaw an edge landing leaves differs by up to ~6 degrees (torsion on a line contact).
    assert _angle_deg(d[:3, :3], m[:3, :3]) < 8.0


def test_straight_push_moves_the_cube_the_same(engines):
    moved = {}
    for name, b in engines.items():
        b.reset(_pose((0.0, 0.0, CUBE_HALF)), 0)
        x0 = b.object_pose()[:3, 3]
        out = b.execute(PrimitiveCommand(1, np.array([-0.03, 0.0, 0.03]), np.array([-1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])))
        assert out.executed
        moved[name] = b.object_pose()[:3, 3] - x0
    assert 0.05 < moved["drake"][0] < 0.08
    assert abs(moved["mujoco"][0] - moved["drake"][0]) < 5e-3, moved
    assert abs(moved["mujoco"][1]) < 2e-3 and abs(moved["mujoco"][2]) < 1e-3


def test_precontact_in_collision_is_skipped_in_the_twin(engines):
    b = engines["mujoco"]
    b.reset(_pose((0.0, 0.0, CUBE_HALF)), 0)
    x0 = b.object_pose()[:3, 3]
    out = b.execute(PrimitiveCommand(2, np.zeros(3), np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0])))
    assert not out.executed and "collision" in out.reason
    np.testing.assert_allclose(b.object_pose()[:3, 3], x0, atol=1e-6)
    np.testing.assert_allclose(b.world.gripper_q(), Scenario().gripper_home, atol=1e-12)


def test_both_engines_skip_the_same_precontact_poses(engines):
    """The skip rule is equally strict: the same pre-contact poses collide in both engines (the
    bottom rows of a face, where the palm meets the cube's top edge, the top face and the floor)."""
    X = _pose((0.02, -0.01, CUBE_HALF), (0.0, 0.0, 0.3))
    for b in engines.values():
        b.reset(X, 0)
    ex = engines["drake"].world.executor
    rng = np.random.default_rng(0)
    verdicts = {name: [] for name in engines}
    for _ in range(120):  # contacts on the cube's surface with their outward normals
        axis, sign = rng.integers(3), rng.choice([-1.0, 1.0])
        p_O = rng.uniform(-CUBE_HALF, CUBE_HALF, 3)
        p_O[axis] = sign * CUBE_HALF
        n_O = np.zeros(3)
        n_O[axis] = sign
        push = ex.library[0]
        pose = push.plan(X[:3, :3] @ p_O + X[:3, 3], X[:3, :3] @ n_O, np.zeros(push.param_dim)).precontact
        for name, b in engines.items():
            b.world.set_gripper(pose)
            verdicts[name].append(b.world.gripper_collides())
    for b in engines.values():
        b.world.set_gripper(ex.home)
    assert verdicts["drake"] == verdicts["mujoco"]
    assert 10 < sum(verdicts["drake"]) < 110, sum(verdicts["drake"])  # both kinds of pose were tried


def test_gripper_holds_home_under_gravity(engines):
    b = engines["mujoco"]
    b.reset(_pose((0.0, 0.0, CUBE_HALF)), 0)
    _advance(b, 1.0)
    np.testing.assert_allclose(b.world.gripper_q(), Scenario().gripper_home, atol=1e-4)


# -- observations ----------------------------------------------------------------------------------
def _drake_cloud(b: DrakeBackend):
    obs = b.task_diagram.observer
    return obs.GetOutputPort("segmented_cloud").Eval(obs.GetMyContextFromRoot(b.simulator.get_context()))


def test_object_clouds_agree_within_a_voxel(engines):
    X = _pose((0.05, -0.03, CUBE_HALF), (0.0, 0.0, 0.4))
    for b in engines.values():
        b.reset(X, 0)
        b.set_object_pose(X)
    d = _drake_cloud(engines["drake"]).object_points_m3
    m = engines["mujoco"].segmented_cloud().object_points_m3
    voxel = PerceptionConfig().object_voxel
    assert abs(len(d) - len(m)) < 0.1 * len(d)
    assert np.linalg.norm(d.mean(0) - m.mean(0)) < voxel
    np.testing.assert_allclose(d.min(0), m.min(0), atol=voxel)
    np.testing.assert_allclose(d.max(0), m.max(0), atol=voxel)
    to_m, _ = cKDTree(m).query(d)
    to_d, _ = cKDTree(d).query(m)
    assert 0.5 * (to_m.mean() + to_d.mean()) < voxel


def test_strided_casting_gives_the_full_image_cloud(engines):
    b = engines["mujoco"]
    b.reset(_pose((-0.04, 0.06, CUBE_HALF), (0.0, 0.0, 1.0)), 0)
    fast, full = b.segmented_cloud(b.frames()), b.segmented_cloud(b.frames(full=True))
    np.testing.assert_array_equal(fast.object_points_m3, full.object_points_m3)
    np.testing.assert_array_equal(fast.background_points_m3, full.background_points_m3)


def test_mujoco_env_passes_gymnasium_checker():
    from gymnasium.utils.env_checker import check_env

    from hacman_drake.envs import make_env

    env = make_env("single-planar", seed=0, engine="mujoco")
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    assert obs["points"].shape == (800, 3) and (obs["object_mask"] > 0.5).sum() > 50
    env.close()


def test_mujoco_env_same_seed_same_episode():
    from hacman_drake.envs import make_env

    env = make_env("single-planar", seed=0, engine="mujoco")
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=11)
        idx = int(np.flatnonzero(obs["object_mask"] > 0.5)[5])
        obs2, r, *_ = env.step({"point": idx, "motion": np.array([0.3, -0.5, 0.0], np.float32)})
        runs.append((obs["points"], obs2["points"], r))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    assert runs[0][2] == runs[1][2]


def _convex_piece_objects() -> list:
    from pathlib import Path

    try:
        specs = load_object_set("all")
    except (KeyError, FileNotFoundError, ValueError):
        return []
    return [s for s in specs if s.name != "cube" and Path(s.sdf_path).is_file()]


def test_convex_piece_objects_rest_at_their_stable_poses_in_the_twin():
    from hacman_drake.task.episodes import pose7_to_matrix

    specs = _convex_piece_objects()[:3]
    if not specs:
        pytest.skip("no convex-piece objects are built in this checkout")
    b = MujocoBackend(Scenario(), PerceptionConfig(), PrimitiveConfig(), 0.25)
    for spec in specs:
        b.load_object(spec)
        X = pose7_to_matrix(np.asarray(spec.stable_poses[0], float))
        b.reset(X, 0)
        _advance(b, 1.0)
        P = b.object_pose()
        assert np.linalg.norm(P[:3, 3] - X[:3, 3]) < 2e-3, spec.name  # Drake's stable pose is stable here
        assert _angle_deg(P[:3, :3], X[:3, :3]) < 2.0, spec.name
        cloud = b.segmented_cloud().object_points_m3
        assert len(cloud) > 50 and cloud[:, 2].min() < PerceptionConfig().object_voxel, spec.name


def test_twin_renders_rgb_where_gl_works(engines):
    b = engines["mujoco"]
    b.reset(_pose((0.0, 0.0, CUBE_HALF)), 0)
    img = b.render_rgb()
    if img is None:
        pytest.skip("no headless GL backend for MuJoCo's renderer on this machine")
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8 and img.std() > 5


def test_free_space_primitive_follows_the_same_gripper_trajectory(engines):
    """Same executor, gains and tick timing: the hand's path (no contact) agrees within ~2 mm.

    What is left is discretisation: Drake holds the torque over its 10 ms step, the twin
    recomputes it every 2 ms MuJoCo step.
    """
    cmd = PrimitiveCommand(1, np.array([0.1, 0.1, 0.15]), np.array([-0.6, 0.8, 0.0]), np.array([0.5, -1.0, 0.3]))
    times = (0.05, 0.15, 0.25, 0.4, 0.55)  # approach, pushes, retreat
    paths = {}
    for name, b in engines.items():
        b.reset(_pose((-0.1, -0.1, CUBE_HALF)), 0)
        w = b.world  # the same TaskWorld protocol in both engines
        ex = w.executor
        w.command(cmd)
        w.advance_to(w.time + 1.0001 * ex.config.update_period)
        ctx = w.executor_context()
        w.set_gripper(ex.precontact_pose(ctx))
        ex.acknowledge_precontact(ctx, True)
        t0 = w.time
        q = []
        for t in times:
            w.advance_to(t0 + t)
            q.append(_gripper_q(b))
        paths[name] = np.array(q)
    d, m = paths["drake"], paths["mujoco"]
    assert np.abs(d[:, :3] - m[:, :3]).max() < 3e-3
    np.testing.assert_allclose(d[:, 3:], m[:, 3:], atol=np.radians(0.1))
    assert np.linalg.norm(d[-1, :3] - d[0, :3]) > 0.05  # it did travel


def _gripper_q(backend) -> np.ndarray:
    if hasattr(backend, "task_diagram"):  # Drake
        plant = backend.task_diagram.station.plant
        return plant.GetPositions(plant.GetMyContextFromRoot(backend.world.root), backend.task_diagram.station.gripper).copy()
    return backend.world.gripper_q()


def test_6d_contact_and_6d_motion_combine_in_both_engines(cube):
    """One executor, both engines: a contact pitched 45 deg (ZYX y = -0.5 pi/2) is reached within
    2 deg, and a commanded 43 deg roll during the push that follows is reached within 9 deg."""
    from hacman_drake.control.primitive import Phase
    from hacman_drake.poses import gimbal_to_matrix, zyx_to_matrix

    def angle(R):
        return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0))))

    cfg = PrimitiveConfig(motion="6d", contact="6d")
    for cls in (DrakeBackend, MujocoBackend):
        b = cls(Scenario(), PerceptionConfig(), cfg, 0.25)
        b.load_object(cube)
        b.reset(_pose((0.0, 0.0, CUBE_HALF)), 0)
        w, rec = b.world, []
        real = w.advance_to

        def advance(t, w=w, real=real):
            real(t)
            if hasattr(w, "gripper_q"):
                q = w.gripper_q()
            else:
                plant = w.task.station.plant
                q = plant.GetPositions(plant.GetMyContextFromRoot(w.root), w.task.station.gripper)
            rec.append((w.executor.phase(w.executor_context()), np.array(q)))

        w.advance_to = advance
        params = np.array([0.5, 0, 0, 0, 0, 1.0, 0, -0.5, 0])  # translation | roll delta | contact orientation
        out = b.execute(PrimitiveCommand(1, np.array([-0.03, 0.0, 0.03]), np.array([-1.0, 0.0, 0.0]), params))
        w.advance_to = real
        assert out.executed
        q_contact = next(q for p, q in rec if p == Phase.PUSH)
        q_end = next(q for p, q in rec if p == Phase.RETREAT)
        assert angle(gimbal_to_matrix(q_contact[3:]) @ zyx_to_matrix([0.0, -0.25 * np.pi, 0.0]).T) < 2.0
        roll = angle(gimbal_to_matrix(q_end[3:]) @ gimbal_to_matrix(q_contact[3:]).T)
        assert abs(roll - np.degrees(3 * cfg.rotation_scale)) < 9.0, (cls.__name__, roll)


def test_poke_strikes_the_cube_along_the_normal_in_both_engines(cube):
    """The poke runs in the twin too: both engines move the cube along the inward normal, further
    for a stronger strike. (They disagree on how far: measured 1.6 / 5.6 cm in Drake and 2.3 /
    10.7 cm in MuJoCo at strength -1 / +1; a 0.9 m/s strike's slide is where the two contact models
    part, unlike the slow push, which agrees within 5 mm.)"""
    cfg = PrimitiveConfig(primitives=("push", "poke"))
    for cls in (DrakeBackend, MujocoBackend):
        b = cls(Scenario(), PerceptionConfig(), cfg, 0.25)
        b.load_object(cube)
        moved = []
        for strength in (-1.0, 1.0):
            b.reset(_pose((0.0, 0.0, CUBE_HALF)), 0)
            x0 = b.object_pose()[:3, 3]
            out = b.execute(PrimitiveCommand(1, np.array([-0.03, 0.0, 0.03]), np.array([-1.0, 0.0, 0.0]),
                                             np.array([strength]), primitive=1))
            assert out.executed
            d = b.object_pose()[:3, 3] - x0
            assert abs(d[1]) < 3e-3 and abs(d[2]) < 3e-3
            moved.append(d[0])
        assert 0.01 < moved[0] < moved[1] - 0.02, (cls.__name__, moved)
