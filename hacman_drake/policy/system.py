"""HACManPolicy: a learned (or scripted) policy as a Drake LeafSystem that commands the executor.

It decides only when the executor reports idle and has finished the policy's last command, so
one decision = one primitive, exactly as one env step. The command and the critic map are
abstract state, so the executor and viewers read them without re-running the network.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, LeafSystem, State

from hacman_drake.control.primitive import ExecutorStatus, PrimitiveConfig
from hacman_drake.control.primitives import configure, make_library, primitive_valid
from hacman_drake.envs.action_modes import command_for
from hacman_drake.envs.spaces import ActionLayout, InvalidActionError
from hacman_drake.perception.observation import Observation


class HACManPolicy(LeafSystem):
    """Inputs: `observation` (Observation with flow), `executor.status` (ExecutorStatus vector), and
    for a state-input policy (`policy.observes_state`) `state`, the pose vector of
    policy/state_input.PoseState, handed to the policy as the observation's "state".
    Outputs: `command` (PrimitiveCommand or None), `critic_map` (CriticMap or None), `decisions`
    (count, budget).

    `policy` is any object with `decide(obs_dict) -> Decision` (policy/decision.py), e.g. the
    checkpoint's HybridPolicy or ScriptedPolicy. It makes at most `budget` decisions (state, set
    per episode), so a runner can let the object settle before the first one.
    """

    def __init__(self, policy, period: float = 0.01, budget: int = 10**9):
        super().__init__()
        self._policy = policy
        self._layout = getattr(policy, "layout", None) or ActionLayout()  # what its actions hold
        self._library = None
        if self._layout.num_primitives > 1:
            self._library = make_library(configure(PrimitiveConfig(), self._layout))
        self._obs_port = self.DeclareAbstractInputPort("observation", AbstractValue.Make(Observation.empty()))
        self._status_port = self.DeclareVectorInputPort("executor.status", ExecutorStatus.SIZE)
        self._state_port = None
        if getattr(policy, "observes_state", False):
            self._state_port = self.DeclareVectorInputPort("state", policy.state_size)
        self._command = self.DeclareAbstractState(AbstractValue.Make(None))
        self._critic = self.DeclareAbstractState(AbstractValue.Make(None))
        self._count = self.DeclareDiscreteState([0.0, float(budget)])  # decisions made, budget
        self.DeclareStateOutputPort("command", self._command)
        self.DeclareStateOutputPort("critic_map", self._critic)
        self.DeclareStateOutputPort("decisions", self._count)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._decide)

    def reset(self, context: Context, budget: int = 0) -> None:
        """Start a new episode: no command pending, no decisions made, `budget` allowed."""
        context.get_mutable_abstract_state(self._command).set_value(None)
        context.get_mutable_abstract_state(self._critic).set_value(None)
        context.get_mutable_discrete_state(self._count).SetFromVector([0.0, float(budget)])

    def set_budget(self, context: Context, budget: int) -> None:
        context.get_mutable_discrete_state(self._count).SetAtIndex(1, float(budget))

    def _decide(self, context: Context, state: State) -> None:
        status = ExecutorStatus.from_vector(self._status_port.Eval(context))
        pending = context.get_abstract_state(self._command).get_value()
        count, budget = (int(v) for v in context.get_discrete_state(self._count).value())
        if not status.idle or (pending is not None and status.command_id != pending.command_id):
            return  # executor busy, or has not yet taken our last command
        if count >= budget:
            return
        obs: Observation = self._obs_port.Eval(context)
        if not np.any(obs.object_points_mask):
            return  # nothing to touch: hold (the episode runner reports the failure)
        obs_dict = obs.as_dict()
        if self._state_port is not None:
            obs_dict["state"] = np.asarray(self._state_port.Eval(context), np.float32)
        if self._library is not None:
            obs_dict["primitive_valid"] = primitive_valid(self._library, obs_dict)
        decision = self._policy.decide(obs_dict)
        try:  # the policy's action mode: a contact point (HACMan), or a baseline's (envs/action_modes.py)
            cmd = command_for(getattr(self._policy, "mode", "point"), decision.action, obs_dict, count + 1, self._layout)
        except InvalidActionError as err:  # a policy bug must never become a gripper motion
            raise RuntimeError(f"policy produced an invalid action: {err}") from err
        state.get_mutable_abstract_state(self._command).set_value(cmd)
        state.get_mutable_abstract_state(self._critic).set_value(decision.critic_map)
        state.get_mutable_discrete_state(self._count).SetFromVector([count + 1.0, float(budget)])
