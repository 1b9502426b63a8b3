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
        # process=False: trimesh's processing silently drops non-finite vertices and their faces
        # (a corner cut off), so finiteness is checked on the file's own vertices first.
        loaded = trimesh.load(path, force="mesh", process=False)
    except Exception as err:  # trimesh raises many types for unreadable files
        raise MeshError(f"{path.name}: cannot be read as a mesh ({type(err).__name__}: {err})") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0 or len(loaded.vertices) < 4:
        raise MeshError(f"{path.name}: the file contains no triangles")
    bad = ~np.all(np.isfinite(loaded.vertices), axis=1)
    if bad.any():
        raise MeshError(f"{path.name}: {int(bad.sum())} of {len(bad)} vertices are NaN or infinite "
                        f"(first: vertex {int(np.argmax(bad)) + 1}); fix the file")
    loaded.process()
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
    """The closed solid a real-world mesh stands for: open, non-manifold and multi-part meshes too.

    Cheap and exact first: merge vertices, drop degenerate and duplicate faces, close every
    boundary loop (an open can top, a missing box face, a carton's gable end) with a fan, then
    take the union of the connected parts with manifold3d, so overlapping parts of a CAD export
    count their shared volume once. Where a part is still not a closed 2-manifold (edges shared by
    three faces, a zero-thickness fin, self-intersections), the whole mesh is voxelised, filled and
    re-surfaced by manifold3d's level set. manifold3d validates the result: it only accepts closed
    2-manifolds, which is what the mass computation and CoACD need.
    """
    mesh = mesh.copy()
    mesh.merge_vertices()
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) < 4:
        raise MeshError(f"{name}: fewer than 4 non-degenerate triangles")
    # parts = faces connected across manifold edges, so a fin on a seam is a part of its own
    with np.errstate(invalid="ignore", divide="ignore"):  # trimesh divides by a sheet's zero volume
        split = mesh.split(only_watertight=False) if not mesh.is_watertight or mesh.body_count > 1 else [mesh]
        split = [p if p.is_watertight else close_boundary_loops(p) for p in split]
        parts = [_closed_part(p) for p in split]
    if parts and all(p is not None for p in parts):
        m = manifold3d.Manifold.batch_boolean(parts, manifold3d.OpType.Add) if len(parts) > 1 else parts[0]
    else:
        m = _voxel_remesh(trimesh.util.concatenate(split), cfg, name)
    if m.status() != manifold3d.Error.NoError:
        raise MeshError(f"{name}: not a closed 2-manifold after repair ({m.status().name})")
    if m.is_empty():
        raise MeshError(f"{name}: no closed solid could be recovered (open or self-intersecting surface)")
    solid = from_manifold(m)
    if solid.volume <= 0 or not solid.is_volume:
        raise MeshError(f"{name}: cannot be repaired into a closed solid (zero or negative volume after repair)")
    return solid


