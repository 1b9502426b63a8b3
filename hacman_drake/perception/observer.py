"""PointCloudObserver: the Drake system that turns the station's camera ports into the observation.

It is the only place images become the point set, used by the env, by `hacman-drake run` and by
the hardware build alike. Goal flow is added downstream (ground truth or registration).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, Context, LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageLabel16I

from hacman_drake.perception.point_cloud import (
    CameraFrame,
    PerceptionConfig,
    SegmentedCloud,
    add_point_noise,
    apply_depth_dropout,
    fixed_size_observation,
    object_region_box,
    segment_and_downsample,
    workspace_box,
)
from hacman_drake.scenario import BinBounds, CameraSpec
from hacman_drake.station.cameras import intrinsics


class PointCloudObserver(LeafSystem):
    """Inputs `{camera}.depth_image`, `{camera}.label_image`, `{camera}.X_WC` per camera;
    output `observation`: dict of fixed-size arrays (points, normals, object_mask, valid).

    Segmentation by label when `object_labels` is given (simulation), else by the bin crop.
    Sampling is seeded by (seed, simulated time in ms), so replays are bit-identical.
    """

    def __init__(
        self,
        cameras: list[CameraSpec],
        bin_bounds: BinBounds,
        config: PerceptionConfig,
        object_labels: set[int] | None = None,
        seed: int = 0,
        use_labels: bool = True,
    ):
        super().__init__()
        self._cameras = cameras
        self._K = [intrinsics(c) for c in cameras]
        self._config = config
        self._object_labels = object_labels
        # The sampling seed is a parameter so an env can vary it per episode through the context.
        self._seed_index = self.DeclareNumericParameter(BasicVector([float(seed)]))
        self._use_labels = use_labels and object_labels is not None
        self._workspace = workspace_box(bin_bounds.lower, bin_bounds.upper)
        self._object_region = object_region_box(bin_bounds.lower, bin_bounds.upper)
        for c in cameras:
            self.DeclareAbstractInputPort(f"{c.name}.depth_image", AbstractValue.Make(ImageDepth32F()))
            if self._use_labels:
                self.DeclareAbstractInputPort(f"{c.name}.label_image", AbstractValue.Make(ImageLabel16I()))
            self.DeclareAbstractInputPort(f"{c.name}.X_WC", AbstractValue.Make(RigidTransform()))
        self.DeclareAbstractOutputPort("observation", lambda: AbstractValue.Make(dict()), self._calc_observation)
        self.DeclareAbstractOutputPort("segmented_cloud", lambda: AbstractValue.Make(SegmentedCloud(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)))), self._calc_cloud)

    def set_sampling_seed(self, context: Context, seed: int) -> None:
        context.get_mutable_numeric_parameter(self._seed_index).SetAtIndex(0, float(seed % (2**31)))

    @property
    def config(self) -> PerceptionConfig:
        return self._config

    def _rng(self, context: Context, stream: int) -> np.random.Generator:
        seed = int(context.get_numeric_parameter(self._seed_index).GetAtIndex(0))
        return np.random.default_rng([seed, int(round(context.get_time() * 1000.0)), stream])

    def frames(self, context: Context) -> list[CameraFrame]:
        frames = []
        cfg = self._config
        noise_rng = self._rng(context, 1)
        for c, K in zip(self._cameras, self._K):
            depth = np.asarray(self.GetInputPort(f"{c.name}.depth_image").Eval(context).data)[..., 0]
            if depth.shape != (c.height, c.width):
                raise ValueError(f"{c.name}: depth image is {depth.shape[1]}x{depth.shape[0]}, expected {c.width}x{c.height}")
            depth = apply_depth_dropout(depth, cfg.depth_dropout_patches, cfg.depth_dropout_size, noise_rng)
            label = None
            if self._use_labels:
                label = np.asarray(self.GetInputPort(f"{c.name}.label_image").Eval(context).data)[..., 0]
            X_WC = self.GetInputPort(f"{c.name}.X_WC").Eval(context).GetAsMatrix4()
            frames.append(CameraFrame(depth, K, X_WC, label))
        return frames

    def _calc_cloud(self, context: Context, output) -> None:
        cloud = segment_and_downsample(
            self.frames(context),
            *self._workspace,
            self._config,
            object_labels=self._object_labels if self._use_labels else None,
            object_region=None if self._use_labels else self._object_region,
        )
        output.set_value(cloud)

    def _calc_observation(self, context: Context, output) -> None:
        cloud = self.get_output_port(1).Eval(context)
        obs = fixed_size_observation(cloud, self._config, self._rng(context, 0))
        output.set_value(add_point_noise(obs, self._config.point_noise_std, self._rng(context, 2)))
