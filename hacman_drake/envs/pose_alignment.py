"""`hacman_drake/PoseAlignment-v0`: move an object to a goal pose, one contact-then-push per step.

A thin gymnasium driver of the task core: episodes come from task/episodes.py, the world is
reset by task/world.py's `reset_episode` and stepped by the engine-neutral primitive driver,
goal flow comes from perception/goal_flow.py, and success, reward and failures from
task/rules.py. Worlds are built once per object per process; a reset restores a saved state.
"""

from __future__ import annotations

import contextlib
import dataclasses as dc
import shutil
import tempfile
from typing import Any

import gymnasium as gym
import numpy as np

from hacman_drake.config_checks import check_env_config
from hacman_drake.control.driver import PrimitiveOutcome, SimulationError
from hacman_drake.control.primitive import PrimitiveCommand, PrimitiveConfig
from hacman_drake.envs import action_modes as modes
from hacman_drake.envs.backend import WorldBackend
from hacman_drake.control.primitives import configure, make_library, primitive_valid
from hacman_drake.envs.spaces import OBS_KEYS, ActionLayout, action_space, check_can_step, observation_space
from hacman_drake.perception.goal_flow import estimate_goal_flow, goal_cloud_of, mean_flow_distance
from hacman_drake.perception.observation import Observation
from hacman_drake.perception.point_cloud import PerceptionConfig
from hacman_drake.perception.registration import RegistrationConfig
from hacman_drake.poses import turn_over_deg
from hacman_drake.scenario import Scenario, load_scenario
from hacman_drake.task import rules
from hacman_drake.task.clutter import parking_pose, with_clutter
from hacman_drake.task.episodes import sample_episode, scale_levels

TASKS = ("planar", "6d-fixed-init", "6d")
ENGINES = ("drake", "mujoco")


