"""One object's MuJoCo world: the model, the gripper's impedance law, and the `TaskWorld` protocol.

The primitive is the project's own `PrimitiveExecutor` (a Drake LeafSystem used here as a plain
state machine: its periodic update is evaluated on its own context every control period), so
the twin runs the very same phases, timings, yaw alignment and retreat as the Drake station, and
the very same driver (control/driver.py) runs it. Time follows Drake's: at each 10 ms tick the
physics advances with the desired state the executor held *before* that tick's update
(simultaneous discrete updates in Drake). Observations come from ray-cast depth and label
images at Drake's camera poses through the same `perception.point_cloud.observe`.

Control law, every MuJoCo step (between mj_step1 and mj_step2, so M and the bias are current):
    tau = M_gg(q) (kp (q_d - q) + kd (v_d - v)) + qfrc_bias_g
which is Drake's InverseDynamicsController (M vd* + C v - tau_g) on the gripper's own dofs; the
object is a separate kinematic tree, so the gripper block of M is the gripper's M.
"""

from __future__ import annotations

import mujoco
import numpy as np

import time

from hacman_drake.control.driver import SimulationError
from hacman_drake.control.primitive import PrimitiveCommand, PrimitiveConfig, PrimitiveExecutor
from hacman_drake.perception.observation import Observation
from hacman_drake.perception.point_cloud import CameraFrame, PerceptionConfig, SegmentedCloud, Segmentation, observe
from hacman_drake.poses import quat_to_matrix
from hacman_drake.scenario import Scenario
from hacman_drake.task.world import on_table
from hacman_drake.twin.mjcf import (
    COLLISION_GROUP,
    GRIPPER,
    VISUAL_GROUP,
    TwinPhysics,
    emit_mjcf,
    gripper_joint_names,
    object_body_name,
    object_pose7,
    scene_object_body_names,
)
from hacman_drake.twin.raycast import RayCamera
from hacman_drake.twin.scene import TaskScene


