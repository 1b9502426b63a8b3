"""Turn an arbitrary triangle mesh into a watertight, 10 cm, mass-annotated solid.

Every check raises `MeshError` with a one-line message a user can act on; the CLI prints
that line and exits without writing anything.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import manifold3d
import numpy as np
import trimesh


class MeshError(ValueError):
    """A mesh that cannot be made into a usable simulation object."""


@dataclass(frozen=True)
class MeshConfig:
    target_extent_m: float = 0.10  # largest axis-aligned extent after scaling (paper A.1)
    min_raw_extent: float = 0.005  # raw extents outside [min, max] mean wrong units (taken as metres)
    max_raw_extent: float = 5.0
    density_kg_m3: float = 500.0
    max_visual_faces: int = 4000  # keep the repo small; visuals only
    min_thickness_ratio: float = 0.02  # smallest/largest extent below this is a sheet, not a solid
    repair_voxels: int = 64  # voxel remesh resolution along the largest extent when repair fails


@dataclass(frozen=True)
class MassProperties:
    mass_kg: float
    volume_m3: float
    inertia_com: np.ndarray  # (3, 3) rotational inertia about the COM, mesh axes, kg m^2


def load_mesh(path: Path) -> trimesh.Trimesh:
    """Load any trimesh-readable file as one mesh (scenes are concatenated)."""
    path = Path(path)
    if not path.is_file():
        raise MeshError(f"{path}: no such file")
    try:
        loaded = trimesh.load(path, force="mesh", process=True)
    except Exception as err:  # trimesh raises many types for unreadable files
        raise MeshError(f"{path.name}: cannot be read as a mesh ({type(err).__name__}: {err})") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0 or len(loaded.vertices) < 4:
        raise MeshError(f"{path.name}: the file contains no triangles")
    return loaded


def to_manifold(mesh: trimesh.Trimesh) -> manifold3d.Manifold:
    m = manifold3d.Manifold(
        manifold3d.Mesh(
            vert_properties=np.asarray(mesh.vertices, np.float32),
            tri_verts=np.asarray(mesh.faces, np.uint32),
        )
    )
    return m


def from_manifold(m: manifold3d.Manifold) -> trimesh.Trimesh:
    out = m.to_mesh()
    return trimesh.Trimesh(np.asarray(out.vert_properties)[:, :3], np.asarray(out.tri_verts), process=True)


def check_units(mesh: trimesh.Trimesh, cfg: MeshConfig, name: str) -> None:
    """Reject meshes whose size says the units are wrong (mm read as m, or km-scale garbage)."""
    if not np.all(np.isfinite(mesh.vertices)):
        raise MeshError(f"{name}: vertices contain NaN or infinity")
    ext = mesh.extents
    largest = float(ext.max())
    if largest > cfg.max_raw_extent:
        raise MeshError(
            f"{name}: largest extent {largest:.4g} is over {cfg.max_raw_extent} m; wrong units? "
            f"(e.g. millimetres: pass --unit-scale 0.001)"
        )
    if largest < cfg.min_raw_extent:
        raise MeshError(
            f"{name}: largest extent {largest:.4g} is under {cfg.min_raw_extent} m; wrong units? "
            f"(pass --unit-scale to convert to metres)"
        )
    if float(ext.min()) < cfg.min_thickness_ratio * largest:
        raise MeshError(
            f"{name}: degenerate, extents {np.round(ext, 5).tolist()} make a sheet or a line, not a solid"
        )


def make_watertight(mesh: trimesh.Trimesh, cfg: MeshConfig, name: str) -> trimesh.Trimesh:
    """Repair cheaply first (merge, drop degenerate faces, fix winding); fall back to a voxel remesh.

    manifold3d then validates the result: it only accepts closed 2-manifolds, which is exactly
    what the mass computation and CoACD need.
    """
    mesh = mesh.copy()
    mesh.merge_vertices()
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) < 4:
        raise MeshError(f"{name}: fewer than 4 non-degenerate triangles")
    if not mesh.is_watertight:
        trimesh.repair.fill_holes(mesh)
    trimesh.repair.fix_normals(mesh)
    if not (mesh.is_watertight and mesh.is_volume):
        mesh = _voxel_remesh(mesh, cfg, name)
    try:
        m = to_manifold(mesh)
    except Exception as err:
        raise MeshError(f"{name}: not a manifold after repair ({err})") from None
    if m.status() != manifold3d.Error.NoError:
        raise MeshError(f"{name}: not a closed 2-manifold after repair ({m.status().name})")
    if m.is_empty():
        raise MeshError(f"{name}: no closed solid could be recovered (open or self-intersecting surface)")
    solid = from_manifold(m)
    if solid.volume <= 0 or not solid.is_volume:
        raise MeshError(f"{name}: zero or negative volume after repair")
    return solid


def _voxel_remesh(mesh: trimesh.Trimesh, cfg: MeshConfig, name: str) -> trimesh.Trimesh:
    """Watertight surface from a filled voxel grid: the Manifold (hjwdzh) idea, coarser."""
    pitch = float(mesh.extents.max()) / cfg.repair_voxels
    try:
        vox = mesh.voxelized(pitch).fill()
        out = vox.marching_cubes
    except Exception as err:
        raise MeshError(f"{name}: cannot be repaired into a closed solid ({err})") from None
    if len(out.faces) == 0:
        raise MeshError(f"{name}: cannot be repaired into a closed solid (empty voxel fill)")
    out.apply_transform(vox.transform)
    trimesh.repair.fix_normals(out)
    return out


def simplify(mesh: trimesh.Trimesh, max_faces: int) -> trimesh.Trimesh:
    """Decimate large meshes with manifold3d's simplify (stays watertight)."""
    if len(mesh.faces) <= max_faces:
        return mesh
    m = to_manifold(mesh)
    tol = float(mesh.extents.max()) * 1e-3
    for _ in range(12):
        s = m.simplify(tol)
        if s.num_tri() <= max_faces:
            return from_manifold(s)
        tol *= 1.6
    return from_manifold(s)


