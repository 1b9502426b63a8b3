"""`MujocoBackend`: the MuJoCo twin behind the env's backend (`engine="mujoco"`).

One `TwinWorld` (MjModel + MjData) per object, built once from the same SDF files the Drake
station loads and cached; a reset restores it with mj_resetData (the same `reset_episode` the
Drake backend runs), and the same primitive driver and perception code run on it.
"""

from __future__ import annotations

import dataclasses as dc

from hacman_drake.control.primitive import PrimitiveConfig
from hacman_drake.envs.backend import WorldBackend
from hacman_drake.perception.point_cloud import CameraFrame, PerceptionConfig, SegmentedCloud
from hacman_drake.scenario import Scenario
from hacman_drake.twin.mjcf import TwinPhysics
from hacman_drake.twin.scene import scene_from_scenario
from hacman_drake.twin.world import TwinWorld


class MujocoBackend(WorldBackend):
    def __init__(self, scenario: Scenario, perception: PerceptionConfig, primitive: PrimitiveConfig,
                 reset_settle: float, physics: TwinPhysics | None = None):
        self.scenario = scenario
        self.physics = physics or TwinPhysics()

        def make_world(spec, clutter: tuple = ()) -> TwinWorld:
            with_clutter = dc.replace(scenario, scene_object_sdfs=[str(s.sdf_path) for s in clutter]) if clutter else scenario
            scene = scene_from_scenario(with_clutter, object_sdf=spec.sdf_path)
            return TwinWorld(scene, scenario, primitive, self.physics, perception)

        super().__init__(make_world, scenario.gripper_home, reset_settle)

    def load_object_sdf(self, sdf_path) -> None:
        """Load an object straight from an SDF file (tests, the Drake-side scenario's object)."""
        from types import SimpleNamespace

        self.load_object(SimpleNamespace(name=str(sdf_path), sdf_path=sdf_path))

    def frames(self, full: bool = False) -> list[CameraFrame]:
        return self.world.frames(full)

    def segmented_cloud(self, frames: list[CameraFrame] | None = None) -> SegmentedCloud:
        return self.world.observe_frames(self.frames() if frames is None else frames)[1]

