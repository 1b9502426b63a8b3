"""Typed configuration for the HACMan learner, loadable from / savable to plain YAML.

Ablations and baselines are expressed here (location policy, gamma, actor map, goal encoding,
contact mode) so that they run through the same classes rather than copies of them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from hacman_drake.config_checks import command_line_value
from hacman_drake.envs.spaces import ActionLayout

PRECISIONS = ("fp32", "bf16", "auto")  # network.precision; "auto" resolves per device (learning/hardware.py)

FORMAT_VERSION = 1


@dataclass
class BackboneConfig:
    """Segmentation PointNet++ sizes (output channels per layer; input widths are derived)."""

    sa1_ratio: float = 0.2
    sa1_radius: float = 0.2
    sa1_mlp: list[int] = field(default_factory=lambda: [64, 64, 128])
    sa2_ratio: float = 0.25
    sa2_radius: float = 0.4
    sa2_mlp: list[int] = field(default_factory=lambda: [128, 128, 256])
    global_mlp: list[int] = field(default_factory=lambda: [256, 512, 1024])
    fp3_mlp: list[int] = field(default_factory=lambda: [256, 256])
    fp2_mlp: list[int] = field(default_factory=lambda: [256, 128])
    fp1_mlp: list[int] = field(default_factory=lambda: [128, 128, 128])
    max_neighbors: int = 64
    interp_k: int = 3


@dataclass
class NetworkConfig:
    backbone: BackboneConfig = field(default_factory=BackboneConfig)
    critic_mlp: list[int] = field(default_factory=lambda: [128, 128, 128])
    actor_mlp: list[int] = field(default_factory=lambda: [128, 128, 128])
    # False = "No Actor Map" ablation: one motion vector from the global feature, critic map kept
    actor_map: bool = True
    # "fp32", "bf16": networks run under torch.autocast(bfloat16) (AMX/tensor cores), or "auto": bf16
    # where the device multiplies bf16 natively, else fp32 (learning/hardware.py; emulated bf16 was
    # ~100x slower on an AVX2 CPU). Weights, optimiser state, targets and losses stay fp32. fp32 is
    # the default so configs saved before this key existed (the shipped checkpoints) evaluate exactly
    # as they were trained.
    precision: str = "fp32"
    # "segmentation" (HACMan: per-point features from the PointNet++ segmentation backbone), or
    # "global_query" (the appendix's extra baseline: actor and critic see the classification-style
    # global feature and the query contact location, f_i = [g, x_i]; same hybrid action space)
    point_features: str = "segmentation"


@dataclass
class ObsConfig:
    """What the learner feeds the networks; the env's N points are subsampled to these counts."""

    num_object_points: int = 400  # 0 = keep all of the env's points
    num_background_points: int = 400
    # "flow" (the paper's); ablations (App. C): "goal_pc" (the goal cloud beside the observed one,
    # told apart by a label) and "goal_transform" (the goal transform, 7 numbers, at each object point)
    goal_encoding: str = "flow"
    # "points" (HACMan and the point-cloud baselines) or "state" (the state baselines, App. B: object
    # and goal pose, + gripper pose with contact_mode "none", 7 numbers each, into an MLP)
    input: str = "points"
    # Acting only (eval and run, `--set obs.dense_map=true`): the networks see the learner's
    # subsample as above, and the Actor and Critic Maps are then evaluated at every object point of
    # the env's observation (400 by default) through the last FP layer, so a policy trained on a few
    # points chooses among, and shows, all of them. Training refuses it: the buffer and the updates
    # see the subsample.
    dense_map: bool = False
    # Acting only (`--set obs.map_subsamples=32`): the Critic and Actor Maps are averaged over this
    # many learner subsamples of the observation, the first the one drawn without the option. The
    # critic was trained on random subsamples, so one map's argmax picks the point its subsample
    # overrates; the average ranks by E[Q] over subsamples (learning/README.md, "Averaged maps").
    # 1 = the paper's one map. map_points says where: "subsample" (the default since 2026-12-23:
    # the first subsample's own object points, as collection's algo.explore_map_subsamples) helps
    # every cube policy measured; "env" (every env object point, scored as dense_map does, the
    # default before) helps the cube 6D ones and hurts the planar cpu-small one, whose maps outside
    # its subsample mislead it.
    map_subsamples: int = 1
    map_points: str = "subsample"  # where map_subsamples > 1 averages: "subsample" or "env"

    @property
    def scores_env_points(self) -> bool:
        """Whether the maps are evaluated at every env object point (dense_map, or map_subsamples > 1
        averaging at the env's points)."""
        return self.dense_map or (self.map_subsamples > 1 and self.map_points == "env")

    @property
    def decision_rule(self) -> dict[str, Any]:
        """How a greedy decision is made, as results record it (what `--set` meant then): where the
        maps are scored and how many subsamples' maps are averaged."""
        return {"dense_map": self.dense_map, "map_subsamples": self.map_subsamples,
                "map_points": self.map_points if self.map_subsamples > 1 else None}

    @property
    def acting_only(self) -> bool:
        """Whether an acting-only option is on (dense_map, map_subsamples > 1): it needs per-point
        maps, and training refuses it."""
        return self.dense_map or self.map_subsamples > 1


