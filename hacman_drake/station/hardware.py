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
Every incoming packet is decoded defensively (lcm_receive.py: an undecodable one is counted on
`*.bad_messages`, logged and dropped) and validated (lcm_messages.py). Staleness is judged by
receive time on the station's clock; a stamp from the future is rejected. A bad, stale or
future image becomes an image with no valid pixel (the policy then makes no decision), and a
command that breaks a bound (workspace, roll/pitch/yaw range, twist, per-period step; see
`CommandLimits`) or comes while the arm's status is unhealthy is replaced by the last good one
(a safe hold), so no gripper command is ever built from garbage.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from drake import lcmt_image_array, lcmt_panda_command, lcmt_panda_status
from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcm, DrakeLcmInterface
from pydrake.systems.framework import BasicVector, Context, DiagramBuilder, DiscreteValues, LeafSystem
from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem
from pydrake.systems.primitives import ConstantValueSource
from pydrake.systems.sensors import CameraConfig, ImageDepth32F

from hacman_drake.scenario import Scenario
from hacman_drake.station.station import Station
from hacman_drake.station.cameras import camera_pose
from hacman_drake.station.lcm_messages import decode_depth, decode_status, encode_command
from hacman_drake.station.lcm_receive import SafeLcmSubscriber


def _stamp_check(now: float, receive_time: float, utime: int, max_age: float, max_skew: float) -> str:
    """Why a message received at `receive_time` and stamped `utime` is unusable at `now`, or "".

    Age is judged on the station's clock by when the message arrived; the sender's stamp can only
    make it older (an image taken long before it was sent), never younger, and a stamp from the
    future (a peer on another clock, or a broken one) is rejected rather than trusted.
    """
    if not np.isfinite(receive_time):
        return "nothing received"
    stamp = utime * 1e-6
    if stamp > now + max_skew:
        return f"timestamp {stamp - now:.3g} s in the future (peers must stamp on the station's clock)"
    age = max(now - receive_time, now - stamp)
    return f"stale ({age:.2f} s old)" if age > max_age else ""


class DepthImageReceiver(LeafSystem):
    """lcmt_image_array -> ImageDepth32F (m); `healthy` is 0 for missing, malformed, stale or future images."""

    def __init__(self, spec: CameraConfig, max_age: float, max_skew: float):
        super().__init__()
        self._spec, self._max_age, self._max_skew = spec, max_age, max_skew
        self.DeclareAbstractInputPort("image_array", AbstractValue.Make(lcmt_image_array()))
        self.DeclareVectorInputPort("receive_time", 1)
        self.DeclareAbstractOutputPort("depth_image", lambda: AbstractValue.Make(ImageDepth32F()), self._calc_image)
        self.DeclareVectorOutputPort("healthy", BasicVector(1), self._calc_healthy)
        self.DeclareAbstractOutputPort("diagnostics", lambda: AbstractValue.Make(""), self._calc_diag)

    def _decode(self, context: Context):
        msg = self.get_input_port(0).Eval(context)
        received = float(self.get_input_port(1).Eval(context)[0])
        why = _stamp_check(context.get_time(), received, msg.header.utime, self._max_age, self._max_skew)
        if why:
            return None, f"{self._spec.name}: {why}"
        depth, check = decode_depth(msg, self._spec.width, self._spec.height)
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
    """lcmt_panda_status -> state (12); holds the last good state; `healthy` is 0 when stale, future-stamped or bad."""

    def __init__(self, home: np.ndarray, max_age: float, max_skew: float, period: float):
        super().__init__()
        self._max_age, self._max_skew = max_age, max_skew
        self.DeclareAbstractInputPort("status", AbstractValue.Make(lcmt_panda_status()))
        self.DeclareVectorInputPort("receive_time", 1)
        self._state = self.DeclareDiscreteState(np.r_[np.asarray(home, float), np.zeros(6), 0.0])  # + healthy
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort("state", BasicVector(12), lambda c, o: o.SetFromVector(c.get_discrete_state(self._state).value()[:12]))
        self.DeclareVectorOutputPort("healthy", BasicVector(1), lambda c, o: o.SetAtIndex(0, c.get_discrete_state(self._state).value()[12]))

    def _update(self, context: Context, state: DiscreteValues) -> None:
        msg = self.get_input_port(0).Eval(context)
        received = float(self.get_input_port(1).Eval(context)[0])
        x, check = decode_status(msg)
        vec = state.get_mutable_vector(self._state).get_mutable_value()
        fresh = check.ok and not _stamp_check(context.get_time(), received, msg.utime, self._max_age, self._max_skew)
        if fresh:
            vec[:12] = x
        vec[12] = float(fresh)


