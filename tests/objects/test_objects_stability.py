"""Drop tests: deterministic, physical resting poses, and every object rests stably on a table."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from hacman_drake.objects.dataset import load_object_set, object_dirs
from hacman_drake.objects.stability import DropRig
from objects_helpers import cube_face_up


def _rests(rig: DropRig, pose: np.ndarray, seconds: float = 1.0) -> float:
    """Place the object in a cached stable pose on the table; return how far it moved (m).

    Placed at exactly the recorded pose: that is the rig's contact equilibrium, so an object in
    neutral equilibrium (a cylinder on its side) gets no kick to roll away on.
    """
    q, p = pose[:4], pose[4:].copy()
    from pydrake.math import RigidTransform
    from pydrake.common.eigen_geometry import Quaternion

    rig.context.SetTimeStateAndParametersFrom(rig.default_state)
    rig.plant.SetFreeBodyPose(rig.plant_context, rig.body, RigidTransform(Quaternion(q), p))
    rig.simulator.Initialize()
    rig.simulator.AdvanceTo(seconds)
    X = rig.body.EvalPoseInWorld(rig.plant_context)
    V = rig.body.EvalSpatialVelocityInWorld(rig.plant_context)
    assert np.linalg.norm(V.translational()) < 0.005
    return float(np.linalg.norm(X.translation() - p))


def test_drops_are_deterministic_and_cube_lands_on_faces():
    (cube,) = load_object_set("single-cube")
    rig = DropRig(cube.sdf_path)
    a, b = rig.run(12, seed=5), rig.run(12, seed=5)
    assert np.array_equal(a.poses, b.poses) and a.stable.all()
    faces = Counter(cube_face_up(q) for q in a.stable_poses()[:, :4])
    assert None not in faces and len(faces) >= 3  # 12 seeded drops reach several of the 6 faces
    assert np.allclose(a.poses[:, 6], 0.03, atol=1e-3)


def _check_rests(name: str, n_poses: int) -> None:
    (spec,) = load_object_set(name)
    rig = DropRig(spec.sdf_path)
    idx = np.linspace(0, len(spec.stable_poses) - 1, n_poses).round().astype(int)
    for i in idx:
        moved = _rests(rig, spec.stable_poses[i])
        assert moved < 0.002, (name, int(i), moved)


@pytest.mark.parametrize("name", ["cube", "mug_00", "box_01", "pipe_00"])
def test_sample_objects_rest_stably(name):
    if name not in object_dirs():
        pytest.skip(f"{name} not in the checked-in set")
    _check_rests(name, 2)


def _collect(check, n_poses: int) -> list[str]:
    failures = []
    for name in object_dirs():
        try:
            check(name, n_poses)
        except AssertionError as err:
            failures.append(f"{name}: {err}")
    return failures


@pytest.mark.slow
def test_every_object_rests_stably_in_its_stable_poses():
    failures = _collect(_check_rests, 3)
    assert not failures, "\n".join(failures)


def _rests_in_station(name: str, n_poses: int, seconds: float = 1.0) -> None:
    """The object in the station (table, bin, gripper, cameras; its plant settings) stays put."""
    station_mod = pytest.importorskip("hacman_drake.station.builder")
    from hacman_drake.scenario import Scenario
    from pydrake.common.eigen_geometry import Quaternion
    from pydrake.math import RigidTransform
    from pydrake.systems.analysis import Simulator

    (spec,) = load_object_set(name)
    station = station_mod.MakeStation(Scenario(object_sdf=str(spec.sdf_path)))
    sim = Simulator(station.diagram)
    ctx = sim.get_mutable_context()
    plant_ctx = station.plant.GetMyMutableContextFromRoot(ctx)
    home = np.asarray(station.scenario.gripper_home, float)  # gripper parked above the bin, holding still
    station.plant.SetPositions(plant_ctx, station.gripper, home)
    station.diagram.GetInputPort("gripper.desired_state").FixValue(ctx, np.concatenate([home, np.zeros(6)]))
    start = ctx.Clone()
    for i in np.linspace(0, len(spec.stable_poses) - 1, n_poses).round().astype(int):
        ctx.SetTimeStateAndParametersFrom(start)
        q, p = spec.stable_poses[i, :4], spec.stable_poses[i, 4:].copy()
        p[2] += 0.0005
        station.plant.SetFreeBodyPose(plant_ctx, station.object_body, RigidTransform(Quaternion(q), p))
        sim.Initialize()
        sim.AdvanceTo(seconds)
        X = station.object_body.EvalPoseInWorld(plant_ctx)
        moved = float(np.linalg.norm(X.translation() - p))
        assert moved < 0.005, (name, int(i), round(moved, 4))


def test_cube_and_a_mesh_object_rest_in_the_station():
    _rests_in_station("cube", 2)
    mesh_objects = [n for n in object_dirs() if n != "cube"]
    if mesh_objects:
        _rests_in_station(mesh_objects[0], 2)


@pytest.mark.slow
def test_every_object_rests_in_the_station():
    """Placed at a recorded stable pose in the station (lagged 10 ms), every object stays put. With
    the SDF's 3 s/m dissipation 12 of 70 drifted 5-19 mm; the station's 10 s/m object dissipation
    (Scenario.object_dissipation, models/benchmarks/env.md) damps edge landings as at 2 ms."""
    failures = _collect(_rests_in_station, 3)
    assert not failures, f"{len(failures)} objects move in the station:\n" + "\n".join(failures)


def test_drops_ended_early_give_the_same_outcome(monkeypatch):
    """Ending a drop once no stillness window can pass any more changes when the outcome is
    known, not the outcome. A short settle time makes many drops
    still moving at the deadline, so the early ending is exercised."""
    from dataclasses import replace

    from hacman_drake.objects.stability import DropConfig

    (cube,) = load_object_set("single-cube")
    cfg = replace(DropConfig(), settle_s=0.45, still_for_s=0.25)
    rig = DropRig(cube.sdf_path, cfg)
    calls = []
    original = DropRig._cannot_settle
    monkeypatch.setattr(DropRig, "_cannot_settle", lambda self, h, t: calls.append(original(self, h, t)) or calls[-1])
    early = rig.run(10, seed=2)
    assert any(calls), "no drop was ended early: the test does not exercise the rule"
    monkeypatch.setattr(DropRig, "_cannot_settle", lambda self, h, t: False)
    full = rig.run(10, seed=2)
    assert 0 < full.stable.sum() < 10
    np.testing.assert_array_equal(early.stable, full.stable)
    np.testing.assert_array_equal(early.stable_poses(), full.stable_poses())