@dataclass
class AlgoConfig:
    """Hybrid TD3 (Section 5.2, Appendix B table)."""

    gamma: float = 0.99  # 0.0 = "Greedy" ablation
    tau: float = 0.005
    lr: float = 1e-4
    batch_size: int = 64
    critic_updates_per_step: float = 2.0  # per env transition
    policy_delay: int = 4  # actor and target update every 4th critic update (0.5 per env step)
    # Critic updates before the actor's first step, from the start of a run or of an `--init-from`
    # fine-tune. Not in the paper (0). A critic re-fitting to a new task's returns hands the actor
    # gradients that undo a good loaded policy: the all-6d fine-tune of the cube policy fell from
    # 0.25-0.40 to 0.05 greedy success within its first 1,000 env steps when the actor stepped, and
    # kept 0.25-0.40 with the actor held (models/checkpoints/all-6d/RESULTS.md).
    actor_warmup_updates: int = 0
    initial_steps: int = 10_000  # uniform random points and motions
    beta: float = 0.1  # location softmax temperature
    epsilon: float = 0.1  # epsilon-greedy over object points during exploration
    exploration_noise: float = 0.1  # Gaussian std on motion parameters while collecting
    # Collecting only; not in the paper (1). The location softmax and the motion come from the mean
    # of the maps of this many learner subsamples of the observation, scored at the stored
    # subsample's own points (the stored action stays one of them): obs.map_subsamples for the
    # behaviour policy (learning/README.md, "Averaged maps").
    explore_map_subsamples: int = 1
    # Replay only; not in the paper (False). The buffer stores the env's whole observation (every
    # point, ~1 GB for 200k transitions at 800 points) and each update draws a fresh learner
    # subsample of each replayed s (keeping the chosen point) and s', as DrQ shifts its images:
    # the critic then fits Q averaged over subsamples, the quantity obs.map_subsamples acts on,
    # instead of chasing one draw's noise (learning/README.md, "Averaged maps"). The FPS plan is
    # computed per update on the subsample.
    replay_resample: bool = False
    # With replay_resample: the TD target is the mean of this many targets, each on a fresh
    # subsample of s' (DrQ's K); 1 = one subsample.
    target_subsamples: int = 1
    target_noise: float = 0.2  # TD3 target policy smoothing
    target_noise_clip: float = 0.5
    # Bounds of the return in env reward units (the paper's [-20, 0]: 100 steps of gamma's horizon at
    # 0.2 m of goal distance); the learner clamps its targets at `target_clamp`, scaled with the reward.
    q_clamp: tuple[float, float] = (-20.0, 0.0)
    # The learner trains on reward_scale * env reward; an env reward of -(mean goal distance in m) is of
    # order 0.1, and beta=0.1 is sharper on larger Q gaps.
    reward_scale: float = 1.0
    # "softmax" (HACMan) or "random" ("Random Location" ablation: uniform over object points)
    location_policy: str = "softmax"
    # "point" (HACMan: a contact point chosen from the cloud), "regress" (Regress Contact Location:
    # the actor outputs a location in the object's bounding box + motion, App. B) or "none" (No
    # Contact Location: a delta gripper motion per step; the env runs its action_mode "delta").
    # "regress"/"none" train a continuous TD3 on a global feature (learning/continuous_td3.py).
    contact_mode: str = "point"
    # Weight of the paper's gripper-to-object distance penalty (App. B, lambda_dist); the env applies
    # it (PoseAlignmentConfig.ee_distance_weight) and only with contact_mode "none".
    ee_distance_weight: float = 0.0
    # Target networks update every this many critic updates; 0 = with the actor (policy_delay), as
    # HACMan. The baselines with the actor at 0.25 per env step keep the paper's 0.5 target rate.
    target_update_every: int = 0
    grad_clip: float = 0.0  # 0 = off (paper has none); grad norms are logged either way
    # Weight of an L2 penalty on the actor's pre-tanh outputs over candidate points (hybrid_td3.
    # with_preact_penalty). Not in the paper (0). It keeps the actor map off tanh's flat tails, where
    # it has no gradient: without it the all-6d run from scratch saturated every motion within ~250
    # actor steps and its actor stopped learning (models/checkpoints/all-6d/RESULTS.md).
    actor_preact_l2: float = 0.0

    @property
    def target_clamp(self) -> tuple[float, float]:
        """The TD targets' bounds in the learner's reward units (q_clamp is in env reward units).

        A clamp kept at [-20, 0] while the rewards are 10x larger bounds the return at 10 steps of
        0.2 m: a run that has not yet succeeded saturates every target there and its critic map
        goes flat (seen on single-6d with cpu-small, learning/README.md)."""
        return (self.reward_scale * self.q_clamp[0], self.reward_scale * self.q_clamp[1])


