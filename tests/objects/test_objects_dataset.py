"""The env-facing API: object sets, split invariants, stable-pose caches, scaled SDF copies."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
import yaml
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from hacman_drake.objects.dataset import (
    SPLIT_FILE,
    SPLITS,
    ObjectSpec,
    load_object_set,
    load_split,
    object_dirs,
    scaled_sdf,
)
from objects_helpers import cube_face_up


def _load_body(sdf_path):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.002), builder)
    instances = Parser(plant).AddModels(str(sdf_path))
    plant.Finalize()
    assert len(instances) == 1
    bodies = plant.GetBodyIndices(instances[0])
    assert len(bodies) == 1
    body = plant.get_body(bodies[0])
    return plant, body


def test_single_cube_has_six_faces_of_stable_poses():
    (cube,) = load_object_set("single-cube")
    assert isinstance(cube, ObjectSpec) and cube.name == "cube" and cube.split == "single-cube"
    assert cube.sdf_path.name == "cube.sdf" and np.allclose(cube.extent_m, 0.06)
    p = cube.stable_poses
    assert p.ndim == 2 and p.shape[1] == 7 and len(p) >= 90
    assert np.allclose(np.linalg.norm(p[:, :4], axis=1), 1, atol=1e-9)
    assert np.allclose(p[:, 4:6], 0) and np.allclose(p[:, 6], 0.03, atol=1e-3)
    faces = Counter(cube_face_up(q) for q in p[:, :4])
    assert None not in faces and len(faces) == 6, faces


def test_split_invariants():
    splits = load_split()
    sizes = {s: len(splits[s]) for s in SPLITS}
    assert sizes == {"train": 32, "unseen-instance": 7, "unseen-category": 5}
    seen = Counter(n for s in splits.values() for n in s)
    assert max(seen.values()) == 1, "an object is in two splits"
    specs = {s: load_object_set(s) for s in SPLITS}
    train_cats = {o.category for o in specs["train"]}
    assert not train_cats & {o.category for o in specs["unseen-category"]}
    assert {o.category for o in specs["unseen-instance"]} <= train_cats
    assert all(o.split == s for s in SPLITS for o in specs[s])
    all_ = load_object_set("all")
    assert len(all_) == 44 and {o.name for o in all_} == {o.name for s in SPLITS for o in specs[s]}
    assert len({o.category for o in all_}) >= 12


def test_cylindrical_subset_matches_the_paper():
    """App. A.1: 9 train, 3 unseen-instance, 4 unseen-category objects, each inside its split."""
    cyl = load_object_set("cylindrical")
    assert len(cyl) == 16 and all(o.cylindrical for o in cyl)
    sizes = {}
    for s in SPLITS:
        part = load_object_set(f"cylindrical-{s}")
        assert all(o.split == s for o in part)
        sizes[s] = len(part)
    assert sizes == {"train": 9, "unseen-instance": 3, "unseen-category": 4}
    train_cats = {o.category for o in load_object_set("cylindrical-train")}
    assert {o.category for o in load_object_set("cylindrical-unseen-instance")} <= train_cats
    assert not {o.category for o in load_object_set("cylindrical-unseen-category")} & train_cats
    recorded = yaml.safe_load(SPLIT_FILE.read_text())
    assert sorted(n for v in recorded["cylindrical"].values() for n in v) == sorted(o.name for o in cyl)


def test_object_sets_and_unknown_names():
    (one,) = load_object_set(load_split()["train"][0])
    assert one.split == "train"
    with pytest.raises(KeyError) as err:
        load_object_set("no-such-set")
    assert "single-cube" in str(err.value) and "cube" in str(err.value)


def test_every_checked_in_object_loads_with_its_recorded_mass_and_pieces():
    for name in object_dirs():
        (spec,) = load_object_set(name)
        plant, body = _load_body(spec.sdf_path)
        assert body.name() == "base_link"
        assert np.isclose(body.default_mass(), spec.mass_kg, rtol=1e-4), name
        assert len(plant.GetCollisionGeometriesForBody(body)) == spec.convex_pieces, name
        assert len(spec.stable_poses) >= 1 and spec.stable_poses.shape[1] == 7, name
        assert np.allclose(spec.stable_poses[:, 4:6], 0), name
        assert np.isclose(spec.extent_m.max(), 0.10, atol=2e-3) or name == "cube", name


@pytest.mark.parametrize("which", ["cube", "mesh"])
def test_scaled_sdf_scales_mass_inertia_and_geometry(tmp_path, which):
    from hacman_drake.objects.stability import DropRig

    spec = load_object_set("single-cube")[0] if which == "cube" else load_object_set("train")[0]
    s = 1.2
    out = scaled_sdf(spec, s, tmp_path)
    assert out.parent == tmp_path
    _, body0 = _load_body(spec.sdf_path)
    _, body1 = _load_body(out)
    assert np.isclose(body1.default_mass(), s**3 * body0.default_mass(), rtol=1e-5)
    I0 = body0.default_spatial_inertia().CalcRotationalInertia().CopyToFullMatrix3()
    I1 = body1.default_spatial_inertia().CalcRotationalInertia().CopyToFullMatrix3()
    assert np.allclose(I1, s**5 * I0, rtol=1e-4, atol=1e-12)
    rig0, rig1 = DropRig(spec.sdf_path), DropRig(out)
    assert np.allclose(rig1.extent_m, s * rig0.extent_m, rtol=1e-4)
    assert len(rig1.plant.GetCollisionGeometriesForBody(rig1.body)) == spec.convex_pieces


def test_split_and_shapes_are_reproducible_from_the_seed():
    from hacman_drake.objects.build import BuildConfig, make_split, plan
    from hacman_drake.objects.families import generate
    from hacman_drake.objects.mesh_pipeline import MeshConfig, prepare
    from hacman_drake.objects.stable_poses import OBJECTS_DIR, ObjectMeta

    recorded = yaml.safe_load(SPLIT_FILE.read_text())
    splits = recorded["splits"]
    kept = {n: ObjectMeta.load(OBJECTS_DIR / n) for s in splits.values() for n in s}
    assert make_split(kept, BuildConfig(seed=recorded["seed"])) == {**splits, "cylindrical": recorded["cylindrical"]}
    jobs = {j.name: j for j in plan(BuildConfig(seed=recorded["seed"]))}
    for name in ("mug_02", "arch_00", "prism_00"):
        meta = kept[name]
        assert meta.generator == {"family": meta.category, "seed": jobs[name].instance_seed}
        solid = prepare(generate(meta.category, meta.generator["seed"]), MeshConfig(), name)
        assert np.isclose(solid.volume, meta.volume_m3, rtol=1e-4)
