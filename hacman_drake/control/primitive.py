"""The contact-then-push primitive (paper, Appendix A.5) as a Drake state machine.

Given a contact point and outward normal on the object cloud and motion parameters a in [-1,1]^3:
pre-contact pose 2 cm out along the normal -> approach the contact -> a * 2 cm, three times ->
retreat -> home -> settle -> idle. The executor only writes the gripper's desired state; the
pre-contact and home moves are "teleports" that a driver performs (a simulator sets the plant
state, hardware would plan a free-space move) while the executor waits in a `*_REQUEST` phase.
"""

from __future__ import annotations

import dataclasses as dc
import enum

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem


class Phase(enum.IntEnum):
    IDLE = 0
    PRECONTACT_REQUEST = 1  # waiting for the driver to place the gripper at the pre-contact pose
    APPROACH = 2
    PUSH = 3
    RETREAT = 4
    HOME_REQUEST = 5  # waiting for the driver to put the gripper home
    SETTLE = 6
    TRANSIT_IN = 7  # "move" mode: up-and-over from home to the pre-contact pose
    TRANSIT_OUT = 8  # "move" mode: up-and-over from the retreat back home


@dc.dataclass
class PrimitiveConfig:
    """Timing and scale of the primitive; durations are simulated seconds."""

    precontact_offset: float = 0.02
    action_scale: float = 0.02
    action_repeat: int = 3
    approach_duration: float = 0.10
    push_duration: float = 0.12
    retreat_distance: float = 0.03
    retreat_duration: float = 0.08
    # Longest settle; a simulator driver ends it early once the object is still (speeds below
    # these), so a rocking object gets the time it needs and a resting one costs nothing.
    settle_duration: float = 0.50
    settled_speed: float = 0.01
    settled_angular_speed: float = 0.1
    update_period: float = 0.01
    # Fingers point down throughout (the paper's motion parameters are translation only). With
    # `align_yaw`, the hand turns about z so the fingers' narrow (2 cm) side faces the contact
    # normal; otherwise the 4 cm side could not fit at 2 cm pre-contact offset.
    align_yaw: bool = True
    # "teleport": the pre-contact and home moves are requests a driver answers (simulation sets
    # the pose directly, as the paper). "move": the executor itself travels there through free
    # space (up to the home height, over, down), as a real arm must; no driver needed.
    precontact_mode: str = "teleport"
    transit_duration: float = 2.0

    @property
    def max_duration(self) -> float:
        return self.approach_duration + self.action_repeat * self.push_duration + self.retreat_duration + self.settle_duration


@dc.dataclass
class PrimitiveCommand:
    """One action for the executor; `command_id` must change for a new action to start."""

    command_id: int
    contact_W: np.ndarray
    normal_W: np.ndarray
    motion: np.ndarray


# layout of the `plan` discrete group; segments interpolate 6-D poses (x y z roll pitch yaw)
_PHASE, _T0, _T1, _CMD, _EXEC, _PUSH = range(6)
_START = slice(6, 12)
_END = slice(12, 18)
_CONTACT = slice(18, 21)
_NORMAL = slice(21, 24)
_MOTION = slice(24, 27)
_LEG = 27
_PLAN_SIZE = 28