@dataclass
class TrainConfig:
    total_steps: int = 200_000
    num_workers: int = 20
    buffer_size: int = 200_000
    eval_every: int = 5_000
    eval_episodes: int = 20
    checkpoint_every: int = 5_000
    log_every: int = 500
    save_buffer: bool = True  # include the replay buffer in checkpoints for exact resume
    # After a resume or an `--init-from` without a replay buffer, updates wait until the loaded
    # policy has refilled the buffer with this many transitions (at most buffer_size). Updating 2x
    # per step on the first few hundred transitions over-fits the critic, and the policy it steers
    # drops: single-6d resumed at 52k steps without its buffer fell from 0.74 to about 0.5 training
    # success within 6k steps (models/checkpoints/single-6d/RESULTS.md).
    refill_transitions: int = 5_000
    torch_threads: int = 0  # 0 = leave torch's default
    # Step the envs while the learner makes the updates the step earns (updates then lag collection
    # by one step; as reproducible as sequential, see Trainer.collect_and_update). False = updates
    # follow each step, as the runs before this default (the shipped checkpoints) were trained.
    overlap_collection: bool = True
    # The learner's networks as torch.compile'd kernels (learning/compile.py): same math, float
    # rounding differs. Costs a compile per batch shape when a run starts; eval and run stay eager.
    compile: bool | str = False  # or "auto": compiled where bf16 runs natively (learning/hardware.py)


@dataclass
class ActionConfig:
    """The action layout the actor and critic maps are sized for (envs/spaces.ActionLayout); the env
    options of the same names (`--env-opt motion=6d`) set it, and it sets them (learning/train.py)."""

    primitives: list[str] = field(default_factory=lambda: ["push"])  # one actor/critic head each
    contact: str = "point"  # "point" | "6d": + 3 orientation parameters
    motion: str = "3d"  # "3d" | "6d": + 3 delta-rotation parameters
    contact_offset: bool = False  # + 3 offset parameters

    @property
    def layout(self) -> ActionLayout:
        return ActionLayout(tuple(self.primitives), self.contact, self.motion, self.contact_offset)


ACTION_KEYS = ("primitives", "contact", "motion", "contact_offset")


