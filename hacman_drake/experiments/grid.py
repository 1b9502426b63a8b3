"""An experiment grid: methods x variants x seeds at one step budget, loaded from YAML.

    name: single-planar-reduced
    methods: [hacman, greedy]
    variants: [single-planar]
    seeds: [0, 1]
    steps: 3000
    config: cpu-small          # named learner config or a YAML path (every method starts from it)
    set: [algo.initial_steps=500]
    workers: 1                 # env workers per trial
    cpus_per_trial: 1
    eval_episodes: 50
    eval_splits: [train]       # Table 2 adds unseen-instance, unseen-category
    env_opts: {}
    in_process: false          # envs in the trial's own process (toy variants)
"""

from __future__ import annotations

import dataclasses as dc
from pathlib import Path

import yaml

from hacman_drake.experiments.methods import METHODS, SPLIT_LABELS


@dc.dataclass(frozen=True)
class TrialSpec:
    method: str
    variant: str
    seed: int

    @property
    def key(self) -> str:
        """The trial's folder under DIR/trials (stable, so a rerun resumes it)."""
        return f"{self.method}/{self.variant}/seed{self.seed}"


@dc.dataclass
class Grid:
    name: str
    methods: list[str]
    variants: list[str]
    seeds: list[int]
    steps: int
    config: str = "cpu-small"
    set: list[str] = dc.field(default_factory=list)
    workers: int = 1
    cpus_per_trial: float = 1.0
    eval_episodes: int = 50
    eval_seed: int = 100_000
    eval_splits: list[str] = dc.field(default_factory=lambda: ["train"])
    env_opts: dict = dc.field(default_factory=dict)
    in_process: bool = False

    def __post_init__(self) -> None:
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown:
            raise ValueError(f"grid {self.name!r}: unknown methods {unknown}; known: {sorted(METHODS)}")
        bad_splits = [s for s in self.eval_splits if s not in SPLIT_LABELS]
        if bad_splits:
            raise ValueError(f"grid {self.name!r}: unknown eval_splits {bad_splits}; known: {list(SPLIT_LABELS)}")
        for key in ("methods", "variants", "seeds"):
            if not getattr(self, key):
                raise ValueError(f"grid {self.name!r}: {key} is empty")
        if self.steps < 1 or self.eval_episodes < 1 or self.workers < 1 or self.cpus_per_trial <= 0:
            raise ValueError(f"grid {self.name!r}: steps, eval_episodes, workers and cpus_per_trial must be positive")

    def trials(self) -> list[TrialSpec]:
        return [TrialSpec(m, v, int(s)) for m in self.methods for v in self.variants for s in self.seeds]

    def check_methods_build(self) -> None:
        """Fail before any trial starts if a method's config cannot be built (e.g. not implemented)."""
        from hacman_drake.learning.commands import _load_cfg
        from hacman_drake.learning.configs import ABLATIONS, apply_overrides

        base = _load_cfg(self.config, "cpu")
        for m in self.methods:
            method = METHODS[m]
            if method.ablation is not None and method.ablation not in ABLATIONS:
                raise ValueError(f"grid {self.name!r}: method {m!r} needs ablation {method.ablation!r}, "
                                 "which this build does not have")
            try:
                apply_overrides(base, ABLATIONS.get(method.ablation, []) + list(self.set))
            except ValueError as err:
                raise ValueError(f"grid {self.name!r}: method {m!r} cannot be configured: {err}") from err


def load_grid(path: str | Path) -> Grid:
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ValueError(f"cannot read grid {path}: {err}") from err
    if not isinstance(data, dict):
        raise ValueError(f"grid {path} must be a YAML mapping")
    fields = {f.name for f in dc.fields(Grid)}
    unknown = sorted(set(data) - fields)
    if unknown:
        raise ValueError(f"grid {path}: unknown keys {unknown}; known: {sorted(fields)}")
    data.setdefault("name", path.stem)
    try:
        return Grid(**data)
    except TypeError as err:
        raise ValueError(f"grid {path}: {err}") from err
