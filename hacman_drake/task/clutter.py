"""Cluttered bins (paper, Appendix C): which other objects share the bin, and where they start.

Scene objects are obstacles the policy may push aside; only the target has a goal. Each world
(one diagram per target object, built once and cached) holds a fixed choice of scene objects,
drawn once per target from the object set; their poses are drawn per episode, from a stream of
their own keyed by the episode (so clutter leaves the episodes' targets and goals as they are), by
rejection sampling of xy footprints: every scene object lies at a random
stable pose fully inside the bin, clear of the target's start pose and of each other.

A footprint is the convex hull, in the table plane, of the object's collision vertices at its
pose. Objects resting on the table overlap only if their footprints do, so footprints that keep
a clearance apart cannot interpenetrate (concave objects are treated as their hull: safe).
"""

from __future__ import annotations

import dataclasses as dc
import functools
import zlib
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull

from hacman_drake.scenario import BinBounds
from hacman_drake.station.parking import parking_pose  # noqa: F401 (part of the clutter API)
from hacman_drake.task.episodes import Episode, random_placement


class ClutterError(RuntimeError):
    """The scene objects do not fit in the bin without overlapping (too many or too large)."""


def base_name(name: str) -> str:
    """An object's name without the size level a scaled copy carries (`mug_01@1.100` -> `mug_01`)."""
    return name.split("@", 1)[0]


def choose_scene_objects(target, objects: list, k: int, seed: int = 0) -> tuple:
    """K scene-object specs for a world whose target is `target`: other objects of the set where it
    has enough (without repeats), else copies drawn with repeats (the single-cube set: more cubes).
    Deterministic in (seed, target name), so every worker builds the same world for a target."""
    if k <= 0:
        return ()
    name = base_name(target.name)
    pool = [o for o in objects if base_name(o.name) != name] or list(objects)
    rng = np.random.default_rng([int(seed), zlib.crc32(name.encode())])
    picks = rng.choice(len(pool), size=k, replace=len(pool) < k)
    return tuple(pool[int(i)] for i in picks)


@functools.lru_cache(maxsize=256)
def _collision_vertices_cached(sdf_path: str) -> np.ndarray:
    from hacman_drake.twin.scene import parse_sdf  # plain XML: the SDF subset the project writes

    model = parse_sdf(sdf_path)
    points = []
    for link in model.links:
        for g in link.geoms:
            if not g.collision:
                continue
            if g.kind == "box":
                corners = 0.5 * g.size * np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
            elif g.kind == "sphere":  # a bounding cube of the sphere: conservative
                corners = g.size[0] * np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
            elif g.kind == "cylinder":
                r, h = g.size
                ang = np.linspace(0, 2 * np.pi, 16, endpoint=False)
                ring = np.c_[r * np.cos(ang) / np.cos(np.pi / 16), r * np.sin(ang) / np.cos(np.pi / 16)]
                corners = np.r_[np.c_[ring, np.full(16, -h / 2)], np.c_[ring, np.full(16, h / 2)]]
            else:
                import trimesh

                corners = np.asarray(trimesh.load(g.mesh_path, force="mesh").vertices, float) * g.mesh_scale
            points.append(corners @ g.pose.R.T + g.pose.xyz)
            # (link poses are the identity for the single-link objects the dataset writes)
    if not points:
        raise ValueError(f"{sdf_path}: no collision geometry to place")
    v = np.concatenate(points)
    return v[ConvexHull(v).vertices] if len(v) > 8 else v


def collision_vertices(sdf_path: str | Path) -> np.ndarray:
    """Vertices (M, 3) of the convex hull of the object's collision geometry, in its link frame."""
    return _collision_vertices_cached(str(Path(sdf_path).resolve()))


def footprint(vertices_m3: np.ndarray, X_WO: np.ndarray) -> np.ndarray:
    """The xy convex polygon (P, 2), counter-clockwise, the object covers at pose X_WO."""
    xy = (vertices_m3 @ X_WO[:3, :3].T + X_WO[:3, 3])[:, :2]
    return xy[ConvexHull(xy).vertices]


def polygons_overlap(a: np.ndarray, b: np.ndarray, clearance: float = 0.0) -> bool:
    """Separating-axis test of two convex polygons grown by `clearance` (the gap they must keep)."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.c_[edges[:, 1], -edges[:, 0]]
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
        pa, pb = a @ normals.T, b @ normals.T  # (P, E) projections on every edge normal
        if np.any((pa.min(0) > pb.max(0) + clearance) | (pb.min(0) > pa.max(0) + clearance)):
            return False
    return True


def inside_bin(poly: np.ndarray, bounds: BinBounds, clearance: float) -> bool:
    lo = np.asarray(bounds.lower[:2]) + clearance
    hi = np.asarray(bounds.upper[:2]) - clearance
    return bool(np.all(poly >= lo) and np.all(poly <= hi))


def sample_scene_poses(scene_specs, target_spec, X_WO0: np.ndarray, bounds: BinBounds, rng: np.random.Generator,
                       clearance: float = 0.01, tries: int = 200, restarts: int = 20) -> list[np.ndarray]:
    """Poses (4x4) for `scene_specs`: random stable poses, yaw and xy anywhere in the bin, each
    footprint inside the bin walls and `clearance` away from the target's start and from the
    scene objects placed before it. Scene objects are placed in order, each tried up to `tries`
    times; a dead end restarts the whole placement (up to `restarts` times), then ClutterError."""
    if not scene_specs:
        return []
    taken0 = [footprint(collision_vertices(target_spec.sdf_path), X_WO0)]
    for _ in range(restarts):
        taken, poses = list(taken0), []
        for spec in scene_specs:
            verts = collision_vertices(spec.sdf_path)
            stable = np.asarray(spec.stable_poses, float)
            for _ in range(tries):
                X = random_placement(stable, bounds, 0.0, rng)
                poly = footprint(verts, X)
                if inside_bin(poly, bounds, clearance) and not any(polygons_overlap(poly, t, clearance) for t in taken):
                    poses.append(X)
                    taken.append(poly)
                    break
            else:
                break
        if len(poses) == len(scene_specs):
            return poses
    raise ClutterError(f"could not place {len(scene_specs)} scene objects in the bin without overlap "
                       f"({restarts} attempts of {tries} tries each); use fewer scene objects")


# The clutter's generator: its own stream keyed by the episode's sampling seed, so the same seed
# gives the same target, start and goal whatever the number of scene objects (paired comparisons).
CLUTTER_STREAM = 0xC1


def clutter_rng(episode: Episode, scene_seed: int = 0) -> np.random.Generator:
    return np.random.default_rng([int(episode.sampling_seed), CLUTTER_STREAM, int(scene_seed)])


def with_clutter(episode: Episode, pool: list, k: int, bounds: BinBounds, seed: int = 0,
                 clearance: float = 0.01) -> Episode:
    """`episode` with K scene objects from `pool` (chosen per target, see choose_scene_objects) at
    poses drawn from the episode's own clutter stream (`clutter_rng`): the episode's draws, and
    every later episode's, are those without clutter. Unchanged for K = 0."""
    if k <= 0:
        return episode
    specs = choose_scene_objects(episode.spec, pool, k, seed)
    poses = sample_scene_poses(specs, episode.spec, episode.X_WO0, bounds, clutter_rng(episode, seed), clearance)
    return dc.replace(episode, scene_specs=specs, X_WS=tuple(poses))