@dataclass
class Config:
    name: str = "paper"
    network: NetworkConfig = field(default_factory=NetworkConfig)
    obs: ObsConfig = field(default_factory=ObsConfig)
    algo: AlgoConfig = field(default_factory=AlgoConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    action: ActionConfig = field(default_factory=ActionConfig)
    format_version: int = FORMAT_VERSION

    def validate(self) -> "Config":
        a, o = self.algo, self.obs
        if self.network.precision not in PRECISIONS:
            raise ValueError(f"network.precision must be one of {', '.join(PRECISIONS)}, "
                             f"got {self.network.precision!r}")
        if not (isinstance(self.train.compile, bool) or self.train.compile == "auto"):
            raise ValueError(f"train.compile must be true, false or 'auto', got {self.train.compile!r}")
        if a.location_policy not in ("softmax", "random"):
            raise ValueError(f"algo.location_policy must be 'softmax' or 'random', got {a.location_policy!r}")
        if self.network.point_features not in ("segmentation", "global_query"):
            raise ValueError("network.point_features must be 'segmentation' or 'global_query', "
                             f"got {self.network.point_features!r}")
        if o.goal_encoding not in ("flow", "goal_pc", "goal_transform"):
            raise ValueError(f"obs.goal_encoding must be flow, goal_pc or goal_transform, got {o.goal_encoding!r}")
        if o.map_points not in ("env", "subsample"):
            raise ValueError(f"obs.map_points must be 'env' or 'subsample', got {o.map_points!r}")
        if a.contact_mode not in ("point", "regress", "none"):
            raise ValueError(f"algo.contact_mode must be point, regress or none, got {a.contact_mode!r}")
        if o.input not in ("points", "state"):
            raise ValueError(f"obs.input must be 'points' or 'state', got {o.input!r}")
        if o.input == "state" and a.contact_mode == "point":
            raise ValueError("obs.input=state needs algo.contact_mode regress or none (a contact point is "
                             "chosen from the point cloud)")
        if a.contact_mode != "point" and (o.goal_encoding != "flow" or not self.network.actor_map
                                          or self.network.point_features != "segmentation"
                                          or a.location_policy != "softmax"):
            raise ValueError(f"algo.contact_mode={a.contact_mode!r} is a baseline of its own; it does not combine "
                             "with the goal-encoding, actor-map, point-feature or location-policy ablations")
        if not isinstance(a.replay_resample, bool):
            raise ValueError(f"algo.replay_resample must be true or false, got {a.replay_resample!r}")
        if a.replay_resample and (a.contact_mode != "point" or o.input != "points" or o.num_object_points <= 0):
            raise ValueError("algo.replay_resample redraws HACMan's learner subsample of a stored point cloud: it "
                             "needs algo.contact_mode=point, obs.input=points and obs.num_object_points > 0")
        if isinstance(a.target_subsamples, int) and a.target_subsamples > 1 and not a.replay_resample:
            raise ValueError("algo.target_subsamples > 1 averages targets over fresh subsamples of s': it needs "
                             "algo.replay_resample=true")
        if a.ee_distance_weight != 0.0 and a.contact_mode != "none":
            raise ValueError("algo.ee_distance_weight applies to contact_mode 'none' only (App. B)")
        if not 0.0 <= a.gamma <= 1.0 or a.beta <= 0 or not 0.0 <= a.epsilon <= 1.0:
            raise ValueError("need 0<=gamma<=1, beta>0, 0<=epsilon<=1")
        if a.q_clamp[0] >= a.q_clamp[1]:
            raise ValueError(f"algo.q_clamp must be (low, high) with low < high, got {a.q_clamp}")
        try:
            layout = self.action.layout
            if a.contact_mode != "point":  # the baselines take the push's options, as their env modes do
                from hacman_drake.envs.action_modes import check_layout

                check_layout({"regress": "regress", "none": "delta"}[a.contact_mode], layout)
        except (ValueError, TypeError) as err:
            raise ValueError(f"action: {err}") from err
        self._validate_sizes()
        return self

    def _validate_sizes(self) -> None:
        """Counts and rates a run cannot mean anything with (batch_size=0 gives NaN losses, rc 0)."""
        a, o, t = self.algo, self.obs, self.train
        at_least = {"algo.batch_size": (a.batch_size, 1), "algo.policy_delay": (a.policy_delay, 1),
                    "algo.initial_steps": (a.initial_steps, 0), "algo.actor_warmup_updates": (a.actor_warmup_updates, 0),
                    "train.refill_transitions": (t.refill_transitions, 0),
                    "obs.num_object_points": (o.num_object_points, 0),
                    "obs.num_background_points": (o.num_background_points, 0),
                    "obs.map_subsamples": (o.map_subsamples, 1),
                    "algo.explore_map_subsamples": (a.explore_map_subsamples, 1),
                    "algo.target_subsamples": (a.target_subsamples, 1),
                    "train.total_steps": (t.total_steps, 1), "train.num_workers": (t.num_workers, 1),
                    "train.buffer_size": (t.buffer_size, 1), "train.eval_every": (t.eval_every, 1),
                    "train.eval_episodes": (t.eval_episodes, 1), "train.checkpoint_every": (t.checkpoint_every, 1),
                    "train.log_every": (t.log_every, 1), "train.torch_threads": (t.torch_threads, 0),
                    "network.backbone.max_neighbors": (self.network.backbone.max_neighbors, 1),
                    "network.backbone.interp_k": (self.network.backbone.interp_k, 1)}
        for key, (value, low) in at_least.items():
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"{key} must be an integer, got {value!r}")
            if value < low:
                raise ValueError(f"{key} must be >= {low}, got {value}")
        if isinstance(a.target_update_every, bool) or not isinstance(a.target_update_every, int) \
                or a.target_update_every < 0:
            raise ValueError(f"algo.target_update_every must be an integer >= 0, got {a.target_update_every!r}")
        positive = {"algo.lr": a.lr, "algo.tau": a.tau, "algo.beta": a.beta}
        for key, value in positive.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise ValueError(f"{key} must be a positive number, got {value!r}")
        non_negative = {"algo.critic_updates_per_step": a.critic_updates_per_step,
                        "algo.exploration_noise": a.exploration_noise, "algo.target_noise": a.target_noise,
                        "algo.target_noise_clip": a.target_noise_clip, "algo.reward_scale": a.reward_scale,
                        "algo.grad_clip": a.grad_clip, "algo.ee_distance_weight": a.ee_distance_weight}
        for key, value in non_negative.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
                raise ValueError(f"{key} must be a number >= 0, got {value!r}")
        if a.tau > 1:
            raise ValueError(f"algo.tau must lie in (0, 1], got {a.tau}")