class PrimitiveExecutor(LeafSystem):
    """Inputs: `command` (PrimitiveCommand or None). Outputs: `desired_state` (12, to the controller)
    and `status` (phase, idle, executed, command_id, phase_end_time).

    `desired_state` is a state output port, so the controller reads it without calling Python;
    Python runs only in the periodic update (every `update_period`).
    """

    def __init__(self, config: PrimitiveConfig, home: np.ndarray):
        super().__init__()
        self._config = config
        self._home = np.asarray(home, float)
        self.DeclareAbstractInputPort("command", AbstractValue.Make(None))
        self._desired = self.DeclareDiscreteState(np.r_[self._home, np.zeros(6)])
        plan = np.zeros(_PLAN_SIZE)
        plan[_CMD] = -1
        plan[_START] = plan[_END] = self._home
        self._plan = self.DeclareDiscreteState(plan)
        self.DeclareStateOutputPort("desired_state", self._desired)
        self.DeclareVectorOutputPort("status", BasicVector(5), self._calc_status)
        self.DeclarePeriodicDiscreteUpdateEvent(config.update_period, 0.0, self._update)

    @property
    def config(self) -> PrimitiveConfig:
        return self._config

    @property
    def home(self) -> np.ndarray:
        return self._home.copy()

    def precontact_pose(self, context: Context) -> np.ndarray:
        plan = context.get_discrete_state(self._plan).value()
        return np.r_[plan[_CONTACT] + self._config.precontact_offset * plan[_NORMAL], self._tool_rpy(plan)]

    def _tool_rpy(self, plan: np.ndarray) -> np.ndarray:
        n = plan[_NORMAL]
        yaw = float(np.arctan2(n[1], n[0])) if self._config.align_yaw and np.hypot(n[0], n[1]) > 0.3 else 0.0
        return np.array([0.0, 0.0, yaw])

    def phase(self, context: Context) -> Phase:
        return Phase(int(context.get_discrete_state(self._plan).GetAtIndex(_PHASE)))

    def _calc_status(self, context: Context, output: BasicVector) -> None:
        plan = context.get_discrete_state(self._plan).value()
        phase = int(plan[_PHASE])
        output.SetFromVector([phase, float(phase == Phase.IDLE), plan[_EXEC], plan[_CMD], plan[_T1]])

    # -- the driver's side of the teleport hand-shake -------------------------------------------
    def acknowledge_precontact(self, context: Context, reached: bool) -> None:
        """Driver placed the gripper at the pre-contact pose (or found it in collision: skip)."""
        plan = context.get_mutable_discrete_state(self._plan).get_mutable_value()
        assert int(plan[_PHASE]) == Phase.PRECONTACT_REQUEST, "no pre-contact was requested"
        t = context.get_time()
        if not reached:
            plan[_EXEC] = 0.0
            self._enter(plan, Phase.IDLE, t, 0.0)
            self._hold(context, self._home)
            return
        plan[_EXEC] = 1.0
        pre = self.precontact_pose(context)
        self._hold(context, pre)
        self._approach(plan, t)

    def acknowledge_home(self, context: Context) -> None:
        plan = context.get_mutable_discrete_state(self._plan).get_mutable_value()
        assert int(plan[_PHASE]) == Phase.HOME_REQUEST, "no home move was requested"
        self._hold(context, self._home)
        self._enter(plan, Phase.SETTLE, context.get_time(), self._config.settle_duration)

    def acknowledge_settled(self, context: Context) -> None:
        """Driver observed the object at rest before the settle time ran out."""
        plan = context.get_mutable_discrete_state(self._plan).get_mutable_value()
        assert int(plan[_PHASE]) == Phase.SETTLE, "not settling"
        self._enter(plan, Phase.IDLE, context.get_time(), 0.0)

    # -- internals --------------------------------------------------------------------------------
    def _hold(self, context: Context, pose6: np.ndarray) -> None:
        context.get_mutable_discrete_state(self._desired).SetFromVector(np.r_[pose6, np.zeros(6)])

    @staticmethod
    def _enter(plan: np.ndarray, phase: Phase, t: float, duration: float) -> None:
        plan[_PHASE] = phase
        plan[_T0] = t
        plan[_T1] = t + duration

    def _segment(self, plan, phase, t, duration, start6, end6) -> None:
        self._enter(plan, phase, t, duration)
        plan[_START] = start6
        plan[_END] = end6

    def _at(self, plan: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Pose at position p with the primitive's tool orientation."""
        return np.r_[p, self._tool_rpy(plan)]

    def _approach(self, plan: np.ndarray, t: float) -> None:
        pre = np.r_[plan[_CONTACT] + self._config.precontact_offset * plan[_NORMAL], self._tool_rpy(plan)]
        self._segment(plan, Phase.APPROACH, t, self._config.approach_duration, pre, self._at(plan, plan[_CONTACT]))

    def _transit(self, plan: np.ndarray, phase: Phase, t: float, start6: np.ndarray, goal6: np.ndarray) -> None:
        """Leg 0: from start to above the goal at home height; leg 1 (in _advance): down to the goal."""
        over = np.r_[goal6[:2], self._home[2], goal6[3:]] if phase == Phase.TRANSIT_IN else np.r_[start6[:2], self._home[2], start6[3:]]
        plan[_LEG] = 0
        self._segment(plan, phase, t, 0.5 * self._config.transit_duration, start6, over)

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        cfg = self._config
        plan = discrete_state.get_mutable_vector(self._plan).get_mutable_value()
        desired = discrete_state.get_mutable_vector(self._desired).get_mutable_value()
        t = context.get_time()
        phase = Phase(int(plan[_PHASE]))
        if phase == Phase.IDLE:
            cmd = self.get_input_port(0).Eval(context)
            if cmd is not None and int(cmd.command_id) != int(plan[_CMD]):
                plan[_CMD] = cmd.command_id
                plan[_CONTACT] = cmd.contact_W
                n = np.asarray(cmd.normal_W, float)
                plan[_NORMAL] = n / max(np.linalg.norm(n), 1e-9)
                plan[_MOTION] = np.clip(cmd.motion, -1.0, 1.0)
                plan[_EXEC] = 0.0
                plan[_PUSH] = 0
                if cfg.precontact_mode == "move":
                    plan[_EXEC] = 1.0
                    pre = np.r_[plan[_CONTACT] + cfg.precontact_offset * plan[_NORMAL], self._tool_rpy(plan)]
                    self._transit(plan, Phase.TRANSIT_IN, t, desired[:6].copy(), pre)
                else:
                    self._enter(plan, Phase.PRECONTACT_REQUEST, t, 0.0)
            return
        if phase in (Phase.PRECONTACT_REQUEST, Phase.HOME_REQUEST):
            return  # the driver moves us on
        if t + 1e-9 >= plan[_T1]:
            self._advance(plan, phase, t)
            phase = Phase(int(plan[_PHASE]))
        if phase in (Phase.APPROACH, Phase.PUSH, Phase.RETREAT, Phase.TRANSIT_IN, Phase.TRANSIT_OUT):
            duration = max(plan[_T1] - plan[_T0], 1e-9)
            s = np.clip((t + cfg.update_period - plan[_T0]) / duration, 0.0, 1.0)
            velocity = (plan[_END] - plan[_START]) / duration if s < 1.0 else np.zeros(6)
            desired[:] = np.r_[plan[_START] + s * (plan[_END] - plan[_START]), velocity]

    def _advance(self, plan: np.ndarray, phase: Phase, t: float) -> None:
        cfg = self._config
        delta = cfg.action_scale * plan[_MOTION]
        if phase in (Phase.TRANSIT_IN, Phase.TRANSIT_OUT) and plan[_LEG] == 0:
            plan[_LEG] = 1
            goal = plan[_END].copy()
            end6 = (np.r_[plan[_CONTACT] + cfg.precontact_offset * plan[_NORMAL], self._tool_rpy(plan)]
                    if phase == Phase.TRANSIT_IN else self._home)
            self._segment(plan, phase, t, 0.5 * cfg.transit_duration, goal, end6)
        elif phase == Phase.TRANSIT_IN:
            self._approach(plan, t)
        elif phase == Phase.TRANSIT_OUT:
            self._enter(plan, Phase.SETTLE, t, cfg.settle_duration)
        elif phase == Phase.APPROACH or (phase == Phase.PUSH and plan[_PUSH] < cfg.action_repeat):
            k = int(plan[_PUSH])
            start = plan[_CONTACT] + k * delta
            plan[_PUSH] = k + 1
            self._segment(plan, Phase.PUSH, t, cfg.push_duration, self._at(plan, start), self._at(plan, start + delta))
        elif phase == Phase.PUSH:
            end = plan[_END]
            up = end[:3] + cfg.retreat_distance * (0.5 * plan[_NORMAL] + np.array([0.0, 0.0, 1.0]))
            self._segment(plan, Phase.RETREAT, t, cfg.retreat_duration, end, self._at(plan, up))
        elif phase == Phase.RETREAT:
            if cfg.precontact_mode == "move":
                self._transit(plan, Phase.TRANSIT_OUT, t, plan[_END].copy(), self._home)
            else:
                self._enter(plan, Phase.HOME_REQUEST, t, 0.0)
        elif phase == Phase.SETTLE:
            self._enter(plan, Phase.IDLE, t, 0.0)
