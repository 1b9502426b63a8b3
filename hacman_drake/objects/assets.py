"""One object from mesh to simulation-ready assets, written into a staging tree first.

A staging root mirrors the repository (`sdf/objects/`, `models/objects/`), so the SDF's
relative mesh URIs resolve the same way while the drop tests run in staging and after the
move into place. Nothing reaches the real folders until `commit_staged` runs.
"""

from __future__ import annotations

import fcntl
import os
import shutil
import tempfile
import time
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

import trimesh

from hacman_drake import REPO_ROOT
from hacman_drake.objects.decompose import DecomposeConfig, decompose
from hacman_drake.objects.mesh_pipeline import MeshConfig, flatness, mass_properties, prepare
from hacman_drake.objects.sdf_writer import ContactConfig, SdfObject, write_sdf
from hacman_drake.objects.stability import DropConfig, DropPool
from hacman_drake.objects.stable_poses import ObjectMeta, record_drops


@dataclass(frozen=True)
class PipelineConfig:
    mesh: MeshConfig = field(default_factory=MeshConfig)
    decompose: DecomposeConfig = field(default_factory=DecomposeConfig)
    contact: ContactConfig = field(default_factory=ContactConfig)
    drop: DropConfig = field(default_factory=DropConfig)


@dataclass
class Staged:
    meta: ObjectMeta
    unstable_fraction: float
    seconds: dict = field(default_factory=dict)  # wall time per stage: repair, decompose, drops


def staging_paths(root: Path, name: str) -> tuple[Path, Path]:
    """(object folder, SDF path) inside a staging root."""
    return root / "models" / "objects" / name, root / "sdf" / "objects" / f"{name}.sdf"


def final_paths(dest: Path, name: str) -> tuple[Path, Path]:
    """(object folder, SDF path) in a destination tree laid out like the repository."""
    return staging_paths(dest, name)


STAGING_PREFIX = ".staging-"
_LOCK = ".lock"


@contextmanager
def staging_root(dest: Path = REPO_ROOT) -> Iterator[Path]:
    """A temporary tree on the same filesystem as dest's models/ (so the final move is a rename).

    The tree holds an flock on its `.lock` for as long as the import lives; the kernel drops it
    when the process dies (even by kill -9 or a segfault in a native library), which is how
    `remove_stale_staging` tells a dead import's leftovers from a running one.
    """
    objects_dir = Path(dest) / "models" / "objects"
    created = [p for p in (objects_dir, objects_dir.parent) if not p.exists()]
    objects_dir.mkdir(parents=True, exist_ok=True)
    remove_stale_staging(dest)
    root = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=objects_dir))
    lock = open(root / _LOCK, "w")
    fcntl.flock(lock, fcntl.LOCK_EX)
    try:
        yield root
    finally:
        shutil.rmtree(root, ignore_errors=True)
        lock.close()
        for p in created:  # leave no empty folders behind after a failed import
            if p.is_dir() and not any(p.iterdir()):
                p.rmdir()


def remove_stale_staging(dest: Path = REPO_ROOT, min_age_s: float = 60.0) -> list[Path]:
    """Delete staging trees left by imports that died; returns what was removed.

    A tree whose lock can be taken belongs to no live process. A tree without a lock file (left
    by an older version, or caught between mkdtemp and the lock) counts as stale once it is
    `min_age_s` old.
    """
    removed = []
    for root in sorted((Path(dest) / "models" / "objects").glob(STAGING_PREFIX + "*")):
        if not root.is_dir():
            continue
        lock_path = root / _LOCK
        try:
            if lock_path.exists():
                with open(lock_path, "a") as lock:
                    try:
                        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    except BlockingIOError:
                        continue  # a live import holds it
                    shutil.rmtree(root, ignore_errors=True)
            elif time.time() - root.stat().st_mtime >= min_age_s:
                shutil.rmtree(root, ignore_errors=True)
            else:
                continue
        except FileNotFoundError:  # its owner finished and removed it meanwhile
            continue
        removed.append(root)
    return removed


def _export_obj(mesh: trimesh.Trimesh, path: Path) -> None:
    """Collision pieces: vertices and faces only (Drake takes their convex hull)."""
    text = trimesh.exchange.obj.export_obj(mesh, include_normals=False, include_texture=False, digits=6)
    path.write_text(text)


def export_visual(mesh: trimesh.Trimesh, path: Path) -> None:
    """Visual mesh with vertex normals, split at sharp edges. Normals are required: Drake's VTK
    renderer (the station's depth cameras) rejects an OBJ without them; shared normals across
    sharp edges would round off the box edges."""
    text = trimesh.exchange.obj.export_obj(mesh.smooth_shaded, include_normals=True, include_texture=False, digits=6)
    path.write_text(text)