@dc.dataclass(frozen=True)
class CommandLimits:
    """What a sent command may be: hand position box, roll/pitch/yaw range, twist and per-period step."""

    lower: np.ndarray
    upper: np.ndarray
    rpy_lower: np.ndarray
    rpy_upper: np.ndarray
    max_linear_speed: float
    max_angular_speed: float
    max_step_translation: float
    max_step_rotation: float

    def violation(self, desired: np.ndarray, last: np.ndarray) -> str:
        """Why `desired` (pose6 + twist6) may not follow the last sent pose `last`, or ""."""
        if not np.all(np.isfinite(desired)):
            return "non-finite desired state"
        if np.any(desired[:3] < self.lower) or np.any(desired[:3] > self.upper):
            return "position outside the workspace"
        if np.any(desired[3:6] < self.rpy_lower) or np.any(desired[3:6] > self.rpy_upper):
            return "roll/pitch/yaw outside its range"
        if np.linalg.norm(desired[6:9]) > self.max_linear_speed:
            return "linear velocity over the limit"
        if np.max(np.abs(desired[9:12])) > self.max_angular_speed:
            return "angular velocity over the limit"
        if np.linalg.norm(desired[:3] - last[:3]) > self.max_step_translation:
            return "position step over the per-period limit"
        if np.max(np.abs(desired[3:6] - last[3:6])) > self.max_step_rotation:
            return "rotation step over the per-period limit"
        return ""


_REASONS = (
    "",
    "arm status not healthy",
    "non-finite desired state",
    "position outside the workspace",
    "roll/pitch/yaw outside its range",
    "linear velocity over the limit",
    "angular velocity over the limit",
    "position step over the per-period limit",
    "rotation step over the per-period limit",
)


class GripperCommandSender(LeafSystem):
    """desired_state (12) -> lcmt_panda_command. Holds the last good command (zero twist) while the
    desired state breaks a `CommandLimits` bound or while the arm's status is not healthy;
    `diagnostics` names the violated bound."""

    def __init__(self, home: np.ndarray, limits: CommandLimits, period: float):
        super().__init__()
        self._limits = limits
        self.DeclareVectorInputPort("desired_state", 12)
        self.DeclareVectorInputPort("status_healthy", 1)
        # pose6 + twist6 of the last sent command, accepted flag, index into _REASONS
        self._last = self.DeclareDiscreteState(np.r_[np.asarray(home, float), np.zeros(6), 1.0, 0.0])
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareAbstractOutputPort("command", lambda: AbstractValue.Make(lcmt_panda_command()), self._calc)
        self.DeclareVectorOutputPort("accepted", BasicVector(1), lambda c, o: o.SetAtIndex(0, c.get_discrete_state(self._last).value()[12]))
        self.DeclareAbstractOutputPort("diagnostics", lambda: AbstractValue.Make(""),
                                       lambda c, o: o.set_value(_REASONS[int(c.get_discrete_state(self._last).value()[13])]))

    def _update(self, context: Context, state: DiscreteValues) -> None:
        desired = np.asarray(self.get_input_port(0).Eval(context), float)
        vec = state.get_mutable_vector(self._last).get_mutable_value()
        status_ok = self.get_input_port(1).Eval(context)[0] > 0.5
        why = self._limits.violation(desired, vec[:6]) if status_ok else _REASONS[1]
        if not why:
            vec[:12] = desired
        else:
            vec[6:12] = 0.0  # hold still at the last good pose
        vec[12] = float(not why)
        vec[13] = float(_REASONS.index(why))

    def _calc(self, context: Context, output) -> None:
        x = context.get_discrete_state(self._last).value()
        output.set_value(encode_command(x[:6], x[6:12], int(round(context.get_time() * 1e6))))


def _check_limits(hw) -> None:
    """Refuse limits that would disable a check or hold for ever, naming the key."""
    for key in ("command_period", "max_image_age", "max_status_age", "max_linear_speed", "max_angular_speed",
                "max_step_translation", "max_step_rotation"):
        value = getattr(hw, key)
        if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
            raise ValueError(f"hardware.{key} must be a positive number, got {value!r}")
    if not (np.isfinite(hw.max_clock_skew) and hw.max_clock_skew >= 0):
        raise ValueError(f"hardware.max_clock_skew must be >= 0, got {hw.max_clock_skew!r}")
    lo, hi = np.asarray(hw.rpy_lower, float), np.asarray(hw.rpy_upper, float)
    if lo.shape != (3,) or hi.shape != (3,) or not np.all(lo < hi):
        raise ValueError(f"hardware.rpy_lower must be 3 values each below hardware.rpy_upper, got {hw.rpy_lower} / {hw.rpy_upper}")