def cpu_small() -> Config:
    """Narrow network on few points and neighbours: ~20x cheaper than `paper`, for CPU training."""
    bb = BackboneConfig(
        sa1_ratio=0.25, sa1_radius=0.25, sa1_mlp=[16, 32],
        sa2_ratio=0.25, sa2_radius=0.5, sa2_mlp=[32, 64],
        global_mlp=[64, 128], fp3_mlp=[64], fp2_mlp=[64], fp1_mlp=[64],
        max_neighbors=16, interp_k=3,
    )
    return Config(
        name="cpu-small",
        network=NetworkConfig(backbone=bb, critic_mlp=[64, 64], actor_mlp=[64]),
        obs=ObsConfig(num_object_points=32, num_background_points=32),
        # lr 1e-3 (paper 1e-4) and rewards x10 are what made the toy learn in minutes (see
        # models/checkpoints/toy-planar/RESULTS.md); the rest is the paper's.
        algo=AlgoConfig(initial_steps=1000, lr=1e-3, reward_scale=10.0),
        # one learner thread beside 2 env workers: 2 threads ran 15 updates/s against 24 with one
        # (single-6d training, 32+32 points, 2 cores, 2026-12-14; ops this small do not parallelise)
        train=TrainConfig(num_workers=2, buffer_size=100_000, eval_every=1000, checkpoint_every=1000,
                          log_every=100, torch_threads=1),
    )


