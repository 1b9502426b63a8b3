"""Camera geometry from Drake's `CameraConfig`: look-at poses, intrinsics and sensor poses.

The scenario describes each camera as a `pydrake.systems.sensors.CameraConfig` (YAML-loadable,
Drake's own schema); everything that needs a camera's geometry (the station's RgbdSensors, the
observer's back-projection, the twin's ray-cast and MJCF cameras, the hardware calibration
source) reads it through these functions, so the intrinsics are Drake's `CameraInfo`, not a
hand-derived copy. Only the geometry and renderer fields are used: images are rendered when a
port is evaluated (no `fps` sampling, no LCM publishing as `ApplyCameraConfig` would add).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.schema import Rotation, Transform
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.sensors import CameraConfig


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


def look_at_camera(name: str, eye, target, width: int = 320, height: int = 240, fov_y_deg: float = 45.0,
                   z_near: float = 0.1, z_far: float = 2.0) -> CameraConfig:
    """A depth + label camera at `eye` looking at `target` (world frame), as a CameraConfig.

    Clipping is [0.01, z_far + 1] m, as the station has always rendered (it sets the depth
    buffer's precision, so it is kept for the same images)."""
    X = camera_pose_look_at(eye, target)
    X_PB = Transform()
    X_PB.translation = X.translation()
    X_PB.rotation = Rotation(X.rotation())
    return CameraConfig(name=name, width=width, height=height, focal=CameraConfig.FovDegrees(y=fov_y_deg),
                        clipping_near=0.01, clipping_far=z_far + 1.0, z_near=z_near, z_far=z_far, X_PB=X_PB,
                        rgb=True, depth=True, label=True)


def check_camera(config: CameraConfig) -> None:
    """The project's cameras sit in the world frame with the colour and depth sensors at the body."""
    if config.X_PB.base_frame not in (None, "", "world"):
        raise ValueError(f"camera {config.name}: X_PB must be in the world frame, not {config.X_PB.base_frame!r}")
    for name in ("X_BC", "X_BD"):
        X = getattr(config, name).GetDeterministicValue()
        if not X.IsExactlyIdentity():
            raise ValueError(f"camera {config.name}: {name} must be the identity (sensor at the camera body)")


def camera_pose(config: CameraConfig) -> RigidTransform:
    """X_WC, the camera body's (= its depth sensor's) pose in the world."""
    check_camera(config)
    return config.X_PB.GetDeterministicValue()


def intrinsics(config: CameraConfig) -> np.ndarray:
    """3x3 pinhole matrix K of the depth camera, from Drake's CameraInfo."""
    _, depth = config.MakeCameras()
    return np.asarray(depth.core().intrinsics().intrinsic_matrix(), float)


def fov_y_deg(config: CameraConfig) -> float:
    """Vertical field of view (degrees) of the depth camera."""
    info = config.MakeCameras()[1].core().intrinsics()
    return float(np.degrees(info.fov_y()))
