"""Whole episodes inside one Simulator: station + perception + goal flow + policy + executor + controller.

No gymnasium here: the policy system decides inside the diagram. The only Python outside the
Simulator answers the executor's sim-only requests (teleport to pre-contact, home) through the
same driver the env uses, and the episode is reset and judged by the same task core, so success
and goal distances agree with `hacman-drake eval` on the same seeds in distribution (decisions
happen one control tick later than in the env, which reseeds the point sampling, so trajectories
are not bit-identical).
"""

from __future__ import annotations

import dataclasses as dc
from typing import Any

import numpy as np
from pydrake.math import RigidTransform

from hacman_drake.control.driver import SimulationError, drive_until_idle
from hacman_drake.control.primitive import Phase
from hacman_drake.envs import action_modes as modes
from hacman_drake.envs.pose_alignment import PoseAlignmentConfig
from hacman_drake.perception.goal_flow import estimate_goal_flow, goal_cloud_of
from hacman_drake.poses import turn_over_deg
from hacman_drake.scenario import Scenario
from hacman_drake.station.parking import parking_pose
from hacman_drake.task import rules
from hacman_drake.task.diagram import MakeTaskDiagram, TaskDiagram
from hacman_drake.task.drake_world import DrakeTaskWorld
from hacman_drake.task.episodes import Episode
from hacman_drake.task.world import reset_episode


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
    critic_maps: list  # one CriticMap per decision (None for policies without one)
    observations: list  # the observation (dict, with flow) each decision saw
    tilt_deg: list = dc.field(default_factory=list)  # per decision: how far the object turned over (poses.turn_over_deg)

    @property
    def max_tilt_deg(self) -> float:
        """The largest tilt of one step: ~0 for planar pushes, >= 45 for a tip over, ~90 for a flip."""
        return max(self.tilt_deg, default=0.0)

    def record(self) -> dict:
        """The episode as a record for task.summary.summarize."""
        return {"success": self.success, "goal_distance": self.goal_distance, "true_success": self.true_success,
                "true_goal_distance": self.true_goal_distance, "category": self.object_category,
                "object": self.object_name, "length": self.steps, "failure": self.failure}


