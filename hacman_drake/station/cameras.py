"""Camera geometry shared by the simulated sensors and the perception code (intrinsics, look-at poses)."""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from hacman_drake.scenario import CameraSpec


def camera_pose_look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = np.array([0.0, 0.0, 1.0])) -> RigidTransform:
    """X_WC for Drake's camera convention: +z forward (optical axis), +x right, +y down in the image."""
    eye = np.asarray(eye, float)
    z = np.asarray(target, float) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:  # looking straight down: any right vector works
        x = np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), eye)


def intrinsics(spec: CameraSpec) -> np.ndarray:
    """3x3 pinhole matrix K; Drake centres the principal point and derives fx = fy from the vertical FOV."""
    fy = spec.height / (2.0 * np.tan(np.deg2rad(spec.fov_y_deg) / 2.0))
    return np.array([[fy, 0.0, spec.width / 2.0 - 0.5], [0.0, fy, spec.height / 2.0 - 0.5], [0.0, 0.0, 1.0]])