def load_visual(path: Path) -> trimesh.Trimesh:
    """A visual OBJ back as the closed solid it was made from (vertices re-merged across normals)."""
    mesh = trimesh.load(path, force="mesh")
    mesh.merge_vertices(merge_norm=True, merge_tex=True)
    return mesh


def stage_object(
    raw: trimesh.Trimesh,
    name: str,
    category: str,
    root: Path,
    cfg: PipelineConfig,
    *,
    cylindrical: bool = False,
    source: str = "imported",
    generator: dict | None = None,
    unit_scale: float = 1.0,
    rgba: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0),
    drops: int = 100,
    drop_seed: int = 0,
    skip_drops_if_flat: float | None = None,
    dest: Path = REPO_ROOT,
    drop_workers: int = 1,
    progress: Callable[[int], None] | None = None,
) -> Staged:
    """Repair, scale, decompose, write SDF and meshes into `root`, then run the drop tests.

    Raises MeshError for unusable meshes before anything is written, and ValueError for a
    non-positive drop count (an object without stable poses would break `env.reset` later).
    If `skip_drops_if_flat` is set and the object is flatter than that, drops are skipped
    (the object will be filtered anyway) and its unstable fraction is reported as nan.
    """
    if int(drops) != drops or drops < 1:
        raise ValueError(f"the number of drops must be a positive integer, got {drops}")
    t0 = time.perf_counter()
    solid = prepare(raw, cfg.mesh, name, unit_scale)
    seconds = {"repair": time.perf_counter() - t0}
    with ExitStack() as stack:
        # Drop workers start now, so their Drake import overlaps the (single-threaded) decomposition.
        pool = stack.enter_context(DropPool(min(drop_workers, drops))) if drop_workers > 1 and drops > 1 else None
        t0 = time.perf_counter()
        dec = decompose(solid, cfg.decompose)
        seconds["decompose"] = time.perf_counter() - t0
        mp = mass_properties(solid, cfg.mesh.density_kg_m3)
        obj_dir, sdf_path = staging_paths(root, name)
        obj_dir.mkdir(parents=True, exist_ok=True)
        visual = obj_dir / "visual.obj"
        export_visual(solid, visual)
        pieces = []
        for k, piece in enumerate(dec.pieces):
            p = obj_dir / f"piece_{k:02d}.obj"
            _export_obj(piece, p)
            pieces.append(p)
        final_obj_dir, final_sdf = final_paths(Path(dest), name)
        sdf_obj = SdfObject(
            name=name,
            mass_kg=mp.mass_kg,
            inertia_com=mp.inertia_com,
            visual_path=final_obj_dir / visual.name,
            piece_paths=[final_obj_dir / p.name for p in pieces],
            rgba=rgba,
        )
        write_sdf(sdf_obj, sdf_path, uri_base=final_sdf.parent, contact=cfg.contact)
        flat = flatness(solid)
        meta = ObjectMeta(
            name=name,
            category=category,
            cylindrical=cylindrical,
            source=source,
            sdf=final_sdf.relative_to(Path(dest)).as_posix(),
            mass_kg=round(float(mp.mass_kg), 6),
            extent_m=[round(float(e), 6) for e in solid.extents],
            convex_pieces=len(pieces),
            volume_error=round(float(dec.volume_error), 5),
            decomposition=dec.method,
            flatness=round(float(flat), 4),
            volume_m3=float(f"{mp.volume_m3:.6e}"),
            generator=dict(generator or {}),
        )
        if skip_drops_if_flat is not None and flat > skip_drops_if_flat:
            meta.drops = {"n": 0, "skipped": "flat"}
            meta.save(obj_dir)
            return Staged(meta, float("nan"), seconds)
        t0 = time.perf_counter()
        result = record_drops(meta, obj_dir, sdf_path, drops, drop_seed, cfg.drop, pool=pool, progress=progress)
        seconds["drops"] = time.perf_counter() - t0
        return Staged(meta, result.unstable_fraction, seconds)


def commit_staged(root: Path, name: str, dest: Path = REPO_ROOT) -> None:
    """Move one staged object into models/objects and sdf/objects, replacing an older one."""
    obj_dir, sdf_path = staging_paths(root, name)
    final_obj_dir, final_sdf = final_paths(Path(dest), name)
    final_sdf.parent.mkdir(parents=True, exist_ok=True)
    if final_obj_dir.exists():
        old = root / f".old-{name}"
        os.replace(final_obj_dir, old)
    os.replace(obj_dir, final_obj_dir)
    os.replace(sdf_path, final_sdf)


def remove_object(name: str, dest: Path = REPO_ROOT) -> None:
    obj_dir, sdf = final_paths(Path(dest), name)
    shutil.rmtree(obj_dir, ignore_errors=True)
    sdf.unlink(missing_ok=True)

