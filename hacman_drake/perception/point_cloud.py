"""Depth images to the fixed-size, segmented, normal-carrying point set the policy observes.

Pure numpy/Open3D functions so the Drake observer system, the MuJoCo twin and the hardware path
all run the very same code. Shapes: `_hw` images, `_m3` clouds of M points, `_n` fixed-size sets.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import open3d as o3d

from hacman_drake.perception.observation import Observation

# Drake's label for pixels that see no geometry, and for geometry without a label.
LABEL_EMPTY = 32766
LABEL_DONT_CARE = 32764


@dc.dataclass
class PerceptionConfig:
    """How clouds are built and sampled (Appendix A.4 of the paper: 5 mm object, 2 cm background voxels)."""

    object_voxel: float = 0.005
    background_voxel: float = 0.02
    num_object_points: int = 400
    num_background_points: int = 400
    normal_radius: float = 0.015
    normal_max_nn: int = 30
    # Pixels with depth beyond this are dropped (table far behind the bin, background walls).
    max_depth: float = 1.8
    # Background pixels are back-projected on a grid with this stride (object pixels all): at 2 cm
    # voxels the background has ~10 pixels per voxel edge, so a stride of 2 loses nothing.
    background_pixel_stride: int = 2
    # Observation noise for robustness studies (off by default): square depth dropout patches per
    # camera image, and Gaussian noise (std, metres) on every observed point.
    depth_dropout_patches: int = 0
    depth_dropout_size: int = 12
    point_noise_std: float = 0.0


@dc.dataclass
class CameraFrame:
    """One camera's images with the geometry to lift them into the world frame."""

    depth_hw: np.ndarray  # float32 metres; non-finite or 0 where invalid
    K: np.ndarray  # 3x3 intrinsics
    X_WC: np.ndarray  # 4x4 camera pose in world
    label_hw: np.ndarray | None = None  # int labels (simulation only)

    @property
    def position_W(self) -> np.ndarray:
        return self.X_WC[:3, 3]


def _lift(frame: CameraFrame, max_depth: float, keep_hw: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """World coordinates (3, M: one contiguous row per axis, cheap to crop) of the valid depth
    pixels (only where `keep_hw`, if given), and their flat pixel indices."""
    depth = np.asarray(frame.depth_hw, dtype=np.float32)
    h = depth.shape[0]
    flat = depth.reshape(-1)
    w = len(flat) // h
    ok = (flat > 0.0) & (flat < max_depth)  # NaN and +-inf compare False: no isfinite pass needed
    if keep_hw is not None:
        ok &= keep_hw.reshape(-1)
    idx = np.flatnonzero(ok)
    z = flat[idx].astype(np.float64)
    v, u = np.divmod(idx, w)
    K = frame.K
    x = (u - K[0, 2]) * z / K[0, 0]
    y = (v - K[1, 2]) * z / K[1, 1]
    R, t = frame.X_WC[:3, :3], frame.X_WC[:3, 3]
    p_W = np.empty((3, len(idx)))
    for i in range(3):
        np.multiply(x, R[i, 0], out=p_W[i])
        p_W[i] += R[i, 1] * y
        p_W[i] += R[i, 2] * z
        p_W[i] += t[i]
    return p_W, idx


def depth_to_points(frame: CameraFrame, max_depth: float, keep_hw: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Back-project valid depth pixels (only where `keep_hw`, if given).

    Returns (points_W_m3, flat pixel indices of those points).
    """
    p_W, idx = _lift(frame, max_depth, keep_hw)
    return p_W.T.copy(), idx


def _in_box(p_W_3m: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Boolean mask of the columns of a (3, M) array inside an axis-aligned box."""
    inside = (p_W_3m[0] >= lower[0]) & (p_W_3m[0] <= upper[0])
    for i in (1, 2):
        inside &= p_W_3m[i] >= lower[i]
        inside &= p_W_3m[i] <= upper[i]
    return inside


# A voxel grid this many times larger than the point count is still cheaper to index densely
# (bincount) than to sort (np.unique); beyond it, sort.
_DENSE_GRID_FACTOR = 64


def voxel_downsample(points_m3: np.ndarray, voxel: float, tags_m: np.ndarray | None = None):
    """Average the points of each voxel; a voxel keeps the tag (e.g. camera index) of its first point.

    Deterministic: voxels come out in ascending key order (x, then y, then z cell), each averaged
    in point order, unlike a hash-map downsample whose order depends on insertion. Dense grids
    are indexed with bincount (no sort), sparse ones fall back to np.unique; both give the same.
    Cells are centred on multiples of the voxel size, so the table plane z = 0 lies mid-cell: a
    cell boundary there would split the floor into two layers on the slightest depth noise.
    """
    n = len(points_m3)
    if n == 0:
        return points_m3.reshape(0, 3), (None if tags_m is None else tags_m[:0])
    cells = np.floor(points_m3 / voxel + 0.5).astype(np.int64)
    cells -= cells.min(axis=0)
    dims = cells.max(axis=0) + 1
    keys = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]  # one int per voxel
    n_cells = int(dims[0] * dims[1] * dims[2])
    if n_cells <= _DENSE_GRID_FACTOR * n:
        counts = np.bincount(keys, minlength=n_cells)
        occupied = np.flatnonzero(counts)
        slot = np.empty(n_cells, np.intp)
        slot[occupied] = np.arange(len(occupied))
        inverse = slot[keys]
        counts = counts[occupied]
        first = None
        if tags_m is not None:
            first = np.full(len(occupied), n, np.intp)
            np.minimum.at(first, inverse, np.arange(n))
    else:
        _, first, inverse, counts = np.unique(keys, return_index=True, return_inverse=True, return_counts=True)
    m = len(counts)
    centres = np.stack([np.bincount(inverse, weights=points_m3[:, k], minlength=m) for k in range(3)], axis=1) / counts[:, None]
    return centres, (None if tags_m is None else tags_m[first])


def estimate_normals(points_m3: np.ndarray, view_points_m3: np.ndarray, radius: float, max_nn: int) -> np.ndarray:
    """Open3D PCA normals, each flipped to face the camera that saw the point.

    A surface seen by a camera faces it, so this orients normals outward without assuming convexity.
    Points seen at grazing angles (silhouette edges) can flip the wrong way; a neighbour vote,
    in which each normal agrees with most of its k nearest neighbours, repairs those.
    """
    if len(points_m3) == 0:
        return points_m3.copy()
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points_m3))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=max_nn))
    normals = np.asarray(pcd.normals).copy()
    flip = np.einsum("ij,ij->i", normals, view_points_m3 - points_m3) < 0.0
    normals[flip] *= -1.0
    return _neighbour_vote(points_m3, normals)


