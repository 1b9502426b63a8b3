"""`MujocoBackend`: the MuJoCo twin behind the env's `Backend` protocol (`engine="mujoco"`).

One `TwinWorld` (MjModel + MjData) per object, built once from the same SDF files the Drake
station loads and cached; reset restores it with mj_resetData and sets qpos, as the Drake backend
restores a saved context. Observations come from ray-cast depth and label images at Drake's camera
poses through the project's own perception functions, with the Drake observer's workspace crop
and its sampling seed (seed, simulated time in ms).
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from hacman_drake.control.primitive import PrimitiveCommand, PrimitiveConfig
from hacman_drake.perception.point_cloud import (
    CameraFrame,
    PerceptionConfig,
    SegmentedCloud,
    fixed_size_observation,
    segment_and_downsample,
    workspace_box,
)
from hacman_drake.scenario import Scenario
from hacman_drake.station.sim_driver import PrimitiveOutcome
from hacman_drake.twin.mjcf import TwinPhysics
from hacman_drake.twin.raycast import RayCamera
from hacman_drake.twin.scene import scene_from_scenario
from hacman_drake.twin.world import TwinWorld


class MujocoBackend:
    def __init__(
        self,
        scenario: Scenario,
        perception: PerceptionConfig,
        primitive: PrimitiveConfig,
        reset_settle: float,
        physics: TwinPhysics | None = None,
    ):
        self.scenario = scenario
        self.physics = physics or TwinPhysics()
        self._perception = perception
        self._primitive = primitive
        self._reset_settle = reset_settle
        self._worlds: dict[str, TwinWorld] = {}
        self._world: TwinWorld | None = None
        self._cameras = [RayCamera.from_spec(c) for c in scenario.cameras]
        self._workspace = workspace_box(scenario.bin_bounds.lower, scenario.bin_bounds.upper)
        self._seed = 0
        self.timing = {"physics": 0.0, "rendering": 0.0, "perception": 0.0, "steps": 0, "sim_seconds": 0.0}

    @property
    def world(self) -> TwinWorld | None:
        return self._world

    # -- Backend -----------------------------------------------------------------------------------
    def load_object(self, spec) -> None:
        if spec.name not in self._worlds:
            scene = scene_from_scenario(self.scenario, object_sdf=spec.sdf_path)
            self._worlds[spec.name] = TwinWorld(scene, self.scenario, self._primitive, self.physics)
        self._world = self._worlds[spec.name]

    def load_object_sdf(self, sdf_path) -> None:
        """Load an object straight from an SDF file (tests, the Drake-side scenario's object)."""
        from types import SimpleNamespace

        self.load_object(SimpleNamespace(name=str(sdf_path), sdf_path=sdf_path))

    def reset(self, X_WO: np.ndarray, sampling_seed: int) -> None:
        self._seed = int(sampling_seed) % (2**31)
        self._world.reset(X_WO)
        self._world.advance_to(self._reset_settle)

    def execute(self, command: PrimitiveCommand) -> PrimitiveOutcome:
        t0 = time.perf_counter()
        try:
            outcome = self._world.run_primitive(command)
        finally:
            self.timing["physics"] += time.perf_counter() - t0
            self.timing["steps"] += 1
        self.timing["sim_seconds"] += outcome.sim_seconds
        return outcome

    def frames(self, full: bool = False) -> list[CameraFrame]:
        """One frame per camera; `full` casts every pixel, else only those label segmentation keeps."""
        w = self._world
        stride = 1 if full else self._perception.background_pixel_stride
        return [
            cam.capture(w.model, w.data, w.visual_groups, w.geom_label, int(w.object_body), stride) for cam in self._cameras
        ]

    def segmented_cloud(self, frames: list[CameraFrame] | None = None) -> SegmentedCloud:
        frames = self.frames() if frames is None else frames
        return segment_and_downsample(frames, *self._workspace, self._perception, object_labels={int(self._world.object_body)})

    def observe(self) -> dict[str, np.ndarray]:
        t0 = time.perf_counter()
        frames = self.frames()
        t1 = time.perf_counter()
        cloud = self.segmented_cloud(frames)
        rng = np.random.default_rng([self._seed, int(round(self._world.time * 1000.0))])
        obs = fixed_size_observation(cloud, self._perception, rng)
        self.timing["rendering"] += t1 - t0
        self.timing["perception"] += time.perf_counter() - t1
        return obs

    def object_pose(self) -> np.ndarray:
        return self._world.object_pose()

    def set_object_pose(self, X_WO: np.ndarray) -> None:
        self._world.set_object_pose(X_WO)

    def render_rgb(self) -> np.ndarray | None:
        """Camera 0 in colour through MuJoCo's offscreen renderer, or None where no GL works."""
        w = self._world
        cam = self.scenario.cameras[0]
        try:
            # A fresh context per picture, closed at once: a MuJoCo EGL context left current in
            # the process breaks Drake's VTK EGL rendering (eglMakeCurrent errors) in the same process.
            with mujoco.Renderer(w.model, cam.height, cam.width) as renderer:
                mujoco.mj_forward(w.model, w.data)
                renderer.update_scene(w.data, camera=cam.name)
                return renderer.render().copy()
        except Exception:  # no usable GL backend on this machine: rendering is optional
            return None