def close_boundary_loops(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Close each closed loop of boundary edges with a triangle fan around its centroid.

    Works for holes of any size (trimesh's fill_holes only fills triangles and quads) and for
    meshes whose faces are not consistently wound: each fan triangle runs against the edge of the
    face it borders. Loops through a vertex where boundaries meet (more than two boundary edges)
    are left open; the voxel fallback handles those meshes. A non-planar hole gets a tent-shaped
    cap (a box missing two adjacent faces loses the wedge under it).
    """
    faces = np.asarray(mesh.faces)
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    boundary = directed[trimesh.grouping.group_rows(np.sort(directed, axis=1), require_count=1)]
    if len(boundary) == 0:
        return mesh
    owner = {(int(u), int(v)) for u, v in boundary}  # the direction each border face runs
    neighbours: dict[int, list[int]] = {}
    for u, v in boundary.tolist():
        neighbours.setdefault(u, []).append(v)
        neighbours.setdefault(v, []).append(u)
    verts = [np.asarray(mesh.vertices, float)]
    new_faces = [faces]
    n_verts = len(mesh.vertices)
    seen: set[int] = set()
    for start, nb in neighbours.items():
        if start in seen or len(nb) != 2:
            continue
        loop, prev, u = [start], None, start
        while True:
            seen.add(u)
            options = [w for w in neighbours[u] if w != prev]
            if len(neighbours[u]) != 2 or not options:
                loop = []
                break
            prev, u = u, options[0]
            if u == start:
                break
            if u in seen:
                loop = []
                break
            loop.append(u)
        if len(loop) < 3:
            continue  # an open chain (e.g. a fin's free edge) or a junction: not a simple hole
        c = n_verts
        verts.append(mesh.vertices[loop].mean(axis=0)[None])
        n_verts += 1
        for a, b in zip(loop, loop[1:] + loop[:1]):
            new_faces.append(np.array([[b, a, c]] if (a, b) in owner else [[a, b, c]]))
    if len(new_faces) == 1:
        return mesh
    out = trimesh.Trimesh(np.vstack(verts), np.vstack(new_faces), process=False)
    out.merge_vertices()
    return out


def _closed_part(part: trimesh.Trimesh) -> "manifold3d.Manifold | None":
    """One connected part as a Manifold if it is a closed, oriented 2-manifold; else None."""
    part = part.copy()
    trimesh.repair.fix_normals(part)
    if not (part.is_watertight and part.is_volume):
        return None
    try:
        m = to_manifold(part)
    except Exception:  # noqa: BLE001 - manifold3d rejects it: the voxel fallback decides
        return None
    return m if m.status() == manifold3d.Error.NoError and not m.is_empty() else None


def _voxel_remesh(mesh: trimesh.Trimesh, cfg: MeshConfig, name: str) -> manifold3d.Manifold:
    """A closed surface from a filled voxel grid (the Manifold/hjwdzh idea), re-surfaced by
    manifold3d's marching-tetrahedra level set of the lightly smoothed occupancy.

    A one-voxel closing seals gaps narrower than a voxel before the interior is filled, so a
    surface with small cracks or a non-manifold seam still gives its solid.
    """
    from scipy import ndimage

    pitch = float(mesh.extents.max()) / cfg.repair_voxels
    try:
        surface = mesh.voxelized(pitch)
    except Exception as err:  # noqa: BLE001 - trimesh raises many types on broken input
        raise MeshError(f"{name}: cannot be repaired into a closed solid ({type(err).__name__}: {err})") from None
    pad = 3
    occ = np.pad(np.asarray(surface.matrix, bool), pad)
    occ = ndimage.binary_closing(occ, structure=np.ones((3, 3, 3), bool), border_value=0)
    occ = ndimage.binary_fill_holes(occ)
    if not occ.any():
        raise MeshError(f"{name}: cannot be repaired into a closed solid (empty voxel fill)")
    field = ndimage.gaussian_filter(occ.astype(np.float64), sigma=0.6) - 0.5  # > 0 inside
    T = np.asarray(surface.transform, float)  # voxel index -> world (pitch scaling + origin)
    origin = T[:3, 3] - pad * pitch
    nx, ny, nz = field.shape
    flat = field.ravel().tolist()

    def sdf(x: float, y: float, z: float) -> float:  # trilinear interpolation of the field
        fx, fy, fz = (x - origin[0]) / pitch, (y - origin[1]) / pitch, (z - origin[2]) / pitch
        i, j, k = int(fx), int(fy), int(fz)
        if not (0 <= i < nx - 1 and 0 <= j < ny - 1 and 0 <= k < nz - 1):
            return -0.5
        tx, ty, tz = fx - i, fy - j, fz - k
        b = (i * ny + j) * nz + k
        c00 = flat[b] * (1 - tz) + flat[b + 1] * tz
        c01 = flat[b + nz] * (1 - tz) + flat[b + nz + 1] * tz
        c10 = flat[b + ny * nz] * (1 - tz) + flat[b + ny * nz + 1] * tz
        c11 = flat[b + ny * nz + nz] * (1 - tz) + flat[b + ny * nz + nz + 1] * tz
        return (c00 * (1 - ty) + c01 * ty) * (1 - tx) + (c10 * (1 - ty) + c11 * ty) * tx

    hi = origin + (np.array(field.shape) - 1) * pitch
    bounds = [*origin.tolist(), *hi.tolist()]
    m = manifold3d.Manifold.level_set(sdf, bounds, pitch)
    if m.is_empty():
        raise MeshError(f"{name}: cannot be repaired into a closed solid (empty voxel fill)")
    return m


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
