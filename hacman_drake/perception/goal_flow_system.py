"""GoalFlow: adds per-point goal flow to the observer's point set, from ground truth or registration.

Ground truth (simulation) reads the object pose from the station's `cheat.body_poses`;
registration (hardware) matches the observed object cloud to a recorded goal cloud.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from hacman_drake.perception.goal_flow import ground_truth_flow, mean_flow_distance
from hacman_drake.perception.registration import RegistrationConfig, register, registration_flow


class GoalFlow(LeafSystem):
    """Inputs: `observation` (dict), `goal_pose` (RigidTransform, ground truth) or `goal_cloud`
    (M x 3 array, registration), and in ground-truth mode `body_poses` (the plant's poses).
    Outputs: `observation` (dict with `flow`), `goal_distance` (mean flow norm, m)."""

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
        self.DeclareAbstractInputPort("observation", AbstractValue.Make(dict()))
        if source == "ground_truth":
            self.DeclareAbstractInputPort("goal_pose", AbstractValue.Make(RigidTransform()))
            self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        else:
            self.DeclareAbstractInputPort("goal_cloud", AbstractValue.Make(np.zeros((0, 3))))
        self.DeclareAbstractOutputPort("observation", lambda: AbstractValue.Make(dict()), self._calc)
        self.DeclareVectorOutputPort("goal_distance", BasicVector(1), self._calc_distance)

    def _calc(self, context: Context, output) -> None:
        obs = dict(self.GetInputPort("observation").Eval(context))
        if self._source == "ground_truth":
            X_WO = self.GetInputPort("body_poses").Eval(context)[self._body].GetAsMatrix4()
            X_WG = self.GetInputPort("goal_pose").Eval(context).GetAsMatrix4()
            obs["flow"] = ground_truth_flow(obs["points"], X_WO, X_WG, obs["object_mask"])
        else:
            goal = np.asarray(self.GetInputPort("goal_cloud").Eval(context))
            obj = (obs["object_mask"] > 0.5) & (obs["valid"] > 0.5)
            try:
                T = register(obs["points"][obj], goal, self._registration).T_goal_obs
                obs["flow"] = registration_flow(obs["points"], obs["object_mask"], T)
            except ValueError:
                obs["flow"] = np.zeros_like(obs["points"])
        output.set_value(obs)

    def _calc_distance(self, context: Context, output: BasicVector) -> None:
        obs = self.get_output_port(0).Eval(context)
        output.SetAtIndex(0, mean_flow_distance(obs["flow"], obs["object_mask"]))