@dc.dataclass
class PoseAlignmentConfig:
    """Task variant and its knobs; defaults follow the paper (10 steps, 3 cm success)."""

    task: str = "planar"  # planar | 6d-fixed-init | 6d
    object_set: str = "single-cube"
    max_steps: int = 10
    success_threshold: float = 0.03
    # Goals (and random initial poses) keep the object's centre this far inside the bin walls.
    placement_margin: float = 0.07
    # Planar goals: a random translation of at most this much per axis from the bin centre.
    planar_goal_range: float = 0.12
    # Size randomisation (all-objects variants: [0.8, 1.2]), quantised to `size_scale_bins` levels
    # so each worker builds at most that many diagrams per object.
    size_scale_range: tuple[float, float] = (1.0, 1.0)
    size_scale_bins: int = 5
    # How long the object settles after it is placed at a stable pose, simulated seconds.
    reset_settle: float = 0.25
    # The object counts as out of the bin when its origin leaves the bin interior by this much.
    out_of_bin_margin: float = 0.02
    # Cluttered bins (Appendix C): this many other objects, obstacles without a goal, at random
    # stable poses in the bin, clear of the target's start and of each other by `scene_clearance`.
    # They come from `scene_object_set` (None: the variant's object set), chosen once per target
    # object (one world each) with `scene_seed`; their poses are drawn every episode.
    scene_objects: int = 0
    scene_object_set: str | None = None
    scene_clearance: float = 0.01
    scene_seed: int = 0
    # With clutter, the reset settles past `reset_settle` until everything on the table is still,
    # up to this many simulated seconds in all.
    scene_settle_max: float = 1.0
    scenario_file: str | None = None
    # The Drake plant's discrete step in s (None: the scenario's, 10 ms). The MuJoCo twin keeps its
    # own 2 ms step; `--env-opt drake_time_step=0.002` is the finer Drake reference for tipping.
    drake_time_step: float | None = None
    # The Drake object's hydroelastic modulus in Pa (None: its SDF's, 1e7); with drake_time_step
    # 0.002, `drake_object_modulus=1e9` is the hard-cube reference for tipping.
    drake_object_modulus: float | None = None
    engine: str = "drake"  # drake | mujoco (the cross-check twin)
    # Where goal flow comes from: ground-truth correspondences, or registration of the observed
    # object cloud to a goal cloud recorded at reset (as on the real robot).
    goal_source: str = "ground_truth"  # ground_truth | registration
    registration: RegistrationConfig = dc.field(default_factory=RegistrationConfig)
    perception: PerceptionConfig = dc.field(default_factory=PerceptionConfig)
    primitive: PrimitiveConfig = dc.field(default_factory=PrimitiveConfig)
    # The baselines (App. B; envs/action_modes.py): "point" (HACMan), "regress" (a location in the
    # object's bounding box + motion) or "delta" (a gripper motion from where it is, no pre-contact)
    action_mode: str = "point"
    # lambda_dist of the gripper-to-object distance term in the reward ("delta" mode only)
    ee_distance_weight: float = 0.0
    # Add obs["state"]: object pose, goal pose (+ gripper pose in "delta" mode), 7 numbers each
    state_obs: bool = False
    # Action-space options (paper App. C) and the primitive library; they combine, and they set
    # the executor's (`primitive`) fields of the same names. contact: "point" | "6d" (gripper
    # orientation at contact as ZYX Euler); motion: "3d" | "6d" (a delta rotation per action
    # repeat); contact_offset: a per-point offset in [-1, 1]^3 times the object's half-extent.
    contact: str = "point"
    motion: str = "3d"
    contact_offset: bool = False
    primitives: tuple[str, ...] = ("push",)

    @property
    def layout(self) -> ActionLayout:
        """What the action's `motion` vector holds (envs/spaces.py)."""
        return ActionLayout(tuple(self.primitives), self.contact, self.motion, self.contact_offset)

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ValueError(f"unknown task {self.task!r}; choose one of {TASKS}")
        if self.goal_source not in ("ground_truth", "registration"):
            raise ValueError(f"unknown goal_source {self.goal_source!r}; choose ground_truth or registration")
        if self.engine not in ENGINES:
            raise ValueError(f"unknown engine {self.engine!r}; choose one of {ENGINES}")
        modes.check_action_mode(self.action_mode)
        if self.ee_distance_weight and self.action_mode != "delta":
            raise ValueError("ee_distance_weight is the delta action mode's reward term; set action_mode=delta")
        if self.action_mode == "delta" and self.primitive.precontact_mode != "teleport":
            raise ValueError("action_mode=delta places the gripper above the object at reset (a simulator "
                             "teleport); it needs primitive.precontact_mode=teleport")
        check_env_config(self)  # finite, non-negative, ordered values; raises ConfigError naming the key
        self.primitives = self.layout.primitives  # checks the options (a list from YAML becomes a tuple)
        modes.check_layout(self.action_mode, self.layout)
        self.primitive = configure(self.primitive, self.layout)