def cpu() -> Config:
    """The default CPU config: the paper's observation (400 object + 400 background points) on
    two CPU cores, with cpu-small's widths and a sampling chosen by measurement
    (scripts/bench_learner.py; see learning/README.md for the grid).

    Departures from the paper's table (Appendix B) and its PyG PointNet++ sizes, and why:
      * PointNet++ widths SA [16,32]/[32,64], global [64,128], FP [64]/[64]/[64] (paper
        [64,64,128]/[128,128,256], [256,512,1024], [256,256]/[256,128]/[128,128,128]) and 16
        neighbours per ball (PyG's 64): a paper-sized update is ~270 GFLOP;
      * SA1 keeps 1 point in 8 (paper 1 in 5) with radius 0.3 (paper 0.2); SA2 radius 0.5
        (paper 0.4): fewer, larger balls. At 1 in 4 an update cost 1.5x more for the same widths;
      * critic/actor MLPs [64, 64] / [64] (paper [128, 128, 128]);
      * lr 1e-3 and rewards x10, 1000 initial random steps (paper 1e-4, x1, 10000), as cpu-small:
        what made the toy and the single-cube planar runs learn within hours here;
      * precision "auto": bf16 autocast over the networks where the CPU multiplies bf16 natively
        (AMX, AVX512-BF16), fp32 elsewhere (the paper trains in fp32); weights, optimiser state,
        targets and losses stay fp32 (tests/learning/test_learns_toy.py compares the two);
      * compile "auto": the networks compiled under bf16 (train.compile; 1.5x per update on an AMX
        Xeon) and eager in fp32 (compiled was 0.74x on an AVX2 EPYC; scripts/bench_learner.py --ab-compile).
    Unchanged: batch 64, gamma 0.99, 2 critic updates per env step, actor and target updates
    every 4th critic update (0.5 per env step), tau 0.005, beta 0.1, clamp [-20, 0] in env
    reward units (AlgoConfig.target_clamp).
    """
    cfg = cpu_small()
    cfg.name = "cpu"
    bb = cfg.network.backbone
    bb.sa1_ratio, bb.sa1_radius = 0.125, 0.3
    cfg.network.precision = "auto"
    cfg.obs = ObsConfig(num_object_points=400, num_background_points=400)
    cfg.train.buffer_size = 200_000
    cfg.train.torch_threads = 2
    cfg.train.compile = "auto"
    return cfg


def paper() -> Config:
    """The paper's hyperparameters (Appendix B) and PyG PointNet++ sizes, run in bf16 autocast with
    the networks compiled: 1.34 s per update at 400+400 points on 2 CPU threads, against 3.95 s in
    bf16 eager and 4.04 s in fp32 compiled (same quiet machine, 2026-12-14; learning/README.md).
    Weights, optimiser state, targets and losses stay fp32 (tests/learning/test_precision.py
    compares the paper-sized networks' Q values and gradients in both precisions).
    Both are "auto": bf16 and compiled where the device has native bf16 (AMX, AVX512-BF16, CUDA),
    fp32 eager elsewhere (learning/hardware.py). `--set network.precision=fp32 --set
    train.compile=false` runs it as the paper did.
    """
    cfg = Config()
    cfg.network.precision = "auto"
    cfg.train.compile = "auto"
    return cfg


NAMED_CONFIGS = {"paper": paper, "cpu": cpu, "cpu-small": cpu_small}

# Ablations (App. C) and baselines (App. B) as overrides on any named config; same trainer, env and
# executor, no copies. The baselines' values are the paper's baseline table where it differs from
# HACMan's: actor 0.25 per env step (policy_delay 8 of 2 critic updates per step) with targets kept
# at 0.5 (every 4th critic update) for the point-cloud ones; lambda_dist 1 (point cloud), 5 (state).
ABLATIONS: dict[str, list[str]] = {
    "greedy": ["algo.gamma=0.0"],
    "random-location": ["algo.location_policy=random"],
    "no-actor-map": ["network.actor_map=false"],
    "goal-pc": ["obs.goal_encoding=goal_pc"],
    "goal-transform": ["obs.goal_encoding=goal_transform"],
    "global-query": ["network.point_features=global_query"],
    # Appendix C's extended motion parameters (action-space options; the env follows cfg.action)
    # and a two-primitive library (HACMan++-style); same learner, wider or more heads.
    "6d-motion": ["action.motion=6d"],
    "6d-contact": ["action.contact=6d"],
    "contact-offset": ["action.contact_offset=true"],
    "push-poke": ["action.primitives=[push, poke]"],
    "regress-location-6d-motion": ["algo.contact_mode=regress", "algo.policy_delay=8", "algo.target_update_every=4",
                                   "action.motion=6d"],
    "regress-location": ["algo.contact_mode=regress", "algo.policy_delay=8", "algo.target_update_every=4"],
    "regress-location-state": ["algo.contact_mode=regress", "obs.input=state"],
    "no-location": ["algo.contact_mode=none", "algo.policy_delay=8", "algo.target_update_every=4",
                    "algo.ee_distance_weight=1.0"],
    "no-location-state": ["algo.contact_mode=none", "obs.input=state", "algo.ee_distance_weight=5.0"],
}


