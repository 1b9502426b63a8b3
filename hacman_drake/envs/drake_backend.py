"""The Drake backend: the task diagram (station + observer + executor) inside one Simulator per object."""

from __future__ import annotations

import dataclasses as dc
from typing import Any

from hacman_drake.control.primitive import PrimitiveConfig
from hacman_drake.envs.backend import WorldBackend
from hacman_drake.perception.point_cloud import PerceptionConfig
from hacman_drake.scenario import Scenario
from hacman_drake.task.diagram import MakeTaskDiagram, TaskDiagram
from hacman_drake.task.drake_world import DrakeTaskWorld


class DrakeBackend(WorldBackend):
    def __init__(self, scenario: Scenario, perception: PerceptionConfig, primitive: PrimitiveConfig,
                 reset_settle: float, meshcat: Any = None):
        self.scenario = scenario

        def make_world(spec, scene: tuple = ()) -> DrakeTaskWorld:
            world_scenario = dc.replace(scenario, object_sdf=str(spec.sdf_path))
            if scene:
                world_scenario = dc.replace(world_scenario, scene_object_sdfs=[str(s.sdf_path) for s in scene])
            task = MakeTaskDiagram(world_scenario, perception, primitive, meshcat=meshcat)
            return DrakeTaskWorld(task)

        super().__init__(make_world, scenario.gripper_home, reset_settle)

    # -- handles for Drake users (tests, demo, policy system) --------------------------------------
    @property
    def task_diagram(self) -> TaskDiagram | None:
        return None if self.world is None else self.world.task

    @property
    def simulator(self):
        return None if self.world is None else self.world.simulator
