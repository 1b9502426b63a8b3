"""Convex decomposition with CoACD, capped so each object stays cheap to simulate.

Drake replaces a compliant mesh by its convex hull, so a non-convex object must be a set of
convex pieces; every piece is a contact geometry, and contact geometries cost speed.
"""

from __future__ import annotations

from dataclasses import dataclass

import coacd
import manifold3d
import numpy as np
import trimesh

from hacman_drake.objects.mesh_pipeline import from_manifold, to_manifold


@dataclass(frozen=True)
class DecomposeConfig:
    threshold: float = 0.04  # CoACD concavity threshold (fraction of the object size)
    max_pieces: int = 12
    preprocess_resolution: int = 40
    resolution: int = 1500
    mcts_iterations: int = 100
    convex_tolerance: float = 1e-3  # hull volume excess below which the mesh counts as convex
    weld_m: float = 2.5e-4  # hull vertices are snapped to this grid: Drake rejects sliver faces
    # Cap on vertices per convex piece (CoACD's decimation); None keeps CoACD's hulls as they are.
    # Contact cost grows with hull faces: on a 12-capsule compound, hulls of 84-155 vertices cost
    # 970 ms per simulated second of a drop, capped at 48 vertices 303 ms.
    max_hull_vertices: int | None = None
    # Run CoACD at this coarser threshold first; keep that result if it already uses all
    # max_pieces (a finer threshold would split more only to merge back to the cap, at up to 3x
    # the time), else decompose again at `threshold`. None: only `threshold`.
    coarse_threshold: float | None = None
    seed: int = 0


@dataclass
class Decomposition:
    pieces: list[trimesh.Trimesh]
    volume_error: float  # |vol(union of pieces) - vol(mesh)| / vol(mesh)
    method: str  # "convex" (mesh already convex) or "coacd"


def is_convex(mesh: trimesh.Trimesh, tol: float) -> bool:
    return abs(mesh.convex_hull.volume - mesh.volume) <= tol * mesh.volume


def clean_hull(vertices: np.ndarray, weld_m: float) -> trimesh.Trimesh:
    """Convex hull of vertices snapped to a grid, so no face is a near-degenerate sliver.

    Drake builds each compliant convex piece's pressure field from the hull's faces and throws
    ("Cannot instantiate plane from normal") on faces whose normal has vanishing length.
    """
    v = np.unique(np.round(np.asarray(vertices, float) / weld_m) * weld_m, axis=0)
    return trimesh.convex.convex_hull(v)


def union_volume(pieces: list[trimesh.Trimesh]) -> float:
    """Volume of the union of the pieces (they may overlap), by a manifold3d boolean."""
    ms = [manifold3d.Manifold.hull_points(np.asarray(p.vertices, np.float32)) for p in pieces]
    return float(manifold3d.Manifold.batch_boolean(ms, manifold3d.OpType.Add).volume())


def decompose(mesh: trimesh.Trimesh, cfg: DecomposeConfig) -> Decomposition:
    if is_convex(mesh, cfg.convex_tolerance):
        hull = clean_hull(mesh.vertices, cfg.weld_m)
        return Decomposition([hull], abs(hull.volume - mesh.volume) / mesh.volume, "convex")
    coacd.set_log_level("error")
    if cfg.coarse_threshold is not None and cfg.coarse_threshold > cfg.threshold:
        coarse = _coacd(mesh, cfg, cfg.coarse_threshold)
        if len(coarse.pieces) >= cfg.max_pieces:
            return coarse
    return _coacd(mesh, cfg, cfg.threshold)


def _coacd(mesh: trimesh.Trimesh, cfg: DecomposeConfig, threshold: float) -> Decomposition:
    parts = coacd.run_coacd(
        coacd.Mesh(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)),
        threshold=threshold,
        max_convex_hull=cfg.max_pieces,
        preprocess_mode="off",  # the input is already a checked closed manifold
        preprocess_resolution=cfg.preprocess_resolution,
        resolution=cfg.resolution,
        mcts_iterations=cfg.mcts_iterations,
        seed=cfg.seed,
        **({"decimate": True, "max_ch_vertex": cfg.max_hull_vertices} if cfg.max_hull_vertices else {}),
    )
    pieces = []
    for verts, faces in parts:
        piece = clean_hull(verts, cfg.weld_m)  # exact hull, consistent winding, no slivers
        if piece.volume > 1e-4 * mesh.volume:  # drop slivers that only add contact cost
            pieces.append(piece)
    if not pieces:
        raise ValueError("CoACD returned no pieces")
    err = abs(union_volume(pieces) - mesh.volume) / mesh.volume
    return Decomposition(pieces, err, "coacd")


def union_mesh(pieces: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """The pieces merged into one solid (used by tests and the preview)."""
    ms = [to_manifold(p) for p in pieces]
    return from_manifold(manifold3d.Manifold.batch_boolean(ms, manifold3d.OpType.Add))
