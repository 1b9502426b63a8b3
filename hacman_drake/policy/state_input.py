"""PoseState: the state baselines' observation (App. B) as a Drake system, so they close the loop too.

A state baseline sees poses, not points: the object's and the goal's (and, in delta mode, the
gripper's), each as position + quaternion, as `envs.action_modes.state_vector` builds them for
the env. In simulation the object's pose is the plant's (`cheat.body_poses`), which is what the
env gives these baselines; a real setup would need a pose tracker in its place, which this
project does not have, so the hardware build refuses them (task/diagram.py).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from hacman_drake.envs import action_modes as modes


class PoseState(LeafSystem):
    """Inputs: `body_poses` (the plant's RigidTransforms), `goal_pose` (RigidTransform), and with
    `with_gripper` `gripper.state` (the gripper's floating-joint q (x y z roll pitch yaw) then v).
    Output: `state`, the state vector the env hands a state baseline (float, 14 or 21 numbers)."""

    GRIPPER_Q = 6  # x y z roll pitch yaw, the head of gripper.state

    def __init__(self, object_body_index: int, with_gripper: bool = False):
        super().__init__()
        self._body = int(object_body_index)
        self._poses = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self._goal = self.DeclareAbstractInputPort("goal_pose", AbstractValue.Make(RigidTransform()))
        self._gripper = self.DeclareVectorInputPort("gripper.state", 2 * self.GRIPPER_Q) if with_gripper else None
        size = modes.state_dim("delta" if with_gripper else "point")
        self.DeclareVectorOutputPort("state", size, self._calc_state)

    def _calc_state(self, context: Context, output: BasicVector) -> None:
        X_WO = self._poses.Eval(context)[self._body].GetAsMatrix4()
        X_WG = self._goal.Eval(context).GetAsMatrix4()
        X_WE = None
        if self._gripper is not None:
            X_WE = modes.pose6_to_matrix(np.asarray(self._gripper.Eval(context))[: self.GRIPPER_Q])
        output.SetFromVector(modes.state_vector(X_WO, X_WG, X_WE).astype(float))