def normalise(mesh: trimesh.Trimesh, cfg: MeshConfig) -> trimesh.Trimesh:
    """Scale the largest axis-aligned extent to the target and put the centre of mass at the origin.

    The link frame is then the COM frame, so the SDF inertial pose is the identity.
    """
    mesh = mesh.copy()
    mesh.apply_scale(cfg.target_extent_m / float(mesh.extents.max()))
    mesh.apply_translation(-mesh.center_mass)
    return mesh


def mass_properties(mesh: trimesh.Trimesh, density: float) -> MassProperties:
    vol = float(mesh.volume)
    inertia = np.asarray(mesh.moment_inertia, float) * density  # trimesh: density 1, about COM
    return MassProperties(mass_kg=vol * density, volume_m3=vol, inertia_com=inertia)


def flatness(mesh: trimesh.Trimesh) -> float:
    """Second-smallest / smallest oriented-bounding-box extent (paper A.1: flat if > 1.5)."""
    e = np.sort(np.asarray(mesh.bounding_box_oriented.primitive.extents, float))
    return float(e[1] / e[0])


def prepare(mesh: trimesh.Trimesh, cfg: MeshConfig, name: str, unit_scale: float = 1.0) -> trimesh.Trimesh:
    """Raw mesh -> validated, watertight, simplified, 10 cm, COM-centred solid."""
    mesh = mesh.copy()
    if unit_scale != 1.0:
        mesh.apply_scale(unit_scale)
    check_units(mesh, cfg, name)
    solid = make_watertight(mesh, cfg, name)
    solid = simplify(solid, cfg.max_visual_faces)
    solid = normalise(solid, cfg)
    if solid.volume < 1e-3 * cfg.target_extent_m**3:
        raise MeshError(f"{name}: volume {solid.volume:.3g} m^3 after scaling to 10 cm is degenerate")
    return solid