class PolicyRunner:
    """Builds the closed-loop diagram once per object and runs episodes by restoring its context."""

    def __init__(self, policy, config: PoseAlignmentConfig, scenario: Scenario, meshcat: Any = None):
        self.policy, self.config, self.scenario, self.meshcat = policy, config, scenario, meshcat
        self.goal_source = config.goal_source
        self._worlds: dict[str | tuple, DrakeTaskWorld] = {}  # by object name (and scene-object names)

    def world_for(self, spec, scene: tuple = ()) -> DrakeTaskWorld:
        """The world of target `spec`, with the scene objects `scene` (clutter) beside it."""
        key = spec.name if not scene else (spec.name, *(s.name for s in scene))
        if key not in self._worlds:
            scenario = dc.replace(self.scenario, object_sdf=str(spec.sdf_path))
            if scene:
                scenario = dc.replace(scenario, scene_object_sdfs=[str(s.sdf_path) for s in scene])
            task = MakeTaskDiagram(scenario, self.config.perception, self.config.primitive, meshcat=self.meshcat,
                                   policy=self.policy, goal_source=self.goal_source)
            world = DrakeTaskWorld(task)
            self._set_goal(world, None)
            self._worlds[key] = world
        return self._worlds[key]

    def task_for(self, spec, scene: tuple = ()) -> TaskDiagram:
        return self.world_for(spec, scene).task

    def _set_goal(self, world: DrakeTaskWorld, goal) -> None:
        """Fixed inputs outlive a context restore: set the episode's goal once, before its resets."""
        if self.goal_source == "registration":
            world.task.goal_input.FixValue(world.root, np.zeros((0, 3)) if goal is None else goal)
        else:
            world.task.goal_input.FixValue(world.root, RigidTransform() if goal is None else RigidTransform(goal))

    def _reset(self, world: DrakeTaskWorld, episode: Episode, X_WO: np.ndarray, scene_poses=()) -> None:
        reset_episode(world, X_WO, episode.sampling_seed, self.scenario.gripper_home, self.config.reset_settle,
                      scene_poses, self.config.scene_settle_max)

    def _start_above_object(self, world: DrakeTaskWorld) -> None:
        """Delta mode's start, as the env's reset: the gripper above the observed object's box."""
        seen = world.observe()
        centre, half = modes.object_bbox(seen.points_n3, seen.object_points_mask, seen.valid_n)
        start = modes.delta_start(centre, half)
        world.set_gripper(start)
        world.executor.hold(world.executor_context(), start)
        world.initialize()

    def run_episode(self, episode: Episode, keep_frames: bool = False) -> EpisodeResult:
        world = self.world_for(episode.spec, episode.scene_specs)
        task, cfg, root = world.task, self.config, world.root
        reseed = getattr(self.policy, "reset", None)  # a learned policy's point subsampling
        if reseed is not None:  # by the episode, not by how many decisions came before it
            reseed(episode.sampling_seed)
        if self.goal_source == "registration":  # record the goal cloud as a real setup would (the target alone)
            self._reset(world, episode, episode.X_WG, [parking_pose(i) for i in range(len(episode.X_WS))])
            self._set_goal(world, goal_cloud_of(world.observe()))
        else:
            self._set_goal(world, episode.X_WG)
        self._reset(world, episode, episode.X_WO0, episode.X_WS)
        delta = self.config.action_mode == "delta"
        if delta:
            self._start_above_object(world)
        task.policy.set_budget(task.policy.GetMyMutableContextFromRoot(root), cfg.max_steps)
        ex, ex_ctx = task.executor, world.executor_context()
        period = ex.config.update_period
        critic_port = task.diagram.GetOutputPort("critic_map")
        distance_port = task.diagram.GetOutputPort("goal_distance")
        steps = executed = 0
        failure, maps, frames, tilts = "", [], [], []
        distance = float(distance_port.Eval(root)[0])
        while steps < cfg.max_steps:
            try:
                if delta:  # the next motion starts where the gripper is (as run_primitive in the env)
                    ex.hold(ex_ctx, world.gripper_pose())
                for _ in range(20):  # the policy decides at its next tick, the executor latches the next
                    world.advance_to(world.time + period * 1.0001)
                    if ex.phase(ex_ctx) != Phase.IDLE:
                        break
                else:
                    failure = "policy_made_no_decision"  # e.g. no object points observed
                    break
                cmap = critic_port.Eval(root)
                maps.append(cmap)
                if keep_frames:  # the observation the decision was made on
                    frames.append(cmap.observation if cmap is not None else
                                  task.diagram.GetOutputPort("observation_with_flow").Eval(root).as_dict())
                R_before = world.object_pose()[:3, :3].copy()
                outcome = drive_until_idle(world)
                tilts.append(turn_over_deg(R_before, world.object_pose()[:3, :3]))
            except SimulationError:
                failure = "simulation_error"
                break
            steps += 1
            executed += int(outcome.executed)
            distance = float(distance_port.Eval(root)[0])
            if not rules.object_in_bin(world.object_pose()[:3, 3], self.scenario.bin_bounds, cfg.out_of_bin_margin):
                failure = "object_left_bin"
                break
            if rules.is_success(distance, cfg.success_threshold):
                break
        success = bool(not failure and rules.is_success(distance, cfg.success_threshold))
        truth = estimate_goal_flow(world.observe(), X_WO=world.object_pose(), X_WG=episode.X_WG)
        true_success = bool(not failure and rules.is_success(truth.distance, cfg.success_threshold))
        return EpisodeResult(episode.spec.name, episode.spec.category, steps, success, distance, failure, executed,
                             true_success, truth.distance, maps, frames, tilts)

