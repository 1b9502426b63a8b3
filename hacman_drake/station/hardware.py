"""The hardware build of the station: LCM drivers behind the same port names as the simulation.

`MakeStation(scenario, hardware=True)` returns this diagram. Inputs and outputs match the sim
station (`gripper.desired_state` in; `gripper.state`, `{camera}.depth_image`, `{camera}.X_WC`
out), so the observer, goal flow, policy and executor are built unchanged on top of it. There are
no label images and no `cheat.*` ports: perception segments by the bin crop and goal flow comes
from registration.

Message contract (drake's own LCM types, documented in scenario.HardwareConfig):
  camera -> us : drake.lcmt_image_array, one depth image (float32 m, or uint16 mm), header.utime
  us -> arm    : drake.lcmt_panda_command, 6 "joint" positions/velocities = hand pose x y z r p y
  arm -> us    : drake.lcmt_panda_status, the measured hand pose and twist in the same order
Every incoming message is validated (lcm_messages.py); a bad or stale image becomes an image with
no valid pixel (the policy then makes no decision), and a bad, stale or out-of-workspace command
is replaced by the last good one (a safe hold), so no gripper command is ever built from garbage.
"""

from __future__ import annotations

import numpy as np
from drake import lcmt_image_array, lcmt_panda_command, lcmt_panda_status
from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcm, DrakeLcmInterface
from pydrake.systems.framework import BasicVector, Context, DiagramBuilder, DiscreteValues, LeafSystem
from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem
from pydrake.systems.primitives import ConstantValueSource
from pydrake.systems.sensors import ImageDepth32F

from hacman_drake.scenario import CameraSpec, Scenario
from hacman_drake.station.station import Station
from hacman_drake.station.cameras import camera_pose_look_at
from hacman_drake.station.lcm_messages import decode_depth, decode_status, encode_command


def _age(context: Context, utime: int) -> float:
    return context.get_time() - utime * 1e-6


class DepthImageReceiver(LeafSystem):
    """lcmt_image_array -> ImageDepth32F (m); `healthy` is 0 for missing, malformed or stale images."""

    def __init__(self, spec: CameraSpec, max_age: float):
        super().__init__()
        self._spec, self._max_age = spec, max_age
        self.DeclareAbstractInputPort("image_array", AbstractValue.Make(lcmt_image_array()))
        self.DeclareAbstractOutputPort("depth_image", lambda: AbstractValue.Make(ImageDepth32F()), self._calc_image)
        self.DeclareVectorOutputPort("healthy", BasicVector(1), self._calc_healthy)
        self.DeclareAbstractOutputPort("diagnostics", lambda: AbstractValue.Make(""), self._calc_diag)

    def _decode(self, context: Context):
        msg = self.get_input_port(0).Eval(context)
        depth, check = decode_depth(msg, self._spec.width, self._spec.height)
        if check.ok and _age(context, msg.header.utime) > self._max_age:
            return None, f"{self._spec.name}: stale image ({_age(context, msg.header.utime):.2f} s old)"
        return depth, ("" if check.ok else f"{self._spec.name}: {check.reason}")

    def _calc_image(self, context: Context, output) -> None:
        depth, _ = self._decode(context)
        image = ImageDepth32F(self._spec.width, self._spec.height)
        image.mutable_data[:, :, 0] = np.nan if depth is None else depth
        output.set_value(image)

    def _calc_healthy(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, float(self._decode(context)[0] is not None))

    def _calc_diag(self, context: Context, output) -> None:
        output.set_value(self._decode(context)[1])


class GripperStatusReceiver(LeafSystem):
    """lcmt_panda_status -> state (12); holds the last good state; `healthy` is 0 when stale or bad."""

    def __init__(self, home: np.ndarray, max_age: float, period: float):
        super().__init__()
        self._max_age = max_age
        self.DeclareAbstractInputPort("status", AbstractValue.Make(lcmt_panda_status()))
        self._state = self.DeclareDiscreteState(np.r_[np.asarray(home, float), np.zeros(6), 0.0])  # + healthy
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort("state", BasicVector(12), lambda c, o: o.SetFromVector(c.get_discrete_state(self._state).value()[:12]))
        self.DeclareVectorOutputPort("healthy", BasicVector(1), lambda c, o: o.SetAtIndex(0, c.get_discrete_state(self._state).value()[12]))

    def _update(self, context: Context, state: DiscreteValues) -> None:
        msg = self.get_input_port(0).Eval(context)
        x, check = decode_status(msg)
        vec = state.get_mutable_vector(self._state).get_mutable_value()
        fresh = check.ok and _age(context, msg.utime) <= self._max_age
        if fresh:
            vec[:12] = x
        vec[12] = float(fresh)


