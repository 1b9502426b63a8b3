"""Gymnasium envs. `make_env(variant)` is the one way learners and CLIs get an env.

Variants map a name to a factory so that training code never imports a specific engine.
Factories are registered lazily (strings) so importing this module does not import Drake.
"""

from __future__ import annotations

import importlib
from typing import Any, Callable

import gymnasium as gym

# variant name -> "module:function(seed=..., **overrides) -> gym.Env"
VARIANTS: dict[str, str] = {
    "single-planar": "hacman_drake.envs.pose_alignment:make_variant",
    "single-6d-fixed-init": "hacman_drake.envs.pose_alignment:make_variant",
    "single-6d": "hacman_drake.envs.pose_alignment:make_variant",
    "cylindrical-planar": "hacman_drake.envs.pose_alignment:make_variant",
    "cylindrical-6d-fixed-init": "hacman_drake.envs.pose_alignment:make_variant",
    "cylindrical-6d": "hacman_drake.envs.pose_alignment:make_variant",
    "all-6d": "hacman_drake.envs.pose_alignment:make_variant",
    # kinematic toy (no physics) for fast learning checks
    "toy-planar": "hacman_drake.envs.toy:make_variant",
    "toy-6d": "hacman_drake.envs.toy:make_variant",
}


def register_variant(name: str, target: str) -> None:
    VARIANTS[name] = target


def _resolve(target: str) -> Callable[..., gym.Env]:
    module, fn = target.split(":")
    return getattr(importlib.import_module(module), fn)


def variant_object_set(variant: str) -> str:
    """The object set a variant trains on (its factory module's VARIANT_CONFIGS; "train" if it has none)."""
    if variant not in VARIANTS:
        raise KeyError(f"unknown env variant {variant!r}; known: {sorted(VARIANTS)}")
    module = importlib.import_module(VARIANTS[variant].split(":")[0])
    return getattr(module, "VARIANT_CONFIGS", {}).get(variant, {}).get("object_set", "train")


def episode_steps(variant: str, overrides: dict | None = None) -> int:
    """The episode length a variant runs with these overrides (its VARIANT_CONFIGS' max_steps, 10 if unstated)."""
    if variant not in VARIANTS:
        raise KeyError(f"unknown env variant {variant!r}; known: {sorted(VARIANTS)}")
    if overrides and "max_steps" in overrides:
        return int(overrides["max_steps"])
    module = importlib.import_module(VARIANTS[variant].split(":")[0])
    return int(getattr(module, "VARIANT_CONFIGS", {}).get(variant, {}).get("max_steps", 10))


def make_env(variant: str, seed: int | None = None, **overrides: Any) -> gym.Env:
    """Build the env for a named task variant (see VARIANTS) with config overrides."""
    if variant not in VARIANTS:
        raise KeyError(f"unknown env variant {variant!r}; known: {sorted(VARIANTS)}")
    return _resolve(VARIANTS[variant])(variant=variant, seed=seed, **overrides)

