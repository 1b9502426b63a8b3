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


@dataclass
class ObsConfig:
    """What the learner feeds the networks; the env's N points are subsampled to these counts."""

    num_object_points: int = 400  # 0 = keep all of the env's points
    num_background_points: int = 400
    # "flow" (the paper's). "goal_pc" / "goal_transform" are ablations of a later issue.
    goal_encoding: str = "flow"


@dataclass
class AlgoConfig:
    """Hybrid TD3 (Section 5.2, Appendix B table)."""

    gamma: float = 0.99  # 0.0 = "Greedy" ablation
    tau: float = 0.005
    lr: float = 1e-4
    batch_size: int = 64
    critic_updates_per_step: float = 2.0  # per env transition
    policy_delay: int = 4  # actor and target update every 4th critic update (0.5 per env step)
    initial_steps: int = 10_000  # uniform random points and motions
    beta: float = 0.1  # location softmax temperature
    epsilon: float = 0.1  # epsilon-greedy over object points during exploration
    exploration_noise: float = 0.1  # Gaussian std on motion parameters while collecting
    target_noise: float = 0.2  # TD3 target policy smoothing
    target_noise_clip: float = 0.5
    q_clamp: tuple[float, float] = (-20.0, 0.0)
    # The learner trains on reward_scale * env reward. beta=0.1 and the [-20, 0] clamp assume
    # per-step rewards of order 1; an env reward of -(mean goal distance in m) is of order 0.1.
    reward_scale: float = 1.0
    # "softmax" (HACMan) or "random" ("Random Location" ablation: uniform over object points)
    location_policy: str = "softmax"
    # "point" (HACMan). "regress" / "none" are the baselines of a later issue.
    contact_mode: str = "point"
    grad_clip: float = 0.0  # 0 = off (paper has none); grad norms are logged either way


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
    torch_threads: int = 0  # 0 = leave torch's default
    # Step env worker processes while the learner updates (updates then lag collection by one
    # step). Off by default so runs reproduce the shipped curves exactly.
    overlap_collection: bool = False


@dataclass
class Config:
    name: str = "paper"
    network: NetworkConfig = field(default_factory=NetworkConfig)
    obs: ObsConfig = field(default_factory=ObsConfig)
    algo: AlgoConfig = field(default_factory=AlgoConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    format_version: int = FORMAT_VERSION

    def validate(self) -> "Config":
        a, o = self.algo, self.obs
        if a.location_policy not in ("softmax", "random"):
            raise ValueError(f"algo.location_policy must be 'softmax' or 'random', got {a.location_policy!r}")
        if o.goal_encoding != "flow":
            raise ValueError(f"obs.goal_encoding={o.goal_encoding!r} is not built yet; only 'flow' is")
        if a.contact_mode != "point":
            raise ValueError(f"algo.contact_mode={a.contact_mode!r} is not built yet; only 'point' is")
        if not 0.0 <= a.gamma <= 1.0 or a.beta <= 0 or not 0.0 <= a.epsilon <= 1.0:
            raise ValueError("need 0<=gamma<=1, beta>0, 0<=epsilon<=1")
        if a.q_clamp[0] >= a.q_clamp[1]:
            raise ValueError(f"algo.q_clamp must be (low, high) with low < high, got {a.q_clamp}")
        return self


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
        train=TrainConfig(num_workers=2, buffer_size=100_000, eval_every=1000, checkpoint_every=1000,
                          log_every=100, torch_threads=1),
    )


NAMED_CONFIGS = {"paper": Config, "cpu-small": cpu_small}

# Ablations of the paper (App. C) as overrides on any named config; same classes, no copies.
# "goal-pc", "goal-transform", "regress-location" and "no-location" are named by the config fields
# they need (obs.goal_encoding, algo.contact_mode) and rejected by validate() until built.
ABLATIONS: dict[str, list[str]] = {
    "greedy": ["algo.gamma=0.0"],
    "random-location": ["algo.location_policy=random"],
    "no-actor-map": ["network.actor_map=false"],
    "goal-pc": ["obs.goal_encoding=goal_pc"],
    "goal-transform": ["obs.goal_encoding=goal_transform"],
    "regress-location": ["algo.contact_mode=regress", "algo.policy_delay=8"],
    "no-location": ["algo.contact_mode=none", "algo.policy_delay=8"],
}


def named_config(name: str) -> Config:
    if name not in NAMED_CONFIGS:
        raise KeyError(f"unknown config {name!r}; known: {sorted(NAMED_CONFIGS)}")
    return NAMED_CONFIGS[name]().validate()


def _build(cls: type, data: dict[str, Any]) -> Any:
    kwargs = {}
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key, value in data.items():
        if key not in fields:
            raise ValueError(f"unknown config key {cls.__name__}.{key}")
        ftype = fields[key].type
        sub = {"BackboneConfig": BackboneConfig, "NetworkConfig": NetworkConfig, "ObsConfig": ObsConfig,
               "AlgoConfig": AlgoConfig, "TrainConfig": TrainConfig}.get(str(ftype))
        if sub is not None and isinstance(value, dict):
            value = _build(sub, value)
        elif key == "q_clamp":
            value = tuple(float(v) for v in value)
        kwargs[key] = value
    return cls(**kwargs)


def config_from_dict(data: dict[str, Any]) -> Config:
    version = data.get("format_version")
    if version != FORMAT_VERSION:
        raise ValueError(f"config format_version {version!r} is not supported (this build reads {FORMAT_VERSION})")
    return _build(Config, data).validate()


def config_to_dict(cfg: Config) -> dict[str, Any]:
    d = dataclasses.asdict(cfg)
    d["algo"]["q_clamp"] = list(d["algo"]["q_clamp"])
    return d


def save_config(cfg: Config, path: str | Path) -> None:
    Path(path).write_text(yaml.safe_dump(config_to_dict(cfg), sort_keys=False))


def load_config(path: str | Path) -> Config:
    return config_from_dict(yaml.safe_load(Path(path).read_text()))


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
        node[keys[-1]] = yaml.safe_load(raw)
    return config_from_dict(d)
