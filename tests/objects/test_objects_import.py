"""Import: unusable meshes fail with one clear line and write nothing; a good mesh imports."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from hacman_drake.cli import main
from hacman_drake.objects.dataset import load_spec
from hacman_drake.objects.mesh_pipeline import MeshConfig, MeshError, mass_properties, prepare


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _bad_meshes(d: Path) -> dict[str, tuple[Path, str]]:
    """file -> expected fragment of the error line."""
    trimesh.creation.box([100, 60, 40]).export(d / "mm_box.obj")  # millimetres read as metres
    trimesh.creation.box([0.001, 0.002, 0.003]).export(d / "tiny.obj")
    sheet = trimesh.Trimesh([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0.1, 0.1, 0]], [[0, 1, 2], [1, 3, 2]])
    sheet.export(d / "sheet.obj")
    soup_v = np.random.default_rng(0).uniform(0, 0.1, (60, 3))
    trimesh.Trimesh(soup_v, np.arange(60).reshape(20, 3), process=False).export(d / "soup.obj")
    return {
        "mm_box": (d / "mm_box.obj", "wrong units"),
        "tiny": (d / "tiny.obj", "wrong units"),
        "empty": (_write(d / "empty.obj", ""), "no triangles"),
        "garbage": (_write(d / "garbage.stl", "not a mesh at all"), "no triangles"),
        "sheet": (d / "sheet.obj", "degenerate"),
        "collinear": (_write(d / "collinear.obj", "v 0 0 0\nv 0.05 0 0\nv 0.1 0 0\nv 0.02 0.05 0.04\n"
                                                  "f 1 2 3\nf 1 3 2\nf 2 3 1\nf 1 2 4\n"), "non-degenerate"),
        "soup": (d / "soup.obj", "closed solid"),
        "missing": (d / "missing.obj", "no such file"),
    }


def _all_files(root: Path) -> list[Path]:
    return sorted(p for p in root.rglob("*")) if root.exists() else []


@pytest.mark.parametrize("case", ["mm_box", "tiny", "empty", "garbage", "sheet", "collinear", "soup", "missing"])
def test_unusable_mesh_fails_with_one_line_and_writes_nothing(tmp_path, capsys, case):
    meshes = _bad_meshes(tmp_path)
    path, fragment = meshes[case]
    dest = tmp_path / "repo"
    dest.mkdir()
    rc = main(["objects", "import", str(path), "--category", "junk", "--root", str(dest), "--drops", "2"])
    err = capsys.readouterr().err
    assert rc == 1
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err and fragment in lines[0], lines[0]
    assert _all_files(dest) == []


def test_unit_scale_fixes_millimetres_and_import_writes_a_loadable_object(tmp_path, capsys):
    # An L-shaped solid in millimetres: non-convex, so it goes through CoACD.
    a = trimesh.creation.box([80, 30, 20])
    b = trimesh.creation.box([20, 30, 60])
    b.apply_translation([-30, 0, 20])
    mesh = trimesh.boolean.union([a, b], engine="manifold")
    src = tmp_path / "l_mm.stl"
    mesh.export(src)
    dest = tmp_path / "repo"
    rc = main(["objects", "import", str(src), "--category", "hook", "--name", "my_l", "--unit-scale", "0.001",
               "--root", str(dest), "--drops", "4", "--density", "800"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    spec = load_spec("my_l", root=dest / "models" / "objects", split_file=dest / "none.yaml")
    assert spec.sdf_path == (dest / "sdf" / "objects" / "my_l.sdf").resolve() and spec.sdf_path.is_file()
    assert spec.split == "imported" and spec.category == "hook"
    assert np.isclose(spec.extent_m.max(), 0.10, atol=1e-4)
    # mass from the scaled volume: (8*3*2 + 2*3*6 - overlap 2*3*2) cm^3 scaled by (10/8)^3, at 800 kg/m^3
    vol = (80 * 30 * 20 + 20 * 30 * 60 - 20 * 30 * 20) * 1e-9 * (0.10 / 0.08) ** 3
    assert np.isclose(spec.mass_kg, 800 * vol, rtol=1e-3)
    assert 2 <= spec.convex_pieces <= 12
    assert spec.stable_poses.shape[1] == 7 and len(spec.stable_poses) >= 3
    assert not any(p.name.startswith(".staging") for p in (dest / "models" / "objects").iterdir())
    # a second import of the same name is refused without --force
    rc = main(["objects", "import", str(src), "--category", "hook", "--name", "my_l", "--unit-scale", "0.001",
               "--root", str(dest), "--drops", "1"])
    assert rc == 1 and "exists" in capsys.readouterr().err


def test_prepare_scales_to_10cm_centres_com_and_gives_box_inertia():
    box = trimesh.creation.box([0.4, 0.2, 0.2])
    box.apply_translation([1.0, 2.0, 3.0])
    solid = prepare(box, MeshConfig(), "box")
    assert np.allclose(solid.extents, [0.1, 0.05, 0.05], atol=1e-6)
    assert np.allclose(solid.center_mass, 0, atol=1e-9)
    mp = mass_properties(solid, 1000.0)
    m = 1000.0 * 0.1 * 0.05 * 0.05
    assert np.isclose(mp.mass_kg, m)
    expect = m / 12 * np.array([0.05**2 + 0.05**2, 0.1**2 + 0.05**2, 0.1**2 + 0.05**2])
    assert np.allclose(np.diag(mp.inertia_com), expect, rtol=1e-6)


def test_open_mesh_is_repaired_into_a_closed_solid():
    # a box with one face removed: the cheap repair closes it
    box = trimesh.creation.box([0.1, 0.08, 0.06])
    open_box = trimesh.Trimesh(box.vertices, box.faces[2:], process=False)
    assert not open_box.is_watertight
    solid = prepare(open_box, MeshConfig(), "open")
    assert solid.is_watertight and np.isclose(solid.volume, 0.1 * 0.08 * 0.06, rtol=1e-3)


def test_mesh_error_is_a_value_error():
    assert issubclass(MeshError, ValueError)