def named_config(name: str) -> Config:
    if name not in NAMED_CONFIGS:
        raise KeyError(f"unknown config {name!r}; known: {sorted(NAMED_CONFIGS)}")
    return NAMED_CONFIGS[name]().validate()


_SECTIONS = {"BackboneConfig": BackboneConfig, "NetworkConfig": NetworkConfig, "ObsConfig": ObsConfig,
             "AlgoConfig": AlgoConfig, "TrainConfig": TrainConfig, "ActionConfig": ActionConfig}


def _build(cls: type, data: dict[str, Any]) -> Any:
    kwargs = {}
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key, value in data.items():
        if key not in fields:
            raise ValueError(f"unknown config key {cls.__name__}.{key}")
        sub = _SECTIONS.get(str(fields[key].type))
        if sub is not None:
            if not isinstance(value, dict):
                raise ValueError(f"config section {cls.__name__}.{key} must be a mapping, got {value!r}")
            value = _build(sub, value)
        elif key == "q_clamp":
            value = tuple(float(v) for v in value)
        kwargs[key] = value
    return cls(**kwargs)


# Keys that set how a run uses the machine, not what it learns (the same math; thread counts and
# compiled kernels change float rounding only): `train --resume --set` may change them.
# network.precision is one: bf16 autocast runs the same networks and losses at a coarser matmul
# rounding, and a run started in bf16 on one machine may need to go on in fp32 on another that has
# no native bf16 (learning/hardware.py).
RUNTIME_KEYS = ("train.torch_threads", "train.compile", "train.log_every", "train.checkpoint_every",
                "train.refill_transitions", "network.precision")


def same_learning(a: Config, b: Config) -> bool:
    """a == b but for RUNTIME_KEYS: a run may resume under b."""
    return set(changed_values(a, b)) <= set(RUNTIME_KEYS)


# Keys that change what the networks see of a point cloud (how many points, how they are sampled
# and grouped, the matmul precision) but not a single parameter's shape: weights trained under one
# value run under another, so `train --init-from` may change them (a fine-tune at a denser
# observation); a replay buffer may not follow, its observations and stored FPS plan are sized by them.
OBSERVATION_KEYS = ("obs.num_object_points", "obs.num_background_points", "obs.dense_map", "obs.map_subsamples",
                    "obs.map_points", "network.precision",
                    *(f"network.backbone.{k}" for k in ("sa1_ratio", "sa1_radius", "sa2_ratio", "sa2_radius",
                                                         "max_neighbors", "interp_k")))


def flat_items(cfg: Config) -> dict[str, Any]:
    """Every config value under its dotted key (e.g. "network.backbone.sa1_ratio")."""
    out: dict[str, Any] = {}

    def walk(obj: Any, prefix: str) -> None:
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if dataclasses.is_dataclass(value):
                walk(value, prefix + f.name + ".")
            else:
                out[prefix + f.name] = value
    walk(cfg, "")
    return out


def changed_values(a: Config, b: Config, sections: tuple[str, ...] = ()) -> dict[str, list[Any]]:
    """{dotted key: [a's value, b's value]} where they differ (within `sections` when given)."""
    fa, fb = flat_items(a), flat_items(b)
    return {k: [fa[k], fb[k]] for k in fa if fa[k] != fb[k] and (not sections or k.split(".")[0] in sections)}


# Keys added after FORMAT_VERSION 1 was fixed, whose default reproduces what runs did before them;
# a checkpoint written before a key existed may lack exactly these and nothing else.
# absent precision = fp32 and absent point_features = segmentation, as the shipped checkpoints were trained
# absent contact_mode-related keys = HACMan's (points input, no distance term, targets with the actor);
# absent action = HACMan's push with 3-D motion at a point
ADDED_LATER = frozenset({"train.overlap_collection", "train.compile", "network.precision", "network.point_features",
                         "obs.input", "algo.ee_distance_weight", "algo.target_update_every", "algo.actor_warmup_updates",
                         "train.refill_transitions", "action", "obs.dense_map", "obs.map_subsamples", "obs.map_points",
                         "algo.actor_preact_l2", "algo.explore_map_subsamples",
                         "algo.replay_resample", "algo.target_subsamples"})
# ... and the value an absent key stands for, where it is not today's default
LEGACY_VALUES = {"train.overlap_collection": False}


