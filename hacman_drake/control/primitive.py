"""The primitive executor (paper, Appendix A.5) as a Drake state machine.

Given a command (a primitive of the library, a contact point and outward normal on the object
cloud, and the primitive's parameters in [-1,1]^d) the primitive (control/primitives.py) plans a
pre-contact pose and timed pose segments; for HACMan's push: pre-contact 2 cm out along the normal
-> approach the contact -> a * 2 cm, three times -> retreat. The executor runs the plan, then goes
home -> settle -> idle. It only writes the gripper's desired state; the pre-contact and home moves
are "teleports" that a driver performs (a simulator sets the plant state, hardware would plan a
free-space move) while the executor waits in a `*_REQUEST` phase.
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
    PUSH = 3  # the primitive's contact motion (push repeats, a poke's strike)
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
    # The library (control/primitives.py) and the push's action-space options (paper App. C):
    # contact "point" (orientation from the normal) | "6d" (ZYX Euler orientation at contact);
    # motion "3d" (translation) | "6d" (plus a ZYX Euler delta rotation per action repeat).
    primitives: tuple[str, ...] = ("push",)
    contact: str = "point"
    motion: str = "3d"
    rotation_scale: float = 0.25  # rad per action repeat at |a| = 1 (6-D motion)
    poke_distance: float = 0.03  # strike depth past the surface at strength 0
    poke_duration: float = 0.05
    poke_max_normal_z: float = 0.5  # poke only side faces

    @property
    def max_duration(self) -> float:
        return self.approach_duration + self.action_repeat * self.push_duration + self.retreat_duration + self.settle_duration


@dc.dataclass
class PrimitiveCommand:
    """One action for the executor; `command_id` must change for a new action to start.

    `precontact_offset` > 0 replaces the config's for this command (Regress Contact Location
    approaches from the top at the object's size). `delta`: No Contact Location's action, the
    primitive's motion segments start where the gripper is held (contact_W/normal_W unused): no
    pre-contact, no approach, no retreat, no home; the gripper stays at the end of its motion.
    """

    command_id: int
    contact_W: np.ndarray
    normal_W: np.ndarray
    motion: np.ndarray  # the primitive's parameters (at least its param_dim; extra entries are ignored)
    primitive: int = 0  # index into the executor's library
    precontact_offset: float = 0.0
    delta: bool = False


@dc.dataclass(frozen=True)
class ExecutorStatus:
    """The executor's `status` output (a 5-vector, so C++ systems and LCM can read it) by name."""

    phase: Phase
    idle: bool
    executed: bool  # the last command passed its pre-contact check and ran
    command_id: int  # the last command taken
    phase_end_time: float  # when the current phase ends (simulated seconds)

    SIZE = 5

    @classmethod
    def from_vector(cls, v) -> "ExecutorStatus":
        v = np.asarray(v, float)
        return cls(Phase(int(v[0])), bool(v[1] > 0.5), bool(v[2] > 0.5), int(v[3]), float(v[4]))

    def to_vector(self) -> np.ndarray:
        return np.array([float(self.phase), float(self.idle), float(self.executed), float(self.command_id),
                         self.phase_end_time])


