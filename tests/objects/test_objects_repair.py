"""Real-world meshes: open, non-manifold and multi-part meshes are repaired into the solid they
stand for; non-finite vertices and non-positive drop counts are refused; a killed import's
staging tree is cleaned up."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh

from hacman_drake import REPO_ROOT
from hacman_drake.cli import main
from hacman_drake.objects.assets import PipelineConfig, remove_stale_staging, stage_object, staging_root
from hacman_drake.objects.dataset import load_spec
from hacman_drake.objects.mesh_pipeline import MeshConfig, prepare
from open_meshes import (OPEN_MESHES, box_missing_faces, carton_volume, milk_carton, open_bottle, open_can,
                         overlapping_parts, overlapping_parts_volume)


def _scaled(volume: float, mesh: trimesh.Trimesh) -> float:
    """A raw volume after the pipeline's scaling of the largest extent to 10 cm."""
    return volume * (0.10 / float(mesh.extents.max())) ** 3


def _closed_bottle_volume() -> float:
    profile = np.array([[0.0, 0.0], [0.035, 0.0], [0.036, 0.12], [0.03, 0.15], [0.012, 0.175], [0.012, 0.2], [0.0, 0.2]])
    return float(trimesh.creation.revolve(profile, sections=40).volume)


@pytest.mark.parametrize(
    "make, expected, rtol",
    [
        (open_can, lambda m: trimesh.creation.cylinder(radius=0.033, height=0.12, sections=48).volume, 1e-3),
        (open_bottle, lambda m: _closed_bottle_volume(), 1e-3),
        (overlapping_parts, lambda m: overlapping_parts_volume(), 1e-3),  # the overlap counted once
        (milk_carton, lambda m: carton_volume(), 0.10),  # non-manifold fin: the voxel path
    ],
    ids=["open_can", "open_bottle", "overlapping_parts", "milk_carton"],
)
def test_open_and_multipart_meshes_become_their_solid(make, expected, rtol):
    mesh = make()
    assert not mesh.is_watertight or mesh.body_count > 1
    solid = prepare(mesh, MeshConfig(), "x")
    assert solid.is_watertight and solid.is_volume
    assert np.isclose(solid.extents.max(), 0.10, atol=1e-4)
    np.testing.assert_allclose(solid.volume, _scaled(expected(mesh), mesh), rtol=rtol)


def test_box_missing_two_faces_is_closed():
    mesh = box_missing_faces()
    solid = prepare(mesh, MeshConfig(), "x")
    assert solid.is_watertight and solid.is_volume
    full = _scaled(0.1 * 0.07 * 0.05, mesh)  # the 6-edge, non-planar hole gets a tent-shaped cap
    assert 0.7 * full < solid.volume <= full * (1 + 1e-6)


@pytest.mark.parametrize("name", ["open_can", "milk_carton"])
def test_open_meshes_import_as_objects(tmp_path, capsys, name):
    src = tmp_path / f"{name}.obj"
    OPEN_MESHES[name]().export(src)
    dest = tmp_path / "repo"
    rc = main(["objects", "import", str(src), "--category", name, "--root", str(dest), "--drops", "3",
               "--workers", "1"])
    err = capsys.readouterr().err
    assert rc == 0, err
    spec = load_spec(name, root=dest / "models" / "objects", split_file=dest / "none.yaml")
    assert spec.sdf_path.is_file() and spec.mass_kg > 0.01 and len(spec.stable_poses) >= 1


