"""The Drake backend: the task diagram (station + observer + executor) inside one Simulator per object."""

from __future__ import annotations

import dataclasses as dc
import time
from typing import Any

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.analysis import Simulator

from hacman_drake.control.primitive import PrimitiveCommand, PrimitiveConfig
from hacman_drake.perception.point_cloud import PerceptionConfig
from hacman_drake.scenario import Scenario
from hacman_drake.station.sim_driver import PrimitiveOutcome, run_primitive, set_gripper
from hacman_drake.station.task import MakeTaskDiagram, TaskDiagram


@dc.dataclass
class _ObjectSlot:
    """One object's diagram, simulator and the context it resets to (no rebuild per episode)."""

    task: TaskDiagram
    simulator: Simulator
    initial_context: Any


class DrakeBackend:
    def __init__(
        self,
        scenario: Scenario,
        perception: PerceptionConfig,
        primitive: PrimitiveConfig,
        reset_settle: float,
        meshcat: Any = None,
    ):
        self.scenario = scenario
        self._perception = perception
        self._primitive = primitive
        self._reset_settle = reset_settle
        self._meshcat = meshcat
        self._slots: dict[str, _ObjectSlot] = {}
        self._slot: _ObjectSlot | None = None
        self.timing = {"physics": 0.0, "rendering": 0.0, "perception": 0.0, "steps": 0, "sim_seconds": 0.0}

    # -- handles for Drake users (tests, demo, policy system) --------------------------------------
    @property
    def task_diagram(self) -> TaskDiagram | None:
        return None if self._slot is None else self._slot.task

    @property
    def simulator(self) -> Simulator | None:
        return None if self._slot is None else self._slot.simulator

    # -- Backend ---------------------------------------------------------------------------------
    def load_object(self, spec) -> None:
        if spec.name not in self._slots:
            scenario = dc.replace(self.scenario, object_sdf=str(spec.sdf_path))
            task = MakeTaskDiagram(scenario, self._perception, self._primitive, meshcat=self._meshcat)
            simulator = Simulator(task.diagram)
            simulator.set_target_realtime_rate(0.0)
            root = simulator.get_mutable_context()
            task.diagram.GetInputPort("primitive.command").FixValue(root, None)
            self._slots[spec.name] = _ObjectSlot(task, simulator, root.Clone())
        self._slot = self._slots[spec.name]

    def reset(self, X_WO: np.ndarray, sampling_seed: int) -> None:
        slot = self._slot
        root = slot.simulator.get_mutable_context()
        root.SetTimeStateAndParametersFrom(slot.initial_context)
        slot.task.observer.set_sampling_seed(slot.task.observer.GetMyMutableContextFromRoot(root), sampling_seed)
        st = slot.task.station
        plant_ctx = st.plant.GetMyMutableContextFromRoot(root)
        st.plant.SetFreeBodyPose(plant_ctx, st.object_body, RigidTransform(X_WO))
        st.plant.SetFreeBodySpatialVelocity(plant_ctx, st.object_body, SpatialVelocity(np.zeros(3), np.zeros(3)))
        set_gripper(slot.task, root, np.asarray(self.scenario.gripper_home))
        slot.task.diagram.GetInputPort("primitive.command").FixValue(root, None)
        slot.simulator.Initialize()
        slot.simulator.AdvanceTo(self._reset_settle)

    def execute(self, command: PrimitiveCommand) -> PrimitiveOutcome:
        t0 = time.perf_counter()
        try:
            outcome = run_primitive(self._slot.task, self._slot.simulator, command)
        finally:
            self.timing["physics"] += time.perf_counter() - t0
            self.timing["steps"] += 1
        self.timing["sim_seconds"] += outcome.sim_seconds
        return outcome

    def observe(self) -> dict[str, np.ndarray]:
        slot = self._slot
        root = slot.simulator.get_context()
        station = slot.task.station.diagram
        station_ctx = station.GetMyContextFromRoot(root)
        t0 = time.perf_counter()
        for cam in self.scenario.cameras:  # render first (cached in the context) to time it apart
            station.GetOutputPort(f"{cam.name}.depth_image").Eval(station_ctx)
            station.GetOutputPort(f"{cam.name}.label_image").Eval(station_ctx)
        t1 = time.perf_counter()
        raw = slot.task.diagram.GetOutputPort("observation").Eval(root)
        self.timing["rendering"] += t1 - t0
        self.timing["perception"] += time.perf_counter() - t1
        return {k: v.copy() for k, v in raw.items()}

    def object_pose(self) -> np.ndarray:
        st = self._slot.task.station
        ctx = st.plant.GetMyContextFromRoot(self._slot.simulator.get_context())
        return st.plant.EvalBodyPoseInWorld(ctx, st.object_body).GetAsMatrix4()

    def set_object_pose(self, X_WO: np.ndarray) -> None:
        """Put the object at X_WO at rest (velocity zeroed)."""
        st = self._slot.task.station
        ctx = st.plant.GetMyMutableContextFromRoot(self._slot.simulator.get_mutable_context())
        st.plant.SetFreeBodyPose(ctx, st.object_body, RigidTransform(X_WO))
        st.plant.SetFreeBodySpatialVelocity(ctx, st.object_body, SpatialVelocity(np.zeros(3), np.zeros(3)))

    def render_rgb(self) -> np.ndarray | None:
        station = self._slot.task.station.diagram
        ctx = station.GetMyContextFromRoot(self._slot.simulator.get_context())
        image = station.GetOutputPort(f"{self.scenario.cameras[0].name}.rgb_image").Eval(ctx)
        return np.asarray(image.data)[..., :3].copy()
