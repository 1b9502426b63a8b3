"""Convex decomposition: pieces are convex and their union matches the mesh volume."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from hacman_drake.objects.assets import load_visual
from hacman_drake.objects.dataset import load_spec, object_dirs
from hacman_drake.objects.decompose import DecomposeConfig, decompose, is_convex, union_volume
from hacman_drake.objects.families import FAMILIES, generate
from hacman_drake.objects.mesh_pipeline import MeshConfig, flatness, prepare
from hacman_drake.objects.stable_poses import OBJECTS_DIR


def _convex(p: trimesh.Trimesh) -> bool:
    return p.is_watertight and np.isclose(p.convex_hull.volume, p.volume, rtol=1e-6)


# box: the only error is welding hull vertices to the 0.25 mm grid
@pytest.mark.parametrize("category, seed, max_err", [("l_hook", 3, 0.02), ("notched_block", 7, 0.03), ("box", 1, 2e-3)])
def test_pieces_are_convex_and_cover_the_mesh(category, seed, max_err):
    solid = prepare(generate(category, seed), MeshConfig(), category)
    dec = decompose(solid, DecomposeConfig())
    assert 1 <= len(dec.pieces) <= DecomposeConfig().max_pieces
    assert all(_convex(p) for p in dec.pieces)
    assert dec.volume_error <= max_err
    assert np.isclose(union_volume(dec.pieces), solid.volume, rtol=max_err + 1e-9)
    if category != "box":
        assert not is_convex(solid, 1e-3) and dec.method == "coacd"


def test_every_family_generates_a_closed_solid_deterministically():
    for cat in FAMILIES:
        a, b = generate(cat, 11), generate(cat, 11)
        assert a.is_watertight and a.volume > 0, cat
        assert np.array_equal(a.vertices, b.vertices), cat
    assert len(FAMILIES) >= 12


def test_checked_in_pieces_are_convex_and_within_recorded_volume_error():
    names = [n for n in object_dirs() if n != "cube"]
    assert names, "no generated objects checked in"
    for name in names:
        d = OBJECTS_DIR / name
        pieces = [trimesh.load(p, force="mesh") for p in sorted(d.glob("piece_*.obj"))]
        spec = load_spec(name)
        assert len(pieces) == spec.convex_pieces and 1 <= len(pieces) <= 12, name
        assert all(_convex(p) for p in pieces), name
        visual = load_visual(d / "visual.obj")
        assert visual.is_watertight, name
        err = abs(union_volume(pieces) - visual.volume) / visual.volume
        assert err < 0.2, (name, err)  # thin-walled mugs/bowls are the worst at a 12-piece cap
        assert flatness(visual) <= 1.5 + 1e-6 or spec.split == "imported", name


def test_coarse_first_and_hull_cap():
    """Coarse CoACD is kept only when it fills the piece cap; hulls respect the vertex cap."""
    import trimesh

    from hacman_drake.objects.decompose import DecomposeConfig, decompose

    a = trimesh.creation.box([0.08, 0.03, 0.02])
    b = trimesh.creation.box([0.02, 0.03, 0.06])
    b.apply_translation([-0.03, 0, 0.02])
    ell = trimesh.boolean.union([a, b], engine="manifold")  # needs 2 pieces: under the cap of 12
    fine, coarse_first = decompose(ell, DecomposeConfig()), decompose(ell, DecomposeConfig(coarse_threshold=0.1))
    assert len(fine.pieces) < 12
    assert [p.vertices.tolist() for p in fine.pieces] == [p.vertices.tolist() for p in coarse_first.pieces]
    c1 = trimesh.creation.capsule(height=0.06, radius=0.012, count=[24, 24])
    c2 = c1.copy()
    c2.apply_transform(trimesh.transformations.rotation_matrix(1.2, [1, 0, 0]))
    cross = trimesh.boolean.union([c1, c2], engine="manifold")
    capped = decompose(cross, DecomposeConfig(max_pieces=2, coarse_threshold=0.1, max_hull_vertices=16))
    assert len(capped.pieces) == 2 and max(len(p.vertices) for p in capped.pieces) <= 16