class GripperCommandSender(LeafSystem):
    """desired_state (12) -> lcmt_panda_command. Holds the last good command while the desired
    state is non-finite or outside the workspace, or while the arm's status is not healthy."""

    def __init__(self, home: np.ndarray, lower: np.ndarray, upper: np.ndarray, period: float):
        super().__init__()
        self._lower, self._upper = np.asarray(lower, float), np.asarray(upper, float)
        self.DeclareVectorInputPort("desired_state", 12)
        self.DeclareVectorInputPort("status_healthy", 1)
        self._last = self.DeclareDiscreteState(np.r_[np.asarray(home, float), np.zeros(6), 1.0])  # + accepted
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareAbstractOutputPort("command", lambda: AbstractValue.Make(lcmt_panda_command()), self._calc)
        self.DeclareVectorOutputPort("accepted", BasicVector(1), lambda c, o: o.SetAtIndex(0, c.get_discrete_state(self._last).value()[12]))

    def _update(self, context: Context, state: DiscreteValues) -> None:
        desired = np.asarray(self.get_input_port(0).Eval(context), float)
        status_ok = self.get_input_port(1).Eval(context)[0] > 0.5
        inside = np.all(desired[:3] >= self._lower) and np.all(desired[:3] <= self._upper)
        ok = bool(status_ok and np.all(np.isfinite(desired)) and inside)
        vec = state.get_mutable_vector(self._last).get_mutable_value()
        if ok:
            vec[:12] = desired
        else:
            vec[6:12] = 0.0  # hold still at the last good pose
        vec[12] = float(ok)

    def _calc(self, context: Context, output) -> None:
        x = context.get_discrete_state(self._last).value()
        output.set_value(encode_command(x[:6], x[6:12], int(round(context.get_time() * 1e6))))


def MakeHardwareStationInterface(scenario: Scenario, lcm: DrakeLcmInterface | None = None):
    """The hardware station diagram (see module docstring); returns a Station with no plant."""
    hw = scenario.hardware
    lcm = lcm or DrakeLcm(hw.lcm_url)
    builder = DiagramBuilder()
    builder.AddNamedSystem("lcm", LcmInterfaceSystem(lcm))
    for spec in scenario.cameras:
        sub = builder.AddNamedSystem(
            f"{spec.name}_subscriber", LcmSubscriberSystem.Make(f"{hw.camera_channel_prefix}{spec.name}", lcmt_image_array, lcm)
        )
        rx = builder.AddNamedSystem(f"{spec.name}_receiver", DepthImageReceiver(spec, hw.max_image_age))
        builder.Connect(sub.get_output_port(), rx.get_input_port(0))
        builder.ExportOutput(rx.GetOutputPort("depth_image"), f"{spec.name}.depth_image")
        builder.ExportOutput(rx.GetOutputPort("healthy"), f"{spec.name}.healthy")
        builder.ExportOutput(rx.GetOutputPort("diagnostics"), f"{spec.name}.diagnostics")
        pose = builder.AddNamedSystem(
            f"{spec.name}_calibration", ConstantValueSource(AbstractValue.Make(camera_pose_look_at(spec.eye, spec.target)))
        )
        builder.ExportOutput(pose.get_output_port(), f"{spec.name}.X_WC")
    home = np.asarray(scenario.gripper_home, float)
    status_sub = builder.AddNamedSystem("status_subscriber", LcmSubscriberSystem.Make(hw.status_channel, lcmt_panda_status, lcm))
    status_rx = builder.AddNamedSystem("status_receiver", GripperStatusReceiver(home, hw.max_status_age, hw.command_period))
    builder.Connect(status_sub.get_output_port(), status_rx.get_input_port(0))
    builder.ExportOutput(status_rx.GetOutputPort("state"), "gripper.state")
    builder.ExportOutput(status_rx.GetOutputPort("healthy"), "gripper.healthy")
    bounds = scenario.bin_bounds
    lower = np.asarray(bounds.lower) - np.array([0.15, 0.15, 0.01])
    upper = np.r_[np.asarray(bounds.upper[:2]) + 0.15, max(bounds.upper[2], home[2] + 0.1)]
    sender = builder.AddNamedSystem("command_sender", GripperCommandSender(home, lower, upper, hw.command_period))
    builder.Connect(status_rx.GetOutputPort("healthy"), sender.GetInputPort("status_healthy"))
    builder.ExportInput(sender.GetInputPort("desired_state"), "gripper.desired_state")
    builder.ExportOutput(sender.GetOutputPort("accepted"), "gripper.command_accepted")
    pub = builder.AddNamedSystem(
        "command_publisher", LcmPublisherSystem.Make(hw.command_channel, lcmt_panda_command, lcm, publish_period=hw.command_period)
    )
    builder.Connect(sender.GetOutputPort("command"), pub.get_input_port())
    diagram = builder.Build()
    diagram.set_name("hacman_hardware_station")
    return Station(diagram, scenario)
