"""Inverse-dynamics impedance controller for the floating gripper.

The gripper rides a virtual 6-joint chain (x, y, z, roll, pitch, yaw), so joint space *is* the
pose of the hand: a desired joint state is a desired pose and twist. Drake's C++
InverseDynamicsController does the per-step work, so no Python runs inside the physics loop.
"""

from __future__ import annotations

from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import Diagram, DiagramBuilder

from hacman_drake.scenario import GripperGains
from hacman_drake.station.parsing import add_models

GRIPPER_JOINTS = ("x", "y", "z", "roll", "pitch", "yaw")
NUM_GRIPPER_DOF = len(GRIPPER_JOINTS)


def make_gripper_control_plant(gripper_sdf: str, gravity: list[float] | None = None) -> MultibodyPlant:
    """A plant holding only the gripper chain: the controller's model of the robot."""
    plant = MultibodyPlant(time_step=0.0)
    add_models(Parser(plant), gripper_sdf)
    if gravity is not None:
        plant.mutable_gravity_field().set_gravity_vector(gravity)
    plant.Finalize()
    assert plant.num_positions() == NUM_GRIPPER_DOF == plant.num_velocities() == plant.num_actuators()
    return plant


class GripperImpedanceController(Diagram):
    """tau = M(q) (kp (q_d - q) + kd (v_d - v)) + C(q, v) v - tau_g(q), a compliant joint-space impedance.

    Ports: input `desired_state` (12: pose x y z r p y, then twist), input `estimated_state` (12),
    output `actuation` (6, in the gripper's actuator order, which follows its joints).
    """

    def __init__(self, gripper_sdf: str, gains: GripperGains, gravity: list[float] | None = None):
        super().__init__()
        self._control_plant = make_gripper_control_plant(gripper_sdf, gravity)
        kp, kd = gains.vectors()
        builder = DiagramBuilder()
        idc = builder.AddNamedSystem(
            "inverse_dynamics",
            InverseDynamicsController(self._control_plant, kp, 0.0 * kp, kd, False),
        )
        builder.ExportInput(idc.get_input_port_desired_state(), "desired_state")
        builder.ExportInput(idc.get_input_port_estimated_state(), "estimated_state")
        builder.ExportOutput(idc.get_output_port_control(), "actuation")
        builder.BuildInto(self)

    @property
    def control_plant(self) -> MultibodyPlant:
        return self._control_plant