class PoseAlignmentEnv(gym.Env):
    """Observation: points, normals, flow (N,3); object_mask, valid (N,). Action: point index + motion."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(
        self,
        config: PoseAlignmentConfig | None = None,
        render_mode: str | None = None,
        meshcat: Any = None,
        **overrides: Any,
    ):
        self.config = dc.replace(config or PoseAlignmentConfig(), **overrides)
        self.render_mode = render_mode
        self.scenario: Scenario = load_scenario(self.config.scenario_file)
        if self.config.drake_time_step is not None:
            self.scenario.plant_config.time_step = float(self.config.drake_time_step)
        if self.config.drake_object_modulus is not None:
            self.scenario.object_hydroelastic_modulus = float(self.config.drake_object_modulus)
        self._objects = _load_objects(self.config.object_set)
        self._scene_pool = (self._objects if self.config.scene_object_set in (None, self.config.object_set)
                            else _load_objects(self.config.scene_object_set))
        self._scene_specs: tuple = ()
        n = self.config.perception.num_object_points + self.config.perception.num_background_points
        self.observation_space = observation_space(n)
        if self.config.state_obs:
            self.observation_space["state"] = modes.state_space(self.config.action_mode)
        # Object points fill the first num_object_points slots (perception's layout).
        self.layout = self.config.layout
        self.action_space = modes.mode_action_space(self.config.action_mode,
                                                    action_space(n, self.config.perception.num_object_points, self.layout),
                                                    self.layout)
        self._library = make_library(self.config.primitive)
        if self.layout.num_primitives > 1:  # each primitive's precondition per point (the policy's mask)
            self.observation_space["primitive_valid"] = gym.spaces.Box(0.0, 1.0, (n, self.layout.num_primitives), np.float32)
        self.backend: WorldBackend = _make_backend(self.config, self.scenario, meshcat)
        self._spec = None
        self._scale = 1.0
        self._obs: dict[str, np.ndarray] | None = None
        self._X_WG = np.eye(4)
        self._goal_turn_deg = 0.0
        self._steps = 0
        self._command_id = 0
        self._pending_seed: int | None = None  # seed for the first reset when none is given
        self._episode_over = self._closed = False
        self._goal_cloud: np.ndarray | None = None
        self._true_flow = np.zeros((n, 3), np.float32)
        self._flow = None  # the FlowEstimate of the current observation
        self._scales = scale_levels(tuple(self.config.size_scale_range), self.config.size_scale_bins)
        self._scale_dir = tempfile.mkdtemp(prefix="hacman_scaled_") if len(self._scales) > 1 else None

    @property
    def timing(self) -> dict:
        """Wall-clock split of where env time goes (read by scripts/bench_env.py)."""
        return self.backend.timing

    def reset_timing(self) -> None:
        """Zero the wall-clock split (benchmarks call it after the first, diagram-building reset)."""
        for k, v in self.backend.timing.items():
            self.backend.timing[k] = 0.0 if isinstance(v, float) else 0

    # -- gymnasium API ----------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        check_can_step(True, False, self._closed)
        self._episode_over = False
        if seed is None and self._pending_seed is not None:
            seed = self._pending_seed
        self._pending_seed = None  # an explicit first seed replaces it: a later reset() must not reuse it
        super().reset(seed=seed)
        cfg = self.config
        episode = sample_episode(
            self._objects, cfg.task, self.scenario.bin_bounds, cfg.placement_margin, cfg.planar_goal_range, self.np_random,
            scales=self._scales, scale_cache_dir=self._scale_dir,
        )
        # Clutter draws from a stream of its own: the episodes are those without it, draw for draw.
        episode = with_clutter(episode, self._scene_pool, cfg.scene_objects, self.scenario.bin_bounds,
                               cfg.scene_seed, cfg.scene_clearance)
        self._spec, sampling_seed, X_WO0, self._X_WG = episode.spec, episode.sampling_seed, episode.X_WO0, episode.X_WG
        self._scale = episode.scale
        self._goal_turn_deg = turn_over_deg(X_WO0[:3, :3], self._X_WG[:3, :3])  # 0 for planar goals
        self._scene_specs = episode.scene_specs
        self.backend.load_object(self._spec, self._scene_specs)
        self._goal_cloud = None
        if self.config.goal_source == "registration":
            self._goal_cloud = self._record_goal_cloud(sampling_seed)
        self.backend.reset(X_WO0, sampling_seed, episode.X_WS, cfg.scene_settle_max)
        if cfg.action_mode == "delta":  # the gripper starts above the object (App. B)
            seen = self.backend.observe()
            centre, half = modes.object_bbox(seen.points_n3, seen.object_points_mask, seen.valid_n)
            self.backend.place_gripper(modes.delta_start(centre, half))
        self._steps = 0
        obs = self._observe()
        return obs, self._info(obs, executed=True, reason="reset")

    def step(self, action: dict):
        check_can_step(self._obs is not None, self._episode_over, self._closed)
        self._command_id += 1
        cmd = self._command(action)
        failure = ""
        try:
            outcome = self.backend.execute(cmd)
        except SimulationError as err:  # recorded as a failed step, never a crashed run
            outcome = PrimitiveOutcome(False, f"simulation error: {err}", 0.0)
            failure = "simulation_error"
        self._steps += 1
        obs = self._observe() if not failure else self._public(self._obs)
        info = self._info(obs, outcome.executed, outcome.reason)
        if not failure:
            failure = rules.step_failure(self.object_pose()[:3, 3], self.scenario.bin_bounds,
                                         self.config.out_of_bin_margin, info["object_points"],
                                         registration_failed=self._flow.failed)
        info["failure"] = failure  # the target only: a scene object leaving the bin ends nothing
        terminated = bool(info["success"] or failure)
        truncated = bool(not terminated and self._steps >= self.config.max_steps)
        self._episode_over = terminated or truncated
        reward = rules.reward(info["goal_distance"])
        if self.config.action_mode == "delta" and self.config.ee_distance_weight:
            info["ee_distance_term"] = modes.ee_distance_term(self.backend.gripper_pose()[:3], obs["points"],
                                                              obs["object_mask"], obs["valid"],
                                                              self.config.ee_distance_weight)
            reward += info["ee_distance_term"]
        return obs, reward, terminated, truncated, info

    def _command(self, action: dict) -> PrimitiveCommand:
        """The executor command of an action in this env's action mode (InvalidActionError if bad)."""
        return modes.command_for(self.config.action_mode, action, self._obs, self._command_id, self.layout)

    def _public(self, obs: dict) -> dict[str, np.ndarray]:
        """What the env hands out: the contract's arrays (+ "state" with state_obs, + "primitive_valid"
        with more than one primitive)."""
        out = {k: obs[k] for k in OBS_KEYS}
        if self.config.state_obs:
            out["state"] = obs["state"]
        if self.layout.num_primitives > 1:
            out["primitive_valid"] = obs["primitive_valid"]
        return out

    def close(self) -> None:
        self._closed = True
        if self._scale_dir is not None:  # the scaled SDF copies written for size randomisation
            shutil.rmtree(self._scale_dir, ignore_errors=True)
            self._scale_dir = None
        super().close()

    def render(self):
        if self.render_mode != "rgb_array" or self._spec is None:
            return None
        return self.backend.render_rgb()

    # -- task pieces ------------------------------------------------------------------------------
    @property
    def goal_pose(self) -> np.ndarray:
        return self._X_WG.copy()

    def object_pose(self) -> np.ndarray:
        return self.backend.object_pose()

    @property
    def task_diagram(self):
        """The Drake task diagram (Drake engine only)."""
        return getattr(self.backend, "task_diagram", None)

    @property
    def simulator(self):
        return getattr(self.backend, "simulator", None)

    def _record_goal_cloud(self, sampling_seed: int) -> np.ndarray:
        """The goal cloud a real setup would record: the object observed at rest in its goal pose
        (alone: scene objects stay parked, as clutter would be added after the goal is recorded)."""
        self.backend.reset(self._X_WG, sampling_seed, [parking_pose(i) for i in range(len(self._scene_specs))])
        return goal_cloud_of(self.backend.observe())

    def scene_object_poses(self) -> list[np.ndarray]:
        """Ground-truth poses of the scene objects (clutter); empty without."""
        return self.backend.scene_object_poses()

    @contextlib.contextmanager
    def what_if(self):
        """A search that runs candidate pushes in this env from its true state and renders the states
        they lead to (scripts/lookahead_reference.py): yields the current observation in the env's
        own layout (what commands are built from); on exit that observation and its goal flows are
        current again, so nothing rendered inside leaks into the next real step. The object's pose
        is the caller's to restore (`backend.reset`)."""
        saved = (self._obs, self._flow, self._true_flow)
        try:
            yield saved[0]
        finally:
            self._obs, self._flow, self._true_flow = saved

    def observe(self) -> dict[str, np.ndarray]:
        """Render the backend's current state into an observation, as `step` returns it (inside
        `what_if`, to score where a candidate push led)."""
        return self._observe()

    def _observe(self) -> dict[str, np.ndarray]:
        observation: Observation = self.backend.observe()
        X_WO = self.object_pose()
        truth = estimate_goal_flow(observation, X_WO=X_WO, X_WG=self._X_WG)
        self._true_flow = truth.flow_n3
        self._flow = truth if self._goal_cloud is None else estimate_goal_flow(
            observation, goal_cloud_m3=self._goal_cloud, registration_config=self.config.registration)
        obs = observation.with_flow(self._flow.flow_n3).as_dict()
        if self.config.state_obs:
            X_WE = modes.pose6_to_matrix(self.backend.gripper_pose()) if self.config.action_mode == "delta" else None
            obs["state"] = modes.state_vector(X_WO, self._X_WG, X_WE)
        if self.layout.num_primitives > 1:
            obs["primitive_valid"] = primitive_valid(self._library, obs)
        self._obs = obs
        return self._public(obs)

    def _info(self, obs: dict, executed: bool, reason: str) -> dict[str, Any]:
        d = self._flow.distance if self._flow is not None else mean_flow_distance(obs["flow"], obs["object_mask"])
        d_true = mean_flow_distance(self._true_flow, obs["object_mask"])
        threshold = self.config.success_threshold
        extra = {}
        if self._goal_cloud is not None:
            reg = self._flow.registration
            extra = {
                "registration_fitness": float("nan") if reg is None else reg.fitness,
                "registration_seconds": float("nan") if reg is None else reg.seconds,
                "registration_failed": bool(self._flow.failed),
            }
        return {
            # With registration, `success`/`goal_distance` are the paper's "flow success" (what the
            # robot believes) and `true_*` its "actual success"; with ground truth they coincide.
            "success": rules.is_success(d, threshold),
            "goal_distance": d,
            "true_success": rules.is_success(d_true, threshold),
            "true_goal_distance": d_true,
            **extra,
            "action_executed": bool(executed),
            "execution_note": reason,
            "object_name": self._spec.name,
            "object_category": self._spec.category,
            "object_scale": self._scale,
            "goal_turn_deg": self._goal_turn_deg,  # how far the goal is turned over from the start
            "object_points": int((obs["object_mask"] > 0.5).sum()),
            "steps": self._steps,
            "failure": "",
            **self._clutter_info(),
        }

    def _clutter_info(self) -> dict[str, Any]:
        """With clutter: how many scene objects are still in the bin (none of it judges the episode)."""
        if not self._scene_specs:
            return {}
        margin, bounds = self.config.out_of_bin_margin, self.scenario.bin_bounds
        inside = sum(rules.object_in_bin(X[:3, 3], bounds, margin) for X in self.scene_object_poses())
        return {"scene_objects": len(self._scene_specs), "scene_objects_in_bin": int(inside)}


