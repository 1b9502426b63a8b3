"""Shared fixtures: one task diagram per test module keeps the suite fast (building costs ~0.3 s)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform

from hacman_drake.scenario import Scenario
from hacman_drake.task.diagram import MakeTaskDiagram
from hacman_drake.task.drake_world import DrakeTaskWorld
from hacman_drake.task.world import reset_episode

CUBE_HALF = 0.03


class TaskSim:
    """A task diagram in its world (simulator + saved initial context), reset to cube-at-pose, gripper-home."""

    def __init__(self, scenario: Scenario | None = None, primitive=None):
        self.task = MakeTaskDiagram(scenario or Scenario(), primitive=primitive)
        self.world = DrakeTaskWorld(self.task)
        self.simulator = self.world.simulator
        self.root = self.world.root
        self.plant = self.task.station.plant
        self.plant_context = self.plant.GetMyMutableContextFromRoot(self.root)

    def reset(self, xyz=(0.0, 0.0, CUBE_HALF), settle: float = 0.2) -> None:
        X = np.eye(4)
        X[:3, 3] = xyz
        reset_episode(self.world, X, 0, self.task.station.scenario.gripper_home, settle)

    def object_pose(self) -> RigidTransform:
        return self.plant.GetFreeBodyPose(self.plant_context, self.task.station.object_body)


@pytest.fixture(scope="module")
def task_sim() -> TaskSim:
    return TaskSim()