def MakeHardwareStationInterface(scenario: Scenario, lcm: DrakeLcmInterface | None = None):
    """The hardware station diagram (see module docstring); returns a Station with no plant."""
    hw = scenario.hardware
    _check_limits(hw)
    lcm = lcm or DrakeLcm(hw.lcm_url)
    builder = DiagramBuilder()
    builder.AddNamedSystem("lcm", LcmInterfaceSystem(lcm))
    for spec in scenario.cameras:
        sub = builder.AddNamedSystem(
            f"{spec.name}_subscriber",
            SafeLcmSubscriber(f"{hw.camera_channel_prefix}{spec.name}", lcmt_image_array, lcm, hw.command_period),
        )
        rx = builder.AddNamedSystem(f"{spec.name}_receiver", DepthImageReceiver(spec, hw.max_image_age, hw.max_clock_skew))
        builder.Connect(sub.GetOutputPort("message"), rx.GetInputPort("image_array"))
        builder.Connect(sub.GetOutputPort("receive_time"), rx.GetInputPort("receive_time"))
        builder.ExportOutput(rx.GetOutputPort("depth_image"), f"{spec.name}.depth_image")
        builder.ExportOutput(rx.GetOutputPort("healthy"), f"{spec.name}.healthy")
        builder.ExportOutput(rx.GetOutputPort("diagnostics"), f"{spec.name}.diagnostics")
        builder.ExportOutput(sub.GetOutputPort("bad_messages"), f"{spec.name}.bad_messages")
        pose = builder.AddNamedSystem(
            f"{spec.name}_calibration", ConstantValueSource(AbstractValue.Make(camera_pose(spec)))
        )
        builder.ExportOutput(pose.get_output_port(), f"{spec.name}.X_WC")
    home = np.asarray(scenario.gripper_home, float)
    status_sub = builder.AddNamedSystem(
        "status_subscriber", SafeLcmSubscriber(hw.status_channel, lcmt_panda_status, lcm, hw.command_period)
    )
    status_rx = builder.AddNamedSystem(
        "status_receiver", GripperStatusReceiver(home, hw.max_status_age, hw.max_clock_skew, hw.command_period)
    )
    builder.Connect(status_sub.GetOutputPort("message"), status_rx.GetInputPort("status"))
    builder.Connect(status_sub.GetOutputPort("receive_time"), status_rx.GetInputPort("receive_time"))
    builder.ExportOutput(status_rx.GetOutputPort("state"), "gripper.state")
    builder.ExportOutput(status_rx.GetOutputPort("healthy"), "gripper.healthy")
    builder.ExportOutput(status_sub.GetOutputPort("bad_messages"), "gripper.bad_status_messages")
    bounds = scenario.bin_bounds
    limits = CommandLimits(
        lower=np.asarray(bounds.lower) - np.array([0.15, 0.15, 0.01]),
        upper=np.r_[np.asarray(bounds.upper[:2]) + 0.15, max(bounds.upper[2], home[2] + 0.1)],
        rpy_lower=np.asarray(hw.rpy_lower, float),
        rpy_upper=np.asarray(hw.rpy_upper, float),
        max_linear_speed=hw.max_linear_speed,
        max_angular_speed=hw.max_angular_speed,
        max_step_translation=hw.max_step_translation,
        max_step_rotation=hw.max_step_rotation,
    )
    sender = builder.AddNamedSystem("command_sender", GripperCommandSender(home, limits, hw.command_period))
    builder.Connect(status_rx.GetOutputPort("healthy"), sender.GetInputPort("status_healthy"))
    builder.ExportInput(sender.GetInputPort("desired_state"), "gripper.desired_state")
    builder.ExportOutput(sender.GetOutputPort("accepted"), "gripper.command_accepted")
    builder.ExportOutput(sender.GetOutputPort("diagnostics"), "gripper.command_diagnostics")
    pub = builder.AddNamedSystem(
        "command_publisher", LcmPublisherSystem.Make(hw.command_channel, lcmt_panda_command, lcm, publish_period=hw.command_period)
    )
    builder.Connect(sender.GetOutputPort("command"), pub.get_input_port())
    diagram = builder.Build()
    diagram.set_name("hacman_hardware_station")
    return Station(diagram, scenario)