class TwinWorld:
    def __init__(self, scene: TaskScene, scenario: Scenario, primitive: PrimitiveConfig, physics: TwinPhysics,
                 perception: PerceptionConfig | None = None):
        self.scene = scene
        self.scenario = scenario
        self.perception = perception or PerceptionConfig()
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
        # Clutter: each scene object's free-joint qpos and qvel addresses.
        scene_bodies = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in scene_object_body_names(scene)]
        self._scene_q = [int(m.jnt_qposadr[m.body_jntadr[b]]) for b in scene_bodies]
        self._scene_v = [int(m.jnt_dofadr[m.body_jntadr[b]]) for b in scene_bodies]
        self.kp, self.kd = scenario.gripper_gains.vectors()
        self.home = np.asarray(scenario.gripper_home, float)

        period = primitive.update_period
        self.substeps = int(round(period / physics.timestep))
        if abs(self.substeps * physics.timestep - period) > 1e-9:
            raise ValueError(f"the MuJoCo step {physics.timestep} must divide the control period {period}")
        self.period = period
        self.executor = PrimitiveExecutor(primitive, self.home)
        self._ex_ctx = self.executor.CreateDefaultContext()
        self.executor.get_command_input_port().FixValue(self._ex_ctx, None)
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
        self._cameras = [RayCamera.from_spec(c) for c in scenario.cameras]
        self._segmentation = Segmentation.for_bin(scenario.bin_bounds.lower, scenario.bin_bounds.upper,
                                                  {int(self.object_body)})
        self._sampling_seed = 0

    def executor_context(self):
        """The executor's own context at the world's time (the driver and tests drive it by hand)."""
        self._ex_ctx.SetTime(self.time)
        return self._ex_ctx

    def command(self, command: PrimitiveCommand | None) -> None:
        self.executor.get_command_input_port().FixValue(self._ex_ctx, command)

    # -- state -------------------------------------------------------------------------------------
    def restore_initial(self) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self._ex_ctx.SetTimeStateAndParametersFrom(self._ex_initial)
        self.command(None)
        self.time = 0.0
        self._next_tick = 0

    def set_sampling_seed(self, seed: int) -> None:
        self._sampling_seed = int(seed) % (2**31)

    def initialize(self) -> None:
        mujoco.mj_forward(self.model, self.data)

    def set_gripper(self, pose6: np.ndarray) -> None:
        self.data.qpos[self._gq] = pose6
        self.data.qvel[self._gv] = 0.0
        mujoco.mj_kinematics(self.model, self.data)

    def gripper_q(self) -> np.ndarray:
        return self.data.qpos[self._gq].copy()

    def gripper_pose(self) -> np.ndarray:
        """The gripper's joint positions (x y z roll pitch yaw), as the Drake world's."""
        return self.gripper_q()

    def object_pose(self) -> np.ndarray:
        return self._pose_at(self._oq)

    def _pose_at(self, qadr: int) -> np.ndarray:
        q = self.data.qpos[qadr : qadr + 7]
        X = np.eye(4)
        X[:3, :3] = quat_to_matrix(q[3:7])
        X[:3, 3] = q[:3]
        return X

    def set_object_pose(self, X_WO: np.ndarray) -> None:
        """Teleport the object and leave it at rest."""
        self.data.qpos[self._oq : self._oq + 7] = object_pose7(np.asarray(X_WO, float))
        self.data.qvel[self._ov : self._ov + 6] = 0.0
        mujoco.mj_kinematics(self.model, self.data)

    def set_scene_object_poses(self, poses: list[np.ndarray]) -> None:
        """Teleport the scene objects (in the scene's order), at rest."""
        if len(poses) != len(self._scene_q):
            raise ValueError(f"{len(poses)} poses for {len(self._scene_q)} scene objects")
        for q, v, X in zip(self._scene_q, self._scene_v, poses):
            self.data.qpos[q : q + 7] = object_pose7(np.asarray(X, float))
            self.data.qvel[v : v + 6] = 0.0
        mujoco.mj_kinematics(self.model, self.data)

    def scene_object_poses(self) -> list[np.ndarray]:
        return [self._pose_at(q) for q in self._scene_q]

    def object_is_still(self) -> bool:
        """The target, and every scene object still on the table, below the settle speeds (Drake's rule)."""
        config = self.executor.config
        for q, v0 in ((self._oq, self._ov), *zip(self._scene_q, self._scene_v)):
            if q != self._oq and not on_table(self.data.qpos[q : q + 3]):
                continue
            v = self.data.qvel[v0 : v0 + 6]  # world linear velocity of the origin, body angular
            if not (np.linalg.norm(v[:3]) < config.settled_speed and np.linalg.norm(v[3:]) < config.settled_angular_speed):
                return False
        return True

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

    # -- observation -------------------------------------------------------------------------------
    def frames(self, full: bool = False) -> list[CameraFrame]:
        """One frame per camera; `full` casts every pixel, else only those label segmentation keeps."""
        stride = 1 if full else self.perception.background_pixel_stride
        return [cam.capture(self.model, self.data, self.visual_groups, self.geom_label, int(self.object_body), stride)
                for cam in self._cameras]

    def observe_frames(self, frames: list[CameraFrame]) -> tuple[Observation, SegmentedCloud]:
        return observe(frames, self.perception, self._segmentation, self._sampling_seed, self.time)

    def observe(self, timing: dict | None = None) -> Observation:
        t0 = time.perf_counter()
        frames = self.frames()
        t1 = time.perf_counter()
        obs, _ = self.observe_frames(frames)
        if timing is not None:
            timing["rendering"] += t1 - t0
            timing["perception"] += time.perf_counter() - t1
        return obs

    def render_rgb(self) -> np.ndarray | None:
        """Camera 0 in colour through MuJoCo's offscreen renderer, or None where no GL works."""
        cam = self.scenario.cameras[0]
        try:
            # A fresh context per picture, closed at once: a MuJoCo EGL context left current in
            # the process breaks Drake's VTK EGL rendering (eglMakeCurrent errors) in the same process.
            with mujoco.Renderer(self.model, cam.height, cam.width) as renderer:
                mujoco.mj_forward(self.model, self.data)
                renderer.update_scene(self.data, camera=cam.name)
                return renderer.render().copy()
        except Exception:  # no usable GL backend on this machine: rendering is optional
            return None