def _neighbour_vote(points_m3: np.ndarray, normals_m3: np.ndarray, k: int = 10, rounds: int = 2) -> np.ndarray:
    from scipy.spatial import cKDTree

    k = min(k + 1, len(points_m3))
    _, nbr = cKDTree(points_m3).query(points_m3, k=k)
    nbr = nbr[:, 1:]
    for _ in range(rounds):
        votes = np.einsum("ij,ikj->i", normals_m3, normals_m3[nbr])
        normals_m3[votes < 0.0] *= -1.0
    return normals_m3


def workspace_box(lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The crop kept as background: the bin interior grown to take in its walls and floor."""
    return np.asarray(lower, float) - np.array([0.05, 0.05, 0.01]), np.asarray(upper, float) + np.array([0.05, 0.05, 0.0])


def object_region_box(lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Without labels the object is what lies inside the bin, clear of its walls and floor."""
    return np.asarray(lower, float) + np.array([0.01, 0.01, 0.004]), np.asarray(upper, float) - np.array([0.01, 0.01, 0.0])


def crop_box(points_m3: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Boolean mask of the points inside an axis-aligned box."""
    return _in_box(np.asarray(points_m3).T, lower, upper)


@dc.dataclass
class SegmentedCloud:
    """Object and background clouds before fixed-size sampling."""

    object_points_m3: np.ndarray
    object_normals_m3: np.ndarray
    background_points_m3: np.ndarray


def segment_and_downsample(
    frames: list[CameraFrame],
    workspace_lower: np.ndarray,
    workspace_upper: np.ndarray,
    config: PerceptionConfig,
    object_labels: set[int] | None = None,
    object_region: tuple[np.ndarray, np.ndarray] | None = None,
) -> SegmentedCloud:
    """Merge cameras, split object from background, voxelise each, estimate object normals.

    The object is either the pixels whose label is in `object_labels` (simulation), or, without
    labels, the points inside `object_region` (the bin interior above the table, as on hardware).
    """
    obj_pts, obj_cam, bg_pts = [], [], []
    labels = None if object_labels is None else np.array(sorted(object_labels))
    for cam_index, frame in enumerate(frames):
        keep_hw = None
        if labels is not None:
            if frame.label_hw is None:
                raise ValueError("label segmentation needs label images")
            label_hw = np.asarray(frame.label_hw).reshape(frame.depth_hw.shape[:2])
            object_hw = label_hw == labels[0] if len(labels) == 1 else np.isin(label_hw, labels)
            s = config.background_pixel_stride
            keep_hw = object_hw.copy()
            keep_hw[::s, ::s] = True
        p_W, idx = _lift(frame, config.max_depth, keep_hw)
        if labels is not None:
            is_obj = object_hw.reshape(-1)[idx]
        elif object_region is not None:
            is_obj = _in_box(p_W, *object_region)
        else:
            raise ValueError("give object_labels or object_region to segment the object")
        background = _in_box(p_W, workspace_lower, workspace_upper) & ~is_obj
        obj_pts.append(p_W[:, is_obj])
        obj_cam.append(np.full(int(is_obj.sum()), cam_index))
        bg_pts.append(p_W[:, background])
    obj_m3, cam_m = voxel_downsample(np.concatenate(obj_pts, axis=1).T, config.object_voxel, np.concatenate(obj_cam))
    bg_m3, _ = voxel_downsample(np.concatenate(bg_pts, axis=1).T, config.background_voxel)
    cam_positions = np.array([f.position_W for f in frames])
    normals = estimate_normals(obj_m3, cam_positions[cam_m] if len(obj_m3) else obj_m3, config.normal_radius, config.normal_max_nn)
    return SegmentedCloud(obj_m3, normals, bg_m3)


def apply_depth_dropout(depth_hw: np.ndarray, patches: int, size: int, rng: np.random.Generator) -> np.ndarray:
    """Blank `patches` random size x size squares (as invalid, 0 m), like missing returns on real sensors."""
    if patches <= 0:
        return depth_hw
    out = np.array(depth_hw, dtype=np.float32, copy=True)
    h, w = out.shape[:2]
    for v, u in zip(rng.integers(0, max(h - size, 1), patches), rng.integers(0, max(w - size, 1), patches)):
        out[v : v + size, u : u + size] = 0.0
    return out


def add_point_noise(obs: Observation, std: float, rng: np.random.Generator) -> Observation:
    """Gaussian jitter on the valid points only, so padding stays at the origin."""
    if std <= 0.0:
        return obs
    valid = obs.valid_n > 0.5
    obs.points_n3[valid] += rng.normal(0.0, std, size=(int(valid.sum()), 3)).astype(np.float32)
    return obs


def _choose(count: int, k: int, rng: np.random.Generator) -> np.ndarray:
    if count <= k:
        return np.arange(count)
    return np.sort(rng.choice(count, size=k, replace=False))


def fixed_size_observation(cloud: SegmentedCloud, config: PerceptionConfig, rng: np.random.Generator) -> Observation:
    """Object points first, then background, each sampled or zero-padded to its configured size."""
    n_obj, n_bg = config.num_object_points, config.num_background_points
    n = n_obj + n_bg
    points = np.zeros((n, 3), np.float32)
    normals = np.zeros((n, 3), np.float32)
    object_mask = np.zeros(n, np.float32)
    valid = np.zeros(n, np.float32)
    oi = _choose(len(cloud.object_points_m3), n_obj, rng)
    bi = _choose(len(cloud.background_points_m3), n_bg, rng)
    points[: len(oi)] = cloud.object_points_m3[oi]
    normals[: len(oi)] = np.clip(cloud.object_normals_m3[oi], -1.0, 1.0)
    object_mask[: len(oi)] = 1.0
    valid[: len(oi)] = 1.0
    points[n_obj : n_obj + len(bi)] = cloud.background_points_m3[bi]
    valid[n_obj : n_obj + len(bi)] = 1.0
    return Observation(points, normals, object_mask, valid)


@dc.dataclass(frozen=True)
class Segmentation:
    """How the object is told from the background: by label (simulation) or by the bin crop (hardware)."""

    workspace: tuple[np.ndarray, np.ndarray]  # the box kept as background
    object_labels: frozenset[int] | None = None
    object_region: tuple[np.ndarray, np.ndarray] | None = None  # used when there are no labels

    @classmethod
    def for_bin(cls, lower: np.ndarray, upper: np.ndarray, object_labels: set[int] | None = None) -> "Segmentation":
        if object_labels is not None:
            return cls(workspace_box(lower, upper), frozenset(object_labels))
        return cls(workspace_box(lower, upper), None, object_region_box(lower, upper))


def observation_rng(seed: int, time_s: float, stream: int) -> np.random.Generator:
    """Sampling randomness keyed by (seed, simulated time in ms, stream): replays are bit-identical
    and each engine draws the same numbers at the same simulated time."""
    return np.random.default_rng([int(seed), int(round(time_s * 1000.0)), stream])


SAMPLING_STREAM, DROPOUT_STREAM, NOISE_STREAM = 0, 1, 2


def observe(frames: list[CameraFrame], config: PerceptionConfig, segmentation: Segmentation, seed: int,
            time_s: float) -> tuple[Observation, SegmentedCloud]:
    """Camera frames -> the observation, the one path every engine and the hardware build share:
    depth dropout -> segment, voxelise, normals -> fixed-size sample -> point noise."""
    drop_rng = observation_rng(seed, time_s, DROPOUT_STREAM)
    frames = [dc.replace(f, depth_hw=apply_depth_dropout(f.depth_hw, config.depth_dropout_patches,
                                                         config.depth_dropout_size, drop_rng)) for f in frames]
    labels = None if segmentation.object_labels is None else set(segmentation.object_labels)
    cloud = segment_and_downsample(frames, *segmentation.workspace, config, object_labels=labels,
                                   object_region=None if labels is not None else segmentation.object_region)
    obs = fixed_size_observation(cloud, config, observation_rng(seed, time_s, SAMPLING_STREAM))
    return add_point_noise(obs, config.point_noise_std, observation_rng(seed, time_s, NOISE_STREAM)), cloud
