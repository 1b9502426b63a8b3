"""Whole episodes inside one Simulator: station + perception + goal flow + policy + executor + controller.

No gymnasium here: the policy system decides inside the diagram. The only Python outside the
Simulator answers the executor's sim-only requests (teleport to pre-contact, home), the same
driver the env uses, so success and goal distances agree with `hacman-drake eval` on the same seeds
in distribution (decisions happen one control tick later than in the env, which reseeds the point
sampling, so trajectories are not bit-identical).
"""

from __future__ import annotations

import dataclasses as dc
from typing import Any

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.analysis import Simulator

from hacman_drake.control.primitive import Phase
from hacman_drake.envs.episodes import Episode
from hacman_drake.envs.pose_alignment import PoseAlignmentConfig
from hacman_drake.perception.goal_flow import ground_truth_flow, mean_flow_distance
from hacman_drake.scenario import Scenario
from hacman_drake.station.sim_driver import SimulationError, drive_until_idle, set_gripper
from hacman_drake.station.task import MakeTaskDiagram, TaskDiagram


@dc.dataclass
class EpisodeResult:
    object_name: str
    object_category: str
    steps: int
    success: bool
    goal_distance: float
    failure: str
    executed: int
    true_success: bool  # ground truth; equals success unless goal flow comes from registration
    true_goal_distance: float
    critic_maps: list  # one per decision (None for policies without one)
    observations: list  # the observation (with flow) each decision saw


class PolicyRunner:
    """Builds the closed-loop diagram once per object and runs episodes by restoring its context."""

    def __init__(self, policy, config: PoseAlignmentConfig, scenario: Scenario, meshcat: Any = None):
        self.policy, self.config, self.scenario, self.meshcat = policy, config, scenario, meshcat
        self.goal_source = config.goal_source
        self._slots: dict[str, tuple[TaskDiagram, Simulator, Any]] = {}

    def _slot(self, spec):
        if spec.name not in self._slots:
            scenario = dc.replace(self.scenario, object_sdf=str(spec.sdf_path))
            task = MakeTaskDiagram(scenario, self.config.perception, self.config.primitive, meshcat=self.meshcat,
                                   policy=self.policy, goal_source=self.goal_source)
            simulator = Simulator(task.diagram)
            root = simulator.get_mutable_context()
            if self.goal_source == "registration":
                task.diagram.GetInputPort("goal_cloud").FixValue(root, np.zeros((0, 3)))
            else:
                task.diagram.GetInputPort("goal_pose").FixValue(root, RigidTransform())
            self._slots[spec.name] = (task, simulator, root.Clone())
        return self._slots[spec.name]

    def task_for(self, spec) -> TaskDiagram:
        return self._slot(spec)[0]

    def _place(self, task: TaskDiagram, simulator: Simulator, initial, episode: Episode, X_WO: np.ndarray) -> None:
        """Restore the saved context, object at X_WO at rest, gripper home, policy idle; settle."""
        root = simulator.get_mutable_context()
        root.SetTimeStateAndParametersFrom(initial)
        task.observer.set_sampling_seed(task.observer.GetMyMutableContextFromRoot(root), episode.sampling_seed)
        st = task.station
        plant_ctx = st.plant.GetMyMutableContextFromRoot(root)
        st.plant.SetFreeBodyPose(plant_ctx, st.object_body, RigidTransform(X_WO))
        st.plant.SetFreeBodySpatialVelocity(plant_ctx, st.object_body, SpatialVelocity(np.zeros(3), np.zeros(3)))
        set_gripper(task, root, np.asarray(self.scenario.gripper_home))
        task.policy.reset(task.policy.GetMyMutableContextFromRoot(root), budget=0)
        simulator.Initialize()
        simulator.AdvanceTo(self.config.reset_settle)

    def _true_distance(self, task: TaskDiagram, root, X_WG: np.ndarray) -> float:
        obs = task.diagram.GetOutputPort("observation").Eval(root)
        st = task.station
        X_WO = st.plant.EvalBodyPoseInWorld(st.plant.GetMyContextFromRoot(root), st.object_body).GetAsMatrix4()
        return mean_flow_distance(ground_truth_flow(obs["points"], X_WO, X_WG, obs["object_mask"]), obs["object_mask"])

    def run_episode(self, episode: Episode, keep_frames: bool = False) -> EpisodeResult:
        task, simulator, initial = self._slot(episode.spec)
        cfg = self.config
        root = simulator.get_mutable_context()
        if self.goal_source == "registration":  # record the goal cloud as a real setup would
            self._place(task, simulator, initial, episode, episode.X_WG)
            obs = task.diagram.GetOutputPort("observation").Eval(root)
            goal_cloud = obs["points"][(obs["object_mask"] > 0.5) & (obs["valid"] > 0.5)].copy()
            task.diagram.GetInputPort("goal_cloud").FixValue(root, goal_cloud)
        else:
            task.diagram.GetInputPort("goal_pose").FixValue(root, RigidTransform(episode.X_WG))
        self._place(task, simulator, initial, episode, episode.X_WO0)
        st = task.station
        policy_ctx = task.policy.GetMyMutableContextFromRoot(root)
        task.policy.set_budget(policy_ctx, cfg.max_steps)
        ex, ex_ctx = task.executor, task.executor.GetMyContextFromRoot(root)
        period = ex.config.update_period
        steps = executed = 0
        failure, maps, frames = "", [], []
        distance = float(task.diagram.GetOutputPort("goal_distance").Eval(root)[0])
        while steps < cfg.max_steps:
            for _ in range(20):  # the policy decides at its next tick, the executor latches the next
                simulator.AdvanceTo(root.get_time() + period * 1.0001)
                if ex.phase(ex_ctx) != Phase.IDLE:
                    break
            else:
                failure = "policy_made_no_decision"  # e.g. no object points observed
                break
            cmap = task.diagram.GetOutputPort("critic_map").Eval(root)
            maps.append(cmap)
            if keep_frames:  # the observation the decision was made on
                frames.append(cmap["observation"] if cmap is not None else
                              dict(task.diagram.GetOutputPort("observation_with_flow").Eval(root)))
            try:
                outcome = drive_until_idle(task, simulator)
            except SimulationError:
                failure = "simulation_error"
                break
            steps += 1
            executed += int(outcome.executed)
            distance = float(task.diagram.GetOutputPort("goal_distance").Eval(root)[0])
            p = st.plant.EvalBodyPoseInWorld(st.plant.GetMyContextFromRoot(root), st.object_body).translation()
            if not (self.scenario.bin_bounds.contains(p, margin=cfg.out_of_bin_margin) and p[2] > -0.01):
                failure = "object_left_bin"
                break
            if np.isfinite(distance) and distance < cfg.success_threshold:
                break
        success = bool(not failure and np.isfinite(distance) and distance < cfg.success_threshold)
        true_distance = self._true_distance(task, root, episode.X_WG)
        true_success = bool(not failure and np.isfinite(true_distance) and true_distance < cfg.success_threshold)
        return EpisodeResult(episode.spec.name, episode.spec.category, steps, success, distance, failure, executed,
                             true_success, true_distance, maps, frames)
