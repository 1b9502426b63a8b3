"""Goal flow without ground truth: register the observed object cloud to a recorded goal cloud.

As the paper's real-robot pipeline (Appendix D): Open3D FPFH features + RANSAC global
registration, refined by point-to-plane ICP. The estimated transform T (observed -> goal) gives
the flow T p - p for every observed object point.
"""

from __future__ import annotations

import dataclasses as dc
import time

import numpy as np
import open3d as o3d


@dc.dataclass
class RegistrationConfig:
    voxel: float = 0.005
    ransac_distance: float = 0.0075
    ransac_iterations: int = 100_000
    ransac_confidence: float = 0.999
    icp_distance: float = 0.01
    normal_radius_factor: float = 2.0
    feature_radius_factor: float = 5.0
    seed: int = 0


@dc.dataclass
class RegistrationResult:
    T_goal_obs: np.ndarray  # 4x4: maps observed points onto the goal cloud
    fitness: float  # fraction of observed points with a goal neighbour within icp_distance
    inlier_rmse: float
    seconds: float


def _prepare(points_m3: np.ndarray, cfg: RegistrationConfig):
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points_m3, float)))
    pcd = pcd.voxel_down_sample(cfg.voxel)
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=cfg.normal_radius_factor * cfg.voxel, max_nn=30))
    fpfh = o3d.pipelines.registration.compute_fpfh_feature(
        pcd, o3d.geometry.KDTreeSearchParamHybrid(radius=cfg.feature_radius_factor * cfg.voxel, max_nn=100)
    )
    return pcd, fpfh


def register(observed_m3: np.ndarray, goal_m3: np.ndarray, cfg: RegistrationConfig | None = None) -> RegistrationResult:
    """Seeded global registration (FPFH + RANSAC) then point-to-plane ICP."""
    cfg = cfg or RegistrationConfig()
    if len(observed_m3) < 10 or len(goal_m3) < 10:
        raise ValueError(f"registration needs >= 10 points per cloud, got {len(observed_m3)} and {len(goal_m3)}")
    t0 = time.perf_counter()
    o3d.utility.random.seed(cfg.seed)
    src, src_f = _prepare(observed_m3, cfg)
    dst, dst_f = _prepare(goal_m3, cfg)
    reg = o3d.pipelines.registration
    coarse = reg.registration_ransac_based_on_feature_matching(
        src,
        dst,
        src_f,
        dst_f,
        True,
        cfg.ransac_distance,
        reg.TransformationEstimationPointToPoint(False),
        3,
        [reg.CorrespondenceCheckerBasedOnEdgeLength(0.9), reg.CorrespondenceCheckerBasedOnDistance(cfg.ransac_distance)],
        reg.RANSACConvergenceCriteria(cfg.ransac_iterations, cfg.ransac_confidence),
    )
    fine = reg.registration_icp(src, dst, cfg.icp_distance, coarse.transformation, reg.TransformationEstimationPointToPlane())
    return RegistrationResult(np.asarray(fine.transformation).copy(), float(fine.fitness), float(fine.inlier_rmse), time.perf_counter() - t0)


def registration_flow(points_n3: np.ndarray, object_mask_n: np.ndarray, T_goal_obs: np.ndarray) -> np.ndarray:
    """Flow T p - p on object points, zero elsewhere (same layout as ground-truth flow)."""
    target = points_n3 @ T_goal_obs[:3, :3].T + T_goal_obs[:3, 3]
    return ((target - points_n3) * (object_mask_n[:, None] > 0.5)).astype(np.float32)