def _make_backend(config: PoseAlignmentConfig, scenario: Scenario, meshcat: Any) -> WorldBackend:
    if config.engine == "mujoco":
        from hacman_drake.twin.backend import MujocoBackend
        # the twin runs the same executor and driver, so the baselines' action modes run there too

        return MujocoBackend(scenario, config.perception, config.primitive, config.reset_settle)
    from hacman_drake.envs.drake_backend import DrakeBackend

    return DrakeBackend(scenario, config.perception, config.primitive, config.reset_settle, meshcat=meshcat)


def _load_objects(object_set: str):
    from hacman_drake.objects.dataset import load_object_set

    objects = load_object_set(object_set)
    if not objects:
        raise ValueError(f"object set {object_set!r} is empty")
    return objects


# Every variant states its episode length (the paper's 10 steps; App. C also evaluates 30): runs
# and evals record the length they used (learning/train.py meta, eval results), and
# `--max-steps` / `--env-opt max_steps=30` trains or evaluates longer episodes.
VARIANT_CONFIGS = {
    "single-planar": dict(task="planar", object_set="single-cube", max_steps=10),
    "single-6d-fixed-init": dict(task="6d-fixed-init", object_set="single-cube", max_steps=10),
    "single-6d": dict(task="6d", object_set="single-cube", max_steps=10),
    # Training variants train on the train split; `eval --split` picks the evaluation split.
    "cylindrical-planar": dict(task="planar", object_set="cylindrical-train", max_steps=10),
    "cylindrical-6d-fixed-init": dict(task="6d-fixed-init", object_set="cylindrical-train", max_steps=10),
    "cylindrical-6d": dict(task="6d", object_set="cylindrical-train", max_steps=10),
    "all-6d": dict(task="6d", object_set="train", size_scale_range=(0.8, 1.2), max_steps=10),
}


def make_variant(variant: str, seed: int | None = None, **overrides: Any) -> PoseAlignmentEnv:
    """Factory behind `hacman_drake.envs.make_env`; `seed` seeds the first reset's generator."""
    if variant not in VARIANT_CONFIGS:
        raise KeyError(f"unknown variant {variant!r}; known: {sorted(VARIANT_CONFIGS)}")
    render_mode = overrides.pop("render_mode", None)
    meshcat = overrides.pop("meshcat", None)
    config = PoseAlignmentConfig(**{**VARIANT_CONFIGS[variant], **overrides})
    env = PoseAlignmentEnv(config, render_mode=render_mode, meshcat=meshcat)
    env._pending_seed = seed
    return env
