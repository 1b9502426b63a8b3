"""PointCloudObserver: the Drake system that turns the station's camera ports into the observation.

It is the only place images become the point set, used by the env, by `hacman-drake run` and by
the hardware build alike. Goal flow is added downstream (ground truth or registration).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, Context, LeafSystem, ValueProducer
from pydrake.systems.sensors import CameraConfig, ImageDepth32F, ImageLabel16I

from hacman_drake.perception.observation import Observation
from hacman_drake.perception.point_cloud import CameraFrame, PerceptionConfig, SegmentedCloud, Segmentation, observe
from hacman_drake.scenario import BinBounds
from hacman_drake.station.cameras import intrinsics


class PointCloudObserver(LeafSystem):
    """Inputs `{camera}.depth_image`, `{camera}.label_image`, `{camera}.X_WC` per camera;
    outputs `observation` (Observation, fixed size) and `segmented_cloud` (before sampling).

    Segmentation by label when `object_labels` is given (simulation), else by the bin crop.
    Sampling is seeded by (seed, simulated time in ms), so replays are bit-identical.
    """

    def __init__(
        self,
        cameras: list[CameraConfig],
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
        # The sampling seed is a parameter so an env can vary it per episode through the context.
        self._seed_index = self.DeclareNumericParameter(BasicVector([float(seed)]))
        self._use_labels = use_labels and object_labels is not None
        self._segmentation = Segmentation.for_bin(bin_bounds.lower, bin_bounds.upper,
                                                  object_labels if self._use_labels else None)
        self._depth_ports, self._label_ports, self._pose_ports = [], [], []
        for c in cameras:
            self._depth_ports.append(self.DeclareAbstractInputPort(f"{c.name}.depth_image", AbstractValue.Make(ImageDepth32F())))
            if self._use_labels:
                self._label_ports.append(self.DeclareAbstractInputPort(f"{c.name}.label_image", AbstractValue.Make(ImageLabel16I())))
            self._pose_ports.append(self.DeclareAbstractInputPort(f"{c.name}.X_WC", AbstractValue.Make(RigidTransform())))
        # One evaluation gives both outputs: the observation and the cloud it was sampled from.
        self._result = self.DeclareCacheEntry(
            "observation_and_cloud",
            ValueProducer(allocate=lambda: AbstractValue.Make((Observation.empty(), _EMPTY_CLOUD)), calc=self._calc_result),
            {self.all_input_ports_ticket(), self.all_parameters_ticket(), self.time_ticket()})
        self._observation_port = self.DeclareAbstractOutputPort(
            "observation", lambda: AbstractValue.Make(Observation.empty()),
            lambda ctx, out: out.set_value(self._result.Eval(ctx)[0]), {self._result.ticket()})
        self._cloud_port = self.DeclareAbstractOutputPort(
            "segmented_cloud", lambda: AbstractValue.Make(_EMPTY_CLOUD),
            lambda ctx, out: out.set_value(self._result.Eval(ctx)[1]), {self._result.ticket()})

    def set_sampling_seed(self, context: Context, seed: int) -> None:
        context.get_mutable_numeric_parameter(self._seed_index).SetAtIndex(0, float(seed % (2**31)))

    def get_observation_output_port(self):
        return self._observation_port

    @property
    def config(self) -> PerceptionConfig:
        return self._config

    def frames(self, context: Context) -> list[CameraFrame]:
        """The cameras' images as perception's frames (no noise: observe() adds it)."""
        frames = []
        for k, (c, K) in enumerate(zip(self._cameras, self._K)):
            depth = np.asarray(self._depth_ports[k].Eval(context).data)[..., 0]
            if depth.shape != (c.height, c.width):
                raise ValueError(f"{c.name}: depth image is {depth.shape[1]}x{depth.shape[0]}, expected {c.width}x{c.height}")
            label = np.asarray(self._label_ports[k].Eval(context).data)[..., 0] if self._use_labels else None
            frames.append(CameraFrame(depth, K, self._pose_ports[k].Eval(context).GetAsMatrix4(), label))
        return frames

    def _calc_result(self, context: Context, output) -> None:
        seed = int(context.get_numeric_parameter(self._seed_index).GetAtIndex(0))
        output.set_value(observe(self.frames(context), self._config, self._segmentation, seed, context.get_time()))


_EMPTY_CLOUD = SegmentedCloud(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)))
