"""Runs one primitive inside a Simulator, performing the sim-only teleports the executor requests.

The paper sets the gripper directly to the pre-contact pose in simulation and skips the action
if the gripper would be in collision there; this module is that privilege, kept out of the
executor so that a hardware driver can answer the same requests with real motions.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context

from hacman_drake.control.primitive import Phase, PrimitiveCommand
from hacman_drake.station.task import TaskDiagram


class SimulationError(RuntimeError):
    """The physics produced a non-finite state; the step is recorded as failed."""


@dc.dataclass
class PrimitiveOutcome:
    executed: bool
    reason: str
    sim_seconds: float


def gripper_collides(task: TaskDiagram, root: Context, margin: float = 0.0) -> bool:
    """True if any gripper collision geometry is within `margin` of (or penetrates) another geometry."""
    st = task.station
    plant = st.plant
    qo = task.diagram.GetOutputPort("cheat.query_object").Eval(root)
    gripper_ids = set()
    for body_index in plant.GetBodyIndices(st.gripper):
        gripper_ids.update(plant.GetCollisionGeometriesForBody(plant.get_body(body_index)))
    for pair in qo.ComputeSignedDistancePairwiseClosestPoints(max_distance=margin):
        if (pair.id_A in gripper_ids) != (pair.id_B in gripper_ids) and pair.distance <= margin:
            return True
    return False


def set_gripper(task: TaskDiagram, root: Context, pose6: np.ndarray) -> None:
    st = task.station
    plant_ctx = st.plant.GetMyMutableContextFromRoot(root)
    st.plant.SetPositions(plant_ctx, st.gripper, pose6)
    st.plant.SetVelocities(plant_ctx, st.gripper, np.zeros(6))


def object_is_still(task: TaskDiagram, root: Context) -> bool:
    st, cfg = task.station, task.executor.config
    V = st.plant.EvalBodySpatialVelocityInWorld(st.plant.GetMyContextFromRoot(root), st.object_body)
    return bool(np.linalg.norm(V.translational()) < cfg.settled_speed and np.linalg.norm(V.rotational()) < cfg.settled_angular_speed)


def run_primitive(task: TaskDiagram, simulator: Simulator, command: PrimitiveCommand, max_iterations: int = 1000) -> PrimitiveOutcome:
    """Feed `command` on `primitive.command`, answer the executor's requests, return when it is idle."""
    root = simulator.get_mutable_context()
    ex = task.executor
    period = ex.config.update_period
    task.diagram.GetInputPort("primitive.command").FixValue(root, command)
    simulator.AdvanceTo(root.get_time() + period * 1.0001)  # the executor latches the command
    phase = ex.phase(ex.GetMyContextFromRoot(root))
    if phase != Phase.PRECONTACT_REQUEST:
        raise RuntimeError(f"executor did not take command {command.command_id} (phase {phase.name})")
    return drive_until_idle(task, simulator, max_iterations, t_start=root.get_time() - period)


def drive_until_idle(task: TaskDiagram, simulator: Simulator, max_iterations: int = 1000,
                     t_start: float | None = None) -> PrimitiveOutcome:
    """The executor holds a command in PRECONTACT_REQUEST: teleport, run it, answer HOME_REQUEST."""
    root = simulator.get_mutable_context()
    ex = task.executor
    ex_ctx = ex.GetMyMutableContextFromRoot(root)
    period = ex.config.update_period
    t_start = root.get_time() if t_start is None else t_start
    pre = ex.precontact_pose(ex_ctx)
    set_gripper(task, root, pre)
    if gripper_collides(task, root):
        set_gripper(task, root, ex.home)
        ex.acknowledge_precontact(ex_ctx, reached=False)
        return PrimitiveOutcome(False, "pre-contact pose in collision", root.get_time() - t_start)
    ex.acknowledge_precontact(ex_ctx, reached=True)
    plant = task.station.plant
    for _ in range(max_iterations):
        phase = ex.phase(ex_ctx)
        if phase == Phase.IDLE:
            break
        if phase == Phase.HOME_REQUEST:
            set_gripper(task, root, ex.home)
            ex.acknowledge_home(ex_ctx)
            continue
        if phase == Phase.SETTLE and object_is_still(task, root):
            ex.acknowledge_settled(ex_ctx)
            continue
        status = task.diagram.GetOutputPort("executor.status").Eval(root)
        t_next = max(status[4], root.get_time()) + period * 1.0001
        if phase == Phase.SETTLE:  # check for rest every few control periods
            t_next = min(t_next, root.get_time() + 5 * period)
        simulator.AdvanceTo(t_next)
        if not np.all(np.isfinite(plant.GetPositions(plant.GetMyContextFromRoot(root)))):
            raise SimulationError("non-finite plant state during the primitive")
    else:
        raise RuntimeError("primitive did not finish: executor stuck")
    return PrimitiveOutcome(True, "executed", root.get_time() - t_start)
