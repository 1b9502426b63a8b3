"""GoalFlow: adds per-point goal flow to the observer's point set, from ground truth or registration.

Ground truth (simulation) reads the object pose from the station's `cheat.body_poses`;
registration (hardware) matches the observed object cloud to a recorded goal cloud. Both go
through `goal_flow.estimate_goal_flow`, the same function the gym env uses.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, Context, LeafSystem, ValueProducer

from hacman_drake.perception.goal_flow import FlowEstimate, estimate_goal_flow
from hacman_drake.perception.observation import Observation
from hacman_drake.perception.registration import RegistrationConfig


class GoalFlow(LeafSystem):
    """Inputs: `observation` (Observation), `goal_pose` (RigidTransform, ground truth) or `goal_cloud`
    (M x 3 array, registration), and in ground-truth mode `body_poses` (the plant's poses).
    Outputs: `observation` (Observation with flow), `goal_distance` (mean flow norm, m; inf when
    registration failed)."""

    def __init__(self, source: str = "ground_truth", object_body_index: int | None = None,
                 registration: RegistrationConfig | None = None):
        super().__init__()
        if source not in ("ground_truth", "registration"):
            raise ValueError(f"unknown goal source {source!r}")
        if source == "ground_truth" and object_body_index is None:
            raise ValueError("ground-truth goal flow needs the object's body index")
        self._source = source
        self._body = object_body_index
        self._registration = registration or RegistrationConfig()
        self._obs_port = self.DeclareAbstractInputPort("observation", AbstractValue.Make(Observation.empty()))
        if source == "ground_truth":
            self._goal_port = self.DeclareAbstractInputPort("goal_pose", AbstractValue.Make(RigidTransform()))
            self._poses_port = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        else:
            self._goal_port = self.DeclareAbstractInputPort("goal_cloud", AbstractValue.Make(np.zeros((0, 3))))
        empty = FlowEstimate(np.zeros((0, 3), np.float32), float("nan"))
        self._estimate = self.DeclareCacheEntry(
            "flow_estimate", ValueProducer(allocate=lambda: AbstractValue.Make(empty), calc=self._calc_estimate),
            {self.all_input_ports_ticket()})
        self.DeclareAbstractOutputPort(
            "observation", lambda: AbstractValue.Make(Observation.empty()),
            lambda ctx, out: out.set_value(self._obs_port.Eval(ctx).with_flow(self._estimate.Eval(ctx).flow_n3)),
            {self._estimate.ticket()})
        self.DeclareVectorOutputPort("goal_distance", BasicVector(1),
                                     lambda ctx, out: out.SetAtIndex(0, self._estimate.Eval(ctx).distance),
                                     {self._estimate.ticket()})

    def _calc_estimate(self, context: Context, output) -> None:
        obs = self._obs_port.Eval(context)
        if self._source == "ground_truth":
            X_WO = self._poses_port.Eval(context)[self._body].GetAsMatrix4()
            estimate = estimate_goal_flow(obs, X_WO=X_WO, X_WG=self._goal_port.Eval(context).GetAsMatrix4())
        else:
            estimate = estimate_goal_flow(obs, goal_cloud_m3=np.asarray(self._goal_port.Eval(context)),
                                          registration_config=self._registration)
        output.set_value(estimate)
