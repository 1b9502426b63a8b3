"""Depth and label images in MuJoCo by ray casting (`mj_multiRay`), one ray per pixel.

Ray casting needs no GL context and hits exactly the geometry the physics uses, at Drake's
camera poses and intrinsics (`station.cameras`), so the images feed the project's own
`segment_and_downsample` unchanged. Depth is Drake's convention: distance along the optical
axis, 0 nearer than z_near, +inf beyond z_far or where no geometry is hit.
"""

from __future__ import annotations

import dataclasses as dc

import mujoco
import numpy as np
from pydrake.systems.sensors import CameraConfig

from hacman_drake.perception.point_cloud import LABEL_EMPTY, CameraFrame
from hacman_drake.station.cameras import camera_pose, intrinsics


@dc.dataclass
class RayCamera:
    spec: CameraConfig
    K: np.ndarray
    X_WC: np.ndarray
    dirs_W: np.ndarray  # (H*W*3,) unit ray directions, row-major pixels, flattened for mj_multiRay
    z_per_length: np.ndarray  # (H*W,) optical-axis depth per unit of ray length

    @classmethod
    def from_spec(cls, spec: CameraConfig) -> "RayCamera":
        K = intrinsics(spec)
        X_WC = camera_pose(spec).GetAsMatrix4()
        v, u = np.mgrid[0 : spec.height, 0 : spec.width]
        d_C = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones(u.shape)], axis=-1).reshape(-1, 3)
        length = np.linalg.norm(d_C, axis=1)
        d_C /= length[:, None]
        dirs_W = np.ascontiguousarray((d_C @ X_WC[:3, :3].T).reshape(-1))
        return cls(spec, K, X_WC, dirs_W, 1.0 / length)

    def _cast(self, m, d, geomgroup, pixels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = len(pixels)
        geomid = np.empty(n, np.int32)
        dist = np.empty(n, np.float64)
        if n:
            dirs = np.ascontiguousarray(self.dirs_W.reshape(-1, 3)[pixels].reshape(-1))
            mujoco.mj_multiRay(m, d, self.X_WC[:3, 3].copy(), dirs, geomgroup, 1, -1, geomid, dist, None, n, self.spec.z_far + 1.0)
        return geomid, dist

    def capture(
        self,
        m: mujoco.MjModel,
        d: mujoco.MjData,
        geomgroup: np.ndarray,
        geom_label: np.ndarray,
        object_label: int | None = None,
        stride: int = 1,
    ) -> CameraFrame:
        """Depth and label images; `geom_label[g]` is the label of geom g (its body id here).

        With `stride` > 1 and an `object_label`, only what label segmentation keeps is cast: the
        pixels on the stride grid (background) and every pixel of a box around the object's grid
        pixels, grown by the stride (a blob cannot hide between grid pixels). Other pixels are NaN
        (invalid). segment_and_downsample then returns exactly what a full image gives, ~3x cheaper.
        """
        h, w = self.spec.height, self.spec.width
        geomid = np.full(h * w, -1, np.int32)
        dist = np.full(h * w, np.nan)
        cast = np.zeros((h, w), bool)
        if stride > 1 and object_label is not None:
            cast[::stride, ::stride] = True
            grid = np.flatnonzero(cast)
            geomid[grid], dist[grid] = self._cast(m, d, geomgroup, grid)
            on_obj = np.zeros(h * w, bool)
            on_obj[grid] = (geomid[grid] >= 0) & (geom_label[np.maximum(geomid[grid], 0)] == object_label)
            vv, uu = np.nonzero(on_obj.reshape(h, w))
            if len(vv):
                box = np.zeros((h, w), bool)
                box[max(vv.min() - stride, 0) : vv.max() + stride + 1, max(uu.min() - stride, 0) : uu.max() + stride + 1] = True
                extra = np.flatnonzero(box & ~cast)
                geomid[extra], dist[extra] = self._cast(m, d, geomgroup, extra)
                cast |= box
        else:
            cast[:] = True
            geomid[:], dist[:] = self._cast(m, d, geomgroup, np.arange(h * w))
        cast = cast.reshape(-1)
        hit = geomid >= 0
        depth = np.full(h * w, np.nan, np.float32)
        depth[cast] = np.inf
        depth[hit] = (dist[hit] * self.z_per_length[hit]).astype(np.float32)
        depth[hit & (depth < self.spec.z_near)] = 0.0
        depth[depth > self.spec.z_far] = np.inf
        label = np.full(h * w, LABEL_EMPTY, np.int32)
        label[hit] = geom_label[geomid[hit]]
        return CameraFrame(depth.reshape(h, w), self.K, self.X_WC, label.reshape(h, w))
