"""Shared fixtures: one task diagram per test module keeps the suite fast (building costs ~0.3 s)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from hacman_drake.scenario import Scenario
from hacman_drake.station.sim_driver import set_gripper
from hacman_drake.station.task import MakeTaskDiagram

CUBE_HALF = 0.03


class TaskSim:
    """A task diagram with its simulator, reset to cube-at-pose, gripper-home."""

    def __init__(self, scenario: Scenario | None = None):
        self.task = MakeTaskDiagram(scenario or Scenario())
        self.simulator = Simulator(self.task.diagram)
        self.root = self.simulator.get_mutable_context()
        self.plant = self.task.station.plant
        self.plant_context = self.plant.GetMyMutableContextFromRoot(self.root)
        self.initial = self.root.Clone()

    def reset(self, xyz=(0.0, 0.0, CUBE_HALF), settle: float = 0.2) -> None:
        self.root.SetTimeStateAndParametersFrom(self.initial)
        self.plant.SetFreeBodyPose(self.plant_context, self.task.station.object_body, RigidTransform(np.asarray(xyz, float)))
        set_gripper(self.task, self.root, np.asarray(self.task.station.scenario.gripper_home))
        self.task.diagram.GetInputPort("primitive.command").FixValue(self.root, None)
        self.simulator.Initialize()
        self.simulator.AdvanceTo(settle)

    def object_pose(self) -> RigidTransform:
        return self.plant.GetFreeBodyPose(self.plant_context, self.task.station.object_body)


@pytest.fixture(scope="module")
def task_sim() -> TaskSim:
    return TaskSim()