class _Plan:
    """Named view of the executor's `plan` discrete state (a flat vector, so contexts clone cheaply).

    The current segment interpolates 6-D poses (x y z roll pitch yaw) from `start` to `end` over
    [t0, t1]; the primitive's segments wait in `table` (rows: phase, duration, start6, end6).
    """

    HEADER = 35
    ROW = 14
    _SLICES = {"start": slice(6, 12), "end": slice(12, 18), "contact": slice(18, 21), "normal": slice(21, 24),
               "precontact": slice(27, 33)}
    _SCALARS = {"t0": 1, "t1": 2, "command_id": 3, "executed": 4, "segment": 5, "primitive": 24, "segments": 25,
                "leg": 26, "offset": 33, "delta": 34}

    def __init__(self, vector: np.ndarray):
        object.__setattr__(self, "v", vector)

    @classmethod
    def size(cls, max_segments: int) -> int:
        return cls.HEADER + cls.ROW * max_segments

    @classmethod
    def initial(cls, home: np.ndarray, max_segments: int = 5) -> np.ndarray:
        plan = cls(np.zeros(cls.size(max_segments)))
        plan.command_id = -1
        plan.start = plan.end = plan.precontact = home
        return plan.v

    @property
    def phase(self) -> Phase:
        return Phase(int(self.v[0]))

    @phase.setter
    def phase(self, value: Phase) -> None:
        self.v[0] = int(value)

    def row(self, k: int) -> np.ndarray:
        return self.v[self.HEADER + self.ROW * k: self.HEADER + self.ROW * (k + 1)]

    def store(self, plan) -> None:
        """Write a PrimitivePlan's pre-contact pose and segments (it must fit the table)."""
        rows = (len(self.v) - self.HEADER) // self.ROW
        if len(plan.segments) > rows:
            raise ValueError(f"plan has {len(plan.segments)} segments; the executor holds {rows}")
        self.precontact = plan.precontact
        self.segments = len(plan.segments)
        self.segment = 0
        for k, seg in enumerate(plan.segments):
            r = self.row(k)
            r[0], r[1], r[2:8], r[8:14] = int(seg.phase), seg.duration, seg.start, seg.end

    def __getattr__(self, name: str):
        if name in _Plan._SLICES:
            return self.v[_Plan._SLICES[name]]
        if name in _Plan._SCALARS:
            return self.v[_Plan._SCALARS[name]]
        raise AttributeError(name)

    def __setattr__(self, name: str, value) -> None:
        if name in _Plan._SLICES:
            self.v[_Plan._SLICES[name]] = value
        elif name in _Plan._SCALARS:
            self.v[_Plan._SCALARS[name]] = value
        elif name == "phase":
            object.__setattr__(self, name, value)
        else:
            raise AttributeError(f"the plan has no field {name!r}")


_WAITING = frozenset({int(Phase.PRECONTACT_REQUEST), int(Phase.HOME_REQUEST)})
_MOTION = frozenset({int(Phase.APPROACH), int(Phase.PUSH), int(Phase.RETREAT), int(Phase.TRANSIT_IN), int(Phase.TRANSIT_OUT)})


