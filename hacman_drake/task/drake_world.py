"""The Drake task diagram inside one Simulator, as a `TaskWorld` (see task/world.py).

The sim-only privileges the primitive driver uses live here: set the gripper pose directly (the
paper does the same for the pre-contact placement), test it for collision, and read the
object's velocity to end the settle phase early. A hardware build answers none of them: its
executor moves to pre-contact itself.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context

from hacman_drake.control.driver import SimulationError
from hacman_drake.control.primitive import PrimitiveCommand, PrimitiveExecutor
from hacman_drake.perception.observation import Observation
from hacman_drake.task.diagram import TaskDiagram
from hacman_drake.task.world import on_table


class DrakeTaskWorld:
    """One object's task diagram, its Simulator and the context it resets to (no rebuild per episode)."""

    def __init__(self, task: TaskDiagram):
        self.task = task
        self.simulator = Simulator(task.diagram)
        self.simulator.set_target_realtime_rate(0.0)
        self.root = self.simulator.get_mutable_context()
        st = task.station
        self._plant, self._body = st.plant, st.object_body
        self._scene_bodies = list(st.scene_object_bodies)
        self._plant_ctx = self._plant.GetMyMutableContextFromRoot(self.root)
        self._ex_ctx = task.executor.GetMyMutableContextFromRoot(self.root)
        self._observer_ctx = task.observer.GetMyMutableContextFromRoot(self.root)
        self._gripper_ids = set()
        for body_index in self._plant.GetBodyIndices(st.gripper):
            self._gripper_ids.update(self._plant.GetCollisionGeometriesForBody(self._plant.get_body(body_index)))
        self._clear_inputs()
        # What a reset restores: time and state (not a whole context clone, whose SceneGraph
        # parameters carry a copy of the render engine).
        self._initial_time = self.root.get_time()
        self._initial_discrete = self.root.get_discrete_state().Clone()
        self._initial_abstract = self.root.get_abstract_state().Clone() if self.root.num_abstract_states() else None
        self._initial_continuous = self.root.get_continuous_state().Clone() if self.root.num_continuous_states() else None

    @property
    def executor(self) -> PrimitiveExecutor:
        return self.task.executor

    @property
    def time(self) -> float:
        return self.root.get_time()

    # -- the driver's World -------------------------------------------------------------------------
    def executor_context(self) -> Context:
        return self._ex_ctx

    def command(self, command: PrimitiveCommand | None) -> None:
        self.task.command_input.FixValue(self.root, command)

    def advance_to(self, t: float) -> None:
        """Simulate to time t. What makes the physics fail (a non-finite state, or Drake giving up
        on a step: "Error control wants to select step smaller than minimum allowed", seen once in
        5,000 6D steps) raises SimulationError, which the env records as a failed step."""
        try:
            self.simulator.AdvanceTo(t)
        except RuntimeError as err:
            raise SimulationError(f"the simulator failed during the primitive: {err}") from err
        if not np.all(np.isfinite(self._plant.GetPositions(self._plant_ctx))):
            raise SimulationError("non-finite plant state during the primitive")

    def set_gripper(self, pose6: np.ndarray) -> None:
        gripper = self.task.station.gripper
        self._plant.SetPositions(self._plant_ctx, gripper, pose6)
        self._plant.SetVelocities(self._plant_ctx, gripper, np.zeros(6))

    def gripper_pose(self) -> np.ndarray:
        """The gripper's floating-joint positions (x y z roll pitch yaw)."""
        return self._plant.GetPositions(self._plant_ctx, self.task.station.gripper).copy()

    def gripper_collides(self, margin: float = 0.0) -> bool:
        """Any gripper collision geometry within `margin` of (or penetrating) another geometry."""
        qo = self.task.query_object_output.Eval(self.root)
        for pair in qo.ComputeSignedDistancePairwiseClosestPoints(max_distance=margin):
            if (pair.id_A in self._gripper_ids) != (pair.id_B in self._gripper_ids) and pair.distance <= margin:
                return True
        return False

    def object_is_still(self) -> bool:
        """The target, and every scene object still on the table, below the settle speeds."""
        cfg = self.executor.config
        for body in (self._body, *self._scene_bodies):
            if body is not self._body and not on_table(self._plant.EvalBodyPoseInWorld(self._plant_ctx, body).translation()):
                continue  # fell off the table: it never comes to rest, and it is out of the task
            V = self._plant.EvalBodySpatialVelocityInWorld(self._plant_ctx, body)
            if not (np.linalg.norm(V.translational()) < cfg.settled_speed
                    and np.linalg.norm(V.rotational()) < cfg.settled_angular_speed):
                return False
        return True

    # -- the task's TaskWorld -----------------------------------------------------------------------
    def restore_initial(self) -> None:
        """Time and state only: parameters never change during an episode (the sampling seed is set
        after this), and copying them would clone SceneGraph's geometry state with its render
        engine, whose VTK pipelines then rebuild on the next render (~30 ms per reset)."""
        root = self.root
        root.SetTime(self._initial_time)
        root.get_mutable_discrete_state().SetFrom(self._initial_discrete)
        if self._initial_abstract is not None:
            root.get_mutable_abstract_state().SetFrom(self._initial_abstract)
        if self._initial_continuous is not None:
            root.get_mutable_continuous_state().SetFrom(self._initial_continuous)
        self._clear_inputs()

    def set_sampling_seed(self, seed: int) -> None:
        self.task.observer.set_sampling_seed(self._observer_ctx, seed)

    def set_object_pose(self, X_WO: np.ndarray) -> None:
        self._plant.SetFreeBodyPose(self._plant_ctx, self._body, RigidTransform(np.asarray(X_WO, float)))
        self._plant.SetFreeBodySpatialVelocity(self._plant_ctx, self._body, SpatialVelocity(np.zeros(3), np.zeros(3)))

    def object_pose(self) -> np.ndarray:
        return self._plant.EvalBodyPoseInWorld(self._plant_ctx, self._body).GetAsMatrix4()

    def set_scene_object_poses(self, poses: list[np.ndarray]) -> None:
        """Teleport the scene objects (in the station's order), at rest."""
        if len(poses) != len(self._scene_bodies):
            raise ValueError(f"{len(poses)} poses for {len(self._scene_bodies)} scene objects")
        for body, X in zip(self._scene_bodies, poses):
            self._plant.SetFreeBodyPose(self._plant_ctx, body, RigidTransform(np.asarray(X, float)))
            self._plant.SetFreeBodySpatialVelocity(self._plant_ctx, body, SpatialVelocity(np.zeros(3), np.zeros(3)))

    def scene_object_poses(self) -> list[np.ndarray]:
        return [self._plant.EvalBodyPoseInWorld(self._plant_ctx, b).GetAsMatrix4() for b in self._scene_bodies]

    def initialize(self) -> None:
        self.simulator.Initialize()

    def observe(self, timing: dict | None = None) -> Observation:
        t0 = time.perf_counter()
        station, station_ctx = self.task.station.diagram, self.task.station.diagram.GetMyContextFromRoot(self.root)
        for name in self.task.camera_image_outputs:  # render first (cached in the context) to time it apart
            station.GetOutputPort(name).Eval(station_ctx)
        t1 = time.perf_counter()
        obs = self.task.observation_output.Eval(self.root).copy()
        if timing is not None:
            timing["rendering"] += t1 - t0
            timing["perception"] += time.perf_counter() - t1
        return obs

    def render_rgb(self) -> np.ndarray:
        station = self.task.station.diagram
        ctx = station.GetMyContextFromRoot(self.root)
        image = station.GetOutputPort(f"{self.task.station.scenario.cameras[0].name}.rgb_image").Eval(ctx)
        return np.asarray(image.data)[..., :3].copy()

    # -- internals ----------------------------------------------------------------------------------
    def _clear_inputs(self) -> None:
        """Open loop: no command pending. Closed loop: the policy idle with no decisions allowed yet."""
        if self.task.policy is None:
            self.task.command_input.FixValue(self.root, None)
        else:
            self.task.policy.reset(self.task.policy.GetMyMutableContextFromRoot(self.root), budget=0)
