"""Episode set-up shared by the gym env and `hacman-drake run`: which object, where it starts, the goal.

One function draws everything from one generator in a fixed order, so the same seed gives the
same episode whichever loop runs it.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from hacman_drake.scenario import BinBounds


@dc.dataclass
class Episode:
    spec: object  # objects.dataset.ObjectSpec (already scaled when size randomisation is on)
    sampling_seed: int  # seeds the observer's point sampling
    X_WO0: np.ndarray  # initial object pose (4x4)
    X_WG: np.ndarray  # goal pose (4x4)
    scale: float = 1.0
    # Clutter (task/clutter.py): the scene objects' specs and their initial poses (4x4), in order.
    scene_specs: tuple = ()
    X_WS: tuple = ()


def scale_levels(scale_range: tuple[float, float], bins: int) -> np.ndarray:
    """The discrete sizes an env may draw: every level is one diagram, built once and cached."""
    lo, hi = scale_range
    return np.array([lo]) if hi <= lo or bins <= 1 else np.linspace(lo, hi, bins)


def scaled_spec(spec, scale: float, cache_dir):
    """`spec` at `scale`: its SDF rewritten with <scale> (no re-decomposition), stable poses lifted."""
    if scale == 1.0:
        return spec
    from hacman_drake.objects.dataset import scaled_sdf

    poses = np.array(spec.stable_poses, float)
    poses[:, 4:7] *= scale  # the geometry scales about the link origin
    return dc.replace(
        spec,
        name=f"{spec.name}@{scale:.3f}",
        sdf_path=scaled_sdf(spec, scale, cache_dir),
        stable_poses=poses,
        extent_m=np.asarray(spec.extent_m) * scale,
        mass_kg=spec.mass_kg * scale**3,
    )


def pose7_to_matrix(pose7: np.ndarray) -> np.ndarray:
    q = np.asarray(pose7[:4], float)
    R = RotationMatrix(Quaternion(q / np.linalg.norm(q)))
    return RigidTransform(R, np.asarray(pose7[4:7], float)).GetAsMatrix4()


def place(pose7: np.ndarray, xy: np.ndarray, yaw: float) -> np.ndarray:
    """A stable pose (resting on z = 0) moved to `xy` and turned by `yaw` about world z."""
    X = pose7_to_matrix(pose7)
    out = np.eye(4)
    out[:3, :3] = RotationMatrix(RollPitchYaw(0.0, 0.0, yaw)).matrix() @ X[:3, :3]
    out[:3, 3] = np.r_[xy, X[2, 3]]
    return out


def random_xy(bounds: BinBounds, margin: float, rng: np.random.Generator) -> np.ndarray:
    lo = np.asarray(bounds.lower[:2]) + margin
    hi = np.asarray(bounds.upper[:2]) - margin
    return rng.uniform(lo, hi)


def random_placement(poses: np.ndarray, bounds: BinBounds, margin: float, rng: np.random.Generator) -> np.ndarray:
    """A random stable pose at a random location and yaw in the bin (Appendix A.2)."""
    return place(poses[int(rng.integers(len(poses)))], random_xy(bounds, margin, rng), rng.uniform(-np.pi, np.pi))


def sample_episode(objects: list, task: str, bounds: BinBounds, placement_margin: float, planar_goal_range: float,
                   rng: np.random.Generator, scales: np.ndarray | None = None, scale_cache_dir=None) -> Episode:
    """planar: fixed start at the bin centre, goal a planar translation; 6d-fixed-init: fixed start,
    random stable goal; 6d: random stable start and goal. With several `scales`, the object's size
    is drawn among them (Appendix A.1's [0.8, 1.2] randomisation)."""
    spec = objects[int(rng.integers(len(objects)))] if len(objects) > 1 else objects[0]
    sampling_seed = int(rng.integers(2**31))
    scale = 1.0
    if scales is not None and len(scales) > 1:
        scale = float(scales[int(rng.integers(len(scales)))])
        spec = scaled_spec(spec, scale, scale_cache_dir)
    poses = np.asarray(spec.stable_poses, float)
    centre = np.zeros(2)
    if task == "planar":
        X0 = place(poses[0], centre, 0.0)
        XG = place(poses[0], rng.uniform(-planar_goal_range, planar_goal_range, 2), 0.0)
        return Episode(spec, sampling_seed, X0, XG, scale)
    XG = random_placement(poses, bounds, placement_margin, rng)
    if task == "6d-fixed-init":
        return Episode(spec, sampling_seed, place(poses[0], centre, 0.0), XG, scale)
    return Episode(spec, sampling_seed, random_placement(poses, bounds, placement_margin, rng), XG, scale)