def missing_keys(data: dict[str, Any], cls: type = None, prefix: str = "") -> list[str]:
    """Dotted keys of the config schema absent from `data` (nested sections included)."""
    cls = cls or Config
    missing = []
    for f in dataclasses.fields(cls):
        key = prefix + f.name
        sub = _SECTIONS.get(str(f.type))
        if f.name not in data:
            missing.append(key)
        elif sub is not None and isinstance(data[f.name], dict):
            missing += missing_keys(data[f.name], sub, key + ".")
    return missing


def config_from_dict(data: dict[str, Any], complete: bool = False) -> Config:
    """A validated Config. complete=True (checkpoints, run folders): every key must be present, so a
    trained value is never silently replaced by today's default (e.g. 400 points for a 32-point net)."""
    if not isinstance(data, dict):
        raise ValueError(f"config must be a mapping, got {type(data).__name__}")
    version = data.get("format_version")
    if version != FORMAT_VERSION:
        raise ValueError(f"config format_version {version!r} is not supported (this build reads {FORMAT_VERSION})")
    if complete:
        absent = [k for k in missing_keys(data) if k not in ADDED_LATER]
        if absent:
            raise ValueError(f"config is incomplete: missing {', '.join(absent)} (a checkpoint's config must "
                             "list every key; write it with save_config)")
        data = _with_legacy_values(data)
    try:
        return _build(Config, data).validate()
    except TypeError as err:  # a section given as a scalar, or a wrong shape
        raise ValueError(f"config has a value of the wrong type: {err}") from err


def _with_legacy_values(data: dict[str, Any]) -> dict[str, Any]:
    """A copy of a checkpoint's config with LEGACY_VALUES for the keys it was written without."""
    absent = set(missing_keys(data))
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in data.items()}
    for key, value in LEGACY_VALUES.items():
        if key in absent:
            section, name = key.split(".")
            out.setdefault(section, {})[name] = value
    return out


def config_to_dict(cfg: Config) -> dict[str, Any]:
    d = dataclasses.asdict(cfg)
    d["algo"]["q_clamp"] = list(d["algo"]["q_clamp"])
    return d


def save_config(cfg: Config, path: str | Path) -> None:
    Path(path).write_text(yaml.safe_dump(config_to_dict(cfg), sort_keys=False))


def load_config(path: str | Path, complete: bool = False) -> Config:
    try:
        return config_from_dict(yaml.safe_load(Path(path).read_text()), complete=complete)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from err


def overrides_outside(items: list[str], keys: tuple[str, ...]) -> list[str]:
    """The `section.key=value` strings among `items` whose key is not in `keys` (what a command
    that may change only some keys refuses)."""
    return [item for item in items if item.split("=", 1)[0].strip() not in keys]


def apply_overrides(cfg: Config, items: list[str]) -> Config:
    """Apply `section.key=value` strings (value parsed as YAML), e.g. `algo.initial_steps=500`."""
    d = config_to_dict(cfg)
    for item in items:
        if "=" not in item:
            raise ValueError(f"override {item!r} must look like section.key=value")
        path, raw = item.split("=", 1)
        node = d
        keys = path.split(".")
        for k in keys[:-1]:
            if k not in node or not isinstance(node[k], dict):
                raise ValueError(f"unknown config section {path!r}")
            node = node[k]
        if keys[-1] not in node:
            raise ValueError(f"unknown config key {path!r}")
        node[keys[-1]] = command_line_value(raw)
    return config_from_dict(d)


def sync_action(cfg: Config, env_overrides: dict[str, Any]) -> tuple[Config, dict[str, Any]]:
    """One action layout for the env and the learner: env options (`--env-opt motion=6d`) set the
    config's `action` section, and a non-default `action` section becomes env options, so a run's
    recorded config and env options agree (and a resumed run rebuilds the same env)."""
    d = config_to_dict(cfg)
    for k in ACTION_KEYS:
        if k in env_overrides:
            v = env_overrides[k]
            d["action"][k] = list(v) if k == "primitives" and isinstance(v, (list, tuple)) else v
    cfg = config_from_dict(d)
    env = dict(env_overrides)
    default = ActionConfig()
    for k in ACTION_KEYS:
        if getattr(cfg.action, k) != getattr(default, k):
            env[k] = getattr(cfg.action, k)
    return cfg, env
