"""One object's MuJoCo world: the model, the gripper's impedance law, and the primitive driver.

The primitive is the project's own `PrimitiveExecutor` (a Drake LeafSystem used here as a plain
state machine: its periodic update is evaluated on its own context every control period), so
the twin runs the very same phases, timings, yaw alignment and retreat as the Drake station.
The driver loop and its teleports copy `station.sim_driver.run_primitive` step for step,
including Drake's timing: at each 10 ms tick the physics advances with the desired state the
executor held *before* that tick's update (simultaneous discrete updates in Drake).

Control law, every MuJoCo step (between mj_step1 and mj_step2, so M and the bias are current):
    tau = M_gg(q) (kp (q_d - q) + kd (v_d - v)) + qfrc_bias_g
which is Drake's InverseDynamicsController (M vd* + C v - tau_g) on the gripper's own dofs; the
object is a separate kinematic tree, so the gripper block of M is the gripper's M.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hacman_drake.control.primitive import Phase, PrimitiveCommand, PrimitiveConfig, PrimitiveExecutor
from hacman_drake.scenario import Scenario
from hacman_drake.station.sim_driver import PrimitiveOutcome, SimulationError
from hacman_drake.twin.mjcf import (
    COLLISION_GROUP,
    GRIPPER,
    VISUAL_GROUP,
    TwinPhysics,
    emit_mjcf,
    gripper_joint_names,
    object_body_name,
    object_pose7,
)
from hacman_drake.twin.scene import TaskScene, quat_to_matrix


class TwinWorld:
    def __init__(self, scene: TaskScene, scenario: Scenario, primitive: PrimitiveConfig, physics: TwinPhysics):
        self.scene = scene
        self.physics = physics
        self.xml = emit_mjcf(scene, physics)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        jids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in gripper_joint_names(scene)]
        self._gq = np.array([m.jnt_qposadr[j] for j in jids])
        self._gv = np.array([m.jnt_dofadr[j] for j in jids])
        self.object_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, object_body_name(scene))
        free = m.body_jntadr[self.object_body]
        self._oq = int(m.jnt_qposadr[free])
        self._ov = int(m.jnt_dofadr[free])
        self.kp, self.kd = scenario.gripper_gains.vectors()
        self.home = np.asarray(scenario.gripper_home, float)

        period = primitive.update_period
        self.substeps = int(round(period / physics.timestep))
        if abs(self.substeps * physics.timestep - period) > 1e-9:
            raise ValueError(f"the MuJoCo step {physics.timestep} must divide the control period {period}")
        self.period = period
        self.executor = PrimitiveExecutor(primitive, self.home)
        self._ex_ctx = self.executor.CreateDefaultContext()
        self.executor.get_input_port(0).FixValue(self._ex_ctx, None)
        self._ex_initial = self._ex_ctx.Clone()

        names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(m.ngeom)]
        collision = m.geom_group == COLLISION_GROUP
        is_gripper = np.array([n.startswith(GRIPPER + "/") for n in names])
        self._gripper_geoms = np.flatnonzero(collision & is_gripper)
        self._other_geoms = np.flatnonzero(collision & ~is_gripper)
        self.visual_groups = np.zeros(6, np.uint8)
        self.visual_groups[VISUAL_GROUP] = 1
        self.geom_label = m.geom_bodyid.astype(np.int32)  # label = body id, as Drake labels bodies
        self._acc = np.zeros(m.nv)
        self._Ma = np.zeros(m.nv)
        self.time = 0.0
        self._next_tick = 0

    @property
    def executor_context(self):
        """The executor's own context (drive it by hand in tests, as sim_driver does Drake's)."""
        return self._ex_ctx

    # -- state -------------------------------------------------------------------------------------
    def reset(self, X_WO: np.ndarray) -> None:
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[self._oq : self._oq + 7] = object_pose7(np.asarray(X_WO, float))
        self.set_gripper(self.home)
        self._ex_ctx.SetTimeStateAndParametersFrom(self._ex_initial)
        self.executor.get_input_port(0).FixValue(self._ex_ctx, None)
        self.time = 0.0
        self._next_tick = 0
        mujoco.mj_forward(m, d)

    def set_gripper(self, pose6: np.ndarray) -> None:
        self.data.qpos[self._gq] = pose6
        self.data.qvel[self._gv] = 0.0
        mujoco.mj_kinematics(self.model, self.data)

    def gripper_q(self) -> np.ndarray:
        return self.data.qpos[self._gq].copy()

    def object_pose(self) -> np.ndarray:
        q = self.data.qpos[self._oq : self._oq + 7]
        X = np.eye(4)
        X[:3, :3] = quat_to_matrix(q[3:7])
        X[:3, 3] = q[:3]
        return X

    def set_object_pose(self, X_WO: np.ndarray) -> None:
        """Teleport the object and leave it at rest."""
        self.data.qpos[self._oq : self._oq + 7] = object_pose7(np.asarray(X_WO, float))
        self.data.qvel[self._ov : self._ov + 6] = 0.0
        mujoco.mj_kinematics(self.model, self.data)

    def object_is_still(self, config: PrimitiveConfig) -> bool:
        v = self.data.qvel[self._ov : self._ov + 6]  # world linear velocity of the origin, body angular
        return bool(np.linalg.norm(v[:3]) < config.settled_speed and np.linalg.norm(v[3:]) < config.settled_angular_speed)

    def gripper_collides(self, margin: float = 0.0) -> bool:
        """Drake's rule: any gripper collision geometry within `margin` of (or into) another one."""
        m, d = self.model, self.data
        mujoco.mj_kinematics(m, d)
        for g in self._gripper_geoms:
            for o in self._other_geoms:
                if mujoco.mj_geomDistance(m, d, int(g), int(o), margin + 0.01, None) <= margin:
                    return True
        return False

    # -- time --------------------------------------------------------------------------------------
    def advance_to(self, t: float) -> None:
        """Run every control tick strictly before `t` (Drake handles events at the end time later)."""
        while self._next_tick * self.period < t - 1e-9:
            self._tick(self._next_tick * self.period)
            self._next_tick += 1
        self.time = t

    def _tick(self, t: float) -> None:
        desired = self._ex_ctx.get_discrete_state(0).get_value().copy()  # held before this update
        self._ex_ctx.SetTime(t)
        self._ex_ctx.SetDiscreteState(self.executor.EvalUniquePeriodicDiscreteUpdate(self._ex_ctx))
        self._physics(desired)

    def _physics(self, desired: np.ndarray) -> None:
        m, d = self.model, self.data
        q_d, v_d = desired[:6], desired[6:]
        for _ in range(self.substeps):
            mujoco.mj_step1(m, d)
            self._acc[:] = 0.0
            self._acc[self._gv] = self.kp * (q_d - d.qpos[self._gq]) + self.kd * (v_d - d.qvel[self._gv])
            mujoco.mj_mulM(m, d, self._Ma, self._acc)
            d.ctrl[:] = self._Ma[self._gv] + d.qfrc_bias[self._gv]
            mujoco.mj_step2(m, d)
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))) or d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
            raise SimulationError("non-finite MuJoCo state during the primitive")

    # -- the primitive (mirrors station.sim_driver.run_primitive) ------------------------------------
    def run_primitive(self, command: PrimitiveCommand, max_iterations: int = 1000) -> PrimitiveOutcome:
        ex, ctx, cfg = self.executor, self._ex_ctx, self.executor.config
        period = cfg.update_period
        t_start = self.time
        ex.get_input_port(0).FixValue(ctx, command)
        self.advance_to(t_start + period * 1.0001)
        ctx.SetTime(self.time)
        if ex.phase(ctx) != Phase.PRECONTACT_REQUEST:
            raise RuntimeError(f"executor did not take command {command.command_id} (phase {ex.phase(ctx).name})")
        self.set_gripper(ex.precontact_pose(ctx))
        if self.gripper_collides():
            self.set_gripper(ex.home)
            ex.acknowledge_precontact(ctx, reached=False)
            return PrimitiveOutcome(False, "pre-contact pose in collision", self.time - t_start)
        ex.acknowledge_precontact(ctx, reached=True)
        status_port = ex.GetOutputPort("status")
        for _ in range(max_iterations):
            ctx.SetTime(self.time)
            phase = ex.phase(ctx)
            if phase == Phase.IDLE:
                break
            if phase == Phase.HOME_REQUEST:
                self.set_gripper(ex.home)
                ex.acknowledge_home(ctx)
                continue
            if phase == Phase.SETTLE and self.object_is_still(cfg):
                ex.acknowledge_settled(ctx)
                continue
            status = status_port.Eval(ctx)
            t_next = max(status[4], self.time) + period * 1.0001
            if phase == Phase.SETTLE:
                t_next = min(t_next, self.time + 5 * period)
            self.advance_to(t_next)
        else:
            raise RuntimeError("primitive did not finish: executor stuck")
        return PrimitiveOutcome(True, "executed", self.time - t_start)
