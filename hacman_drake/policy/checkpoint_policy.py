"""Loading a trained HACMan checkpoint as the greedy policy (`HybridPolicy.decide`).

There is one greedy policy: the learner's `HybridPolicy`. `eval` calls its `act(..., "greedy")`
on batches; the Drake policy system, the demo and the cross-check call its `decide` on one
observation, which runs the same code and returns the critic map as well.
"""

from __future__ import annotations

from pathlib import Path

from hacman_drake import MODELS_DIR

DEFAULT_CHECKPOINT_DIRS = (MODELS_DIR / "checkpoints" / "single-planar",)


def find_default_checkpoint() -> Path | None:
    """The shipped single-cube planar checkpoint, if this checkout has one."""
    for d in DEFAULT_CHECKPOINT_DIRS:
        if (d / "weights.pt").exists() or (d / "best.json").exists() or any(d.glob("best-*/weights.pt")):
            return d
    return None


def load_greedy_policy(path: str | Path, device: str = "auto", seed: int = 0, observation: list[str] | tuple = ()):
    """The checkpoint's HybridPolicy on CPU or CUDA ("auto" picks CUDA when present); `seed`
    seeds its subsampling of each observation to the learner's point counts. `observation`
    ("KEY=VALUE", configs.OBSERVATION_KEYS) runs the weights at other point counts (run --set)."""
    import torch

    from hacman_drake.learning.checkpoint import load_policy
    from hacman_drake.learning.agents import make_policy

    if device == "auto":
        device = "cuda" if torch.cuda.is_available() else "cpu"
    agent, cfg, meta = load_policy(Path(path), device=device, observation=observation)
    return make_policy(agent, cfg, seed=seed, meta=meta)  # HybridPolicy, or a baseline's ContinuousPolicy