class PrimitiveExecutor(LeafSystem):
    """Inputs: `command` (PrimitiveCommand or None). Outputs: `desired_state` (12, to the controller)
    and `status` (ExecutorStatus as a 5-vector: phase, idle, executed, command_id, phase_end_time).

    `desired_state` is a state output port, so the controller reads it without calling Python;
    Python runs only in the periodic update (every `update_period`). The primitives it can run are
    `library` (default: config.primitives, from control/primitives.py); a command names one by index.
    """

    def __init__(self, config: PrimitiveConfig, home: np.ndarray, library=None):
        super().__init__()
        from hacman_drake.control.primitives import make_library

        self._config = config
        self._home = np.asarray(home, float)
        self._library = list(library) if library is not None else make_library(config)
        max_segments = max(p.max_segments for p in self._library)
        self._command_port = self.DeclareAbstractInputPort("command", AbstractValue.Make(None))
        self._desired = self.DeclareDiscreteState(np.r_[self._home, np.zeros(6)])
        self._plan = self.DeclareDiscreteState(_Plan.initial(self._home, max_segments))
        self._desired_port = self.DeclareStateOutputPort("desired_state", self._desired)
        self._status_port = self.DeclareVectorOutputPort("status", BasicVector(ExecutorStatus.SIZE), self._calc_status)
        self.DeclarePeriodicDiscreteUpdateEvent(config.update_period, 0.0, self._update)

    @property
    def config(self) -> PrimitiveConfig:
        return self._config

    @property
    def library(self) -> list:
        """The primitives (control/primitives.Primitive), in command-index order."""
        return list(self._library)

    @property
    def home(self) -> np.ndarray:
        return self._home.copy()

    def get_command_input_port(self):
        return self._command_port

    def get_desired_state_output_port(self):
        return self._desired_port

    def get_status_output_port(self):
        return self._status_port

    def _plan_view(self, context: Context) -> _Plan:
        return _Plan(context.get_discrete_state(self._plan).value())

    def _mutable_plan(self, context: Context) -> _Plan:
        return _Plan(context.get_mutable_discrete_state(self._plan).get_mutable_value())

    def precontact_pose(self, context: Context) -> np.ndarray:
        """The latched command's pre-contact pose (the driver teleports there and checks collisions)."""
        return self._plan_view(context).precontact.copy()

    def status(self, context: Context) -> ExecutorStatus:
        return ExecutorStatus.from_vector(self._status_port.Eval(context))

    def phase(self, context: Context) -> Phase:
        return self._plan_view(context).phase

    def running_delta(self, context: Context) -> bool:
        """A delta command (no pre-contact hand-shake) is being executed."""
        plan = self._plan_view(context)
        return plan.phase != Phase.IDLE and plan.delta > 0.5

    def _calc_status(self, context: Context, output: BasicVector) -> None:
        plan = self._plan_view(context)
        status = ExecutorStatus(plan.phase, plan.phase == Phase.IDLE, bool(plan.executed > 0.5),
                                int(plan.command_id), float(plan.t1))
        output.SetFromVector(status.to_vector())

    # -- the driver's side of the teleport hand-shake -------------------------------------------
    def acknowledge_precontact(self, context: Context, reached: bool) -> None:
        """Driver placed the gripper at the pre-contact pose (or found it in collision: skip)."""
        plan = self._mutable_plan(context)
        assert plan.phase == Phase.PRECONTACT_REQUEST, "no pre-contact was requested"
        t = context.get_time()
        if not reached:
            plan.executed = 0.0
            self._enter(plan, Phase.IDLE, t, 0.0)
            self._hold(context, self._home)
            return
        plan.executed = 1.0
        self._hold(context, plan.precontact)
        self._next_segment(plan, t)

    def acknowledge_home(self, context: Context) -> None:
        plan = self._mutable_plan(context)
        assert plan.phase == Phase.HOME_REQUEST, "no home move was requested"
        self._hold(context, self._home)
        self._enter(plan, Phase.SETTLE, context.get_time(), self._config.settle_duration)

    def acknowledge_settled(self, context: Context) -> None:
        """Driver observed the object at rest before the settle time ran out."""
        plan = self._mutable_plan(context)
        assert plan.phase == Phase.SETTLE, "not settling"
        self._enter(plan, Phase.IDLE, context.get_time(), 0.0)

    def hold(self, context: Context, pose6: np.ndarray) -> None:
        """Hold the gripper at pose6 while idle (the driver placed it there: delta mode's start)."""
        assert self._plan_view(context).phase == Phase.IDLE, "hold() while a command runs"
        self._hold(context, np.asarray(pose6, float))

    # -- internals --------------------------------------------------------------------------------
    def _hold(self, context: Context, pose6: np.ndarray) -> None:
        context.get_mutable_discrete_state(self._desired).SetFromVector(np.r_[pose6, np.zeros(6)])

    @staticmethod
    def _enter(plan: _Plan, phase: Phase, t: float, duration: float) -> None:
        plan.phase = phase
        plan.t0 = t
        plan.t1 = t + duration

    def _segment(self, plan: _Plan, phase: Phase, t: float, duration: float, start6, end6) -> None:
        self._enter(plan, phase, t, duration)
        plan.start = start6
        plan.end = end6

    def _next_segment(self, plan: _Plan, t: float) -> bool:
        """Start the plan's next segment; False when none is left."""
        k = int(plan.segment)
        if k >= int(plan.segments):
            return False
        r = plan.row(k)
        plan.segment = k + 1
        self._segment(plan, Phase(int(r[0])), t, float(r[1]), r[2:8], r[8:14])
        return True

    def _transit(self, plan: _Plan, phase: Phase, t: float, start6: np.ndarray, goal6: np.ndarray) -> None:
        """Leg 0: from start to above the goal at home height; leg 1 (in _advance): down to the goal."""
        over = np.r_[goal6[:2], self._home[2], goal6[3:]] if phase == Phase.TRANSIT_IN else np.r_[start6[:2], self._home[2], start6[3:]]
        plan.leg = 0
        self._segment(plan, phase, t, 0.5 * self._config.transit_duration, start6, over)

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        # Runs every control period inside AdvanceTo, so the hot path (an interpolated motion
        # segment, or a phase that waits) reads the plan vector by index, without the _Plan view
        # or numpy helpers; it computes exactly what the readable version below it would.
        v = discrete_state.get_mutable_vector(self._plan).get_mutable_value()
        phase = int(v[0])
        if phase == Phase.IDLE:
            self._take_command(context, _Plan(v), discrete_state)
            return
        if phase in _WAITING:
            return  # the driver moves us on
        t = context.get_time()
        if t + 1e-9 >= v[2]:  # plan.t1: the segment is over
            self._advance(_Plan(v), Phase(phase), t)
            phase = int(v[0])
        if phase in _MOTION:
            t0, t1 = v[1], v[2]
            duration = max(t1 - t0, 1e-9)
            s = (t + self._config.update_period - t0) / duration
            s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
            start, delta = v[6:12], v[12:18] - v[6:12]
            desired = discrete_state.get_mutable_vector(self._desired).get_mutable_value()
            desired[:6] = start + s * delta
            desired[6:] = delta / duration if s < 1.0 else 0.0

    def _take_command(self, context: Context, plan: _Plan, discrete_state: DiscreteValues) -> None:
        """IDLE: latch a command whose id is new; plan it with its primitive (skip it if invalid there)."""
        cmd = self._command_port.Eval(context)
        if cmd is None or int(cmd.command_id) == int(plan.command_id):
            return
        plan.command_id = cmd.command_id
        plan.contact = cmd.contact_W
        n = np.asarray(cmd.normal_W, float)
        plan.normal = n / max(np.linalg.norm(n), 1e-9)
        k = int(getattr(cmd, "primitive", 0))
        if not 0 <= k < len(self._library):
            raise ValueError(f"command {cmd.command_id} names primitive {k}; the library has {len(self._library)}")
        primitive = self._library[k]
        params = np.clip(np.asarray(cmd.motion, float).reshape(-1), -1.0, 1.0)
        if len(params) < primitive.param_dim:
            raise ValueError(f"{primitive.name} needs {primitive.param_dim} parameters, command "
                             f"{cmd.command_id} has {len(params)}")
        plan.primitive = k
        plan.executed = 0.0
        plan.offset = float(getattr(cmd, "precontact_offset", 0.0) or 0.0)
        plan.delta = float(bool(getattr(cmd, "delta", False)))
        t = context.get_time()
        if plan.delta > 0.5:  # from the held pose, straight into the primitive's motion
            held = discrete_state.get_mutable_vector(self._desired).get_value()[:6].copy()
            plan.contact = held[:3]
            plan.normal = np.array([0.0, 0.0, 1.0])
            full = primitive.plan(plan.contact.copy(), plan.normal.copy(), params[:primitive.param_dim])
            plan.store(dc.replace(full, segments=tuple(s for s in full.segments if s.phase == Phase.PUSH)))
            plan.executed = 1.0
            self._next_segment(plan, t)
            return
        if not primitive.is_valid(plan.contact[None], plan.normal[None])[0]:
            self._enter(plan, Phase.IDLE, t, 0.0)  # precondition fails: skipped, as a colliding pre-contact
            return
        if plan.offset > 0:  # the command's pre-contact distance replaces the config's
            primitive = type(primitive)(dc.replace(primitive.config, precontact_offset=plan.offset))
        plan.store(primitive.plan(plan.contact.copy(), plan.normal.copy(), params[:primitive.param_dim]))
        if self._config.precontact_mode == "move":
            plan.executed = 1.0
            desired = discrete_state.get_mutable_vector(self._desired).get_value()
            self._transit(plan, Phase.TRANSIT_IN, t, desired[:6].copy(), plan.precontact.copy())
        else:
            self._enter(plan, Phase.PRECONTACT_REQUEST, t, 0.0)

    def _advance(self, plan: _Plan, phase: Phase, t: float) -> None:
        cfg = self._config
        if phase in (Phase.TRANSIT_IN, Phase.TRANSIT_OUT) and plan.leg == 0:
            plan.leg = 1
            goal = plan.end.copy()
            end6 = plan.precontact.copy() if phase == Phase.TRANSIT_IN else self._home
            self._segment(plan, phase, t, 0.5 * cfg.transit_duration, goal, end6)
        elif phase == Phase.TRANSIT_OUT:
            self._enter(plan, Phase.SETTLE, t, cfg.settle_duration)
        elif phase == Phase.SETTLE:
            self._enter(plan, Phase.IDLE, t, 0.0)
        elif not self._next_segment(plan, t):  # the plan is done (TRANSIT_IN continues with segment 0)
            if plan.delta > 0.5:  # delta mode: stay where the motion ended
                self._enter(plan, Phase.SETTLE, t, cfg.settle_duration)
            elif cfg.precontact_mode == "move":
                self._transit(plan, Phase.TRANSIT_OUT, t, plan.end.copy(), self._home)
            else:
                self._enter(plan, Phase.HOME_REQUEST, t, 0.0)