def _write_bad_vertex(path: Path, value: str) -> Path:
    path.write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nv %s 0.1 0.1\n"
                    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\nf 2 5 3\n" % value)
    return path


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_non_finite_vertices_are_refused(tmp_path, capsys, value):
    src = _write_bad_vertex(tmp_path / "bad.obj", value)
    dest = tmp_path / "repo"
    dest.mkdir()
    rc = main(["objects", "import", str(src), "--category", "junk", "--root", str(dest), "--drops", "2"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1 and "NaN or infinite" in err[0] and "vertex 5" in err[0]
    assert list(dest.rglob("*")) == []


@pytest.mark.parametrize("flag, value, message", [("--workers", "0", "--workers must be auto or an integer >= 1"),
                                                  ("--max-pieces", "0", "--max-pieces must be >= 1")])
def test_bad_worker_and_piece_counts_are_refused(tmp_path, capsys, flag, value, message):
    src = tmp_path / "box.obj"
    trimesh.creation.box([0.1, 0.06, 0.04]).export(src)
    rc = main(["objects", "import", str(src), "--category", "box", "--root", str(tmp_path / "repo"), flag, value])
    assert rc == 1 and message in capsys.readouterr().err


@pytest.mark.parametrize("drops", ["0", "-5"])
def test_non_positive_drop_counts_are_refused(tmp_path, capsys, drops):
    src = tmp_path / "box.obj"
    trimesh.creation.box([0.1, 0.06, 0.04]).export(src)
    dest = tmp_path / "repo"
    dest.mkdir()
    rc = main(["objects", "import", str(src), "--category", "box", "--root", str(dest), "--drops", drops])
    err = capsys.readouterr().err
    assert rc == 1 and "--drops must be >= 1" in err
    assert list(dest.rglob("*")) == []
    with staging_root(dest) as root, pytest.raises(ValueError, match="positive integer"):
        stage_object(trimesh.creation.box([0.1, 0.06, 0.04]), "box", "box", root, PipelineConfig(), drops=int(drops))


_HOLD = """
import sys, time
from pathlib import Path
from hacman_drake.objects.assets import staging_root
with staging_root(Path(sys.argv[1])) as root:
    (root / "models" / "objects" / "half_written").mkdir(parents=True)
    print(root, flush=True)
    time.sleep(600)
"""


def test_killed_import_leaves_staging_that_the_next_start_removes(tmp_path, capsys):
    dest = tmp_path / "repo"
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT))
    dead = subprocess.Popen([sys.executable, "-c", _HOLD, str(dest)], stdout=subprocess.PIPE, text=True, env=env)
    live = subprocess.Popen([sys.executable, "-c", _HOLD, str(dest)], stdout=subprocess.PIPE, text=True, env=env)
    try:
        dead_root, live_root = Path(dead.stdout.readline().strip()), Path(live.stdout.readline().strip())
        dead.send_signal(signal.SIGKILL)  # as kill -9: no cleanup runs
        dead.wait(10)
        assert dead_root.is_dir() and dead_root.name.startswith(".staging-")
        src = tmp_path / "box.obj"
        trimesh.creation.box([0.1, 0.06, 0.04]).export(src)
        rc = main(["objects", "import", str(src), "--category", "box", "--root", str(dest), "--drops", "1"])
        captured = capsys.readouterr()
        assert rc == 0, captured.err
        assert not dead_root.exists() and "did not finish" in captured.err
        assert live_root.is_dir()  # a running import's tree is left alone
        assert remove_stale_staging(dest) == []
    finally:
        for p in (dead, live):
            if p.poll() is None:
                p.kill()
                p.wait(10)


def test_staging_trees_are_gitignored():
    probe = "models/objects/.staging-abc123/models/objects/x/visual.obj"
    out = subprocess.run(["git", "check-ignore", "-q", probe], cwd=REPO_ROOT)
    assert out.returncode == 0


def test_parallel_drops_show_progress_and_match_a_serial_run(tmp_path, capsys):
    from hacman_drake.objects.stability import run_drops

    src = tmp_path / "l.obj"
    a = trimesh.creation.box([0.08, 0.03, 0.02])
    b = trimesh.creation.box([0.02, 0.03, 0.06])
    b.apply_translation([-0.03, 0, 0.02])
    trimesh.util.concatenate([a, b]).export(src)  # two overlapping parts, as a CAD export
    dest = tmp_path / "repo"
    rc = main(["objects", "import", str(src), "--category", "hook", "--root", str(dest), "--drops", "6",
               "--workers", "2", "--progress", "on", "--seed", "3"])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert "drop tests" in err and "6/6" in err  # the bar
    spec = load_spec("l", root=dest / "models" / "objects", split_file=dest / "none.yaml")
    serial = run_drops(spec.sdf_path, 6, 3, workers=1)
    np.testing.assert_array_equal(spec.stable_poses, serial.stable_poses())
