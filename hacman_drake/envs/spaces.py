"""The observation and action contract shared by every HACMan env (Drake, MuJoCo twin, toy).

Keeping it in one place is what lets learners, policies and envs be swapped freely.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from hacman_drake.perception.observation import OBS_KEYS  # noqa: E402,F401 (the contract lives with the type)


def observation_space(num_points: int) -> gym.spaces.Dict:
    """Fixed-size point-set observation; `valid` marks padding, `object_mask` the object points."""
    n = num_points
    # Points and flows are metres in the robot frame; 10 m bounds anything a bin task can produce.
    vec = gym.spaces.Box(-10.0, 10.0, (n, 3), np.float32)
    return gym.spaces.Dict(
        {
            "points": vec,
            "normals": gym.spaces.Box(-1.0, 1.0, (n, 3), np.float32),
            "flow": vec,
            "object_mask": gym.spaces.Box(0.0, 1.0, (n,), np.float32),
            "valid": gym.spaces.Box(0.0, 1.0, (n,), np.float32),
        }
    )


def action_space(num_points: int, num_candidates: int | None = None) -> gym.spaces.Dict:
    """Contact point (index into the observed points) + motion parameters in [-1, 1]^3.

    Envs that put the object points first may pass `num_candidates` (their object slots) so the
    space covers only indices that can be object points; padding there is still rejected.
    """
    return gym.spaces.Dict(
        {
            "point": gym.spaces.Discrete(num_candidates or num_points),
            "motion": gym.spaces.Box(-1.0, 1.0, (3,), np.float32),
        }
    )


class InvalidActionError(ValueError):
    """An action the env cannot execute: not an object point, out of range, or NaN."""


class EpisodeOverError(RuntimeError):
    """step() with no episode running: before reset(), after termination or truncation, or after close()."""


def check_can_step(reset_done: bool, episode_over: bool, closed: bool) -> None:
    """The gymnasium contract every HACMan env enforces, so a driver loop that misses `truncated`
    fails loudly instead of stepping past max_steps."""
    if closed:
        raise EpisodeOverError("the env is closed; make a new one")
    if not reset_done:
        raise EpisodeOverError("call reset() before step()")
    if episode_over:
        raise EpisodeOverError("the episode has ended (terminated or truncated); call reset() before step()")


def _point_index(point) -> int:
    """An integer index as given (int, numpy integer, or a one-element integer array); 3.7, "3" and
    True are rejected rather than cast to 3, 3 and 1."""
    arr = np.asarray(point)
    if isinstance(point, (bool, np.bool_)) or arr.dtype.kind not in "iu" or arr.size != 1:
        raise InvalidActionError(f"action['point'] must be an integer index, got {point!r}")
    return int(arr.reshape(-1)[0])


def validate_action(action: dict, obs: dict) -> tuple[int, np.ndarray]:
    """Return (point index, motion) or raise InvalidActionError with a message a user can act on."""
    if not isinstance(action, dict) or "point" not in action or "motion" not in action:
        raise InvalidActionError(f"action must be a dict with 'point' and 'motion', got {action!r}")
    idx = _point_index(action["point"])
    n = obs["points"].shape[0]
    if not 0 <= idx < n:
        raise InvalidActionError(f"action['point']={idx} is outside [0, {n})")
    if obs["valid"][idx] < 0.5 or obs["object_mask"][idx] < 0.5:
        raise InvalidActionError(
            f"action['point']={idx} is not a valid object point (valid={obs['valid'][idx]:.0f}, "
            f"object_mask={obs['object_mask'][idx]:.0f}); choose among object points"
        )
    raw = np.asarray(action["motion"])
    if raw.dtype.kind not in "iuf":  # complex, bool, strings, objects: never cast silently
        raise InvalidActionError(f"action['motion'] must be real numbers, got {action['motion']!r} ({raw.dtype})")
    motion = raw.astype(np.float64).reshape(-1)
    if motion.shape != (3,):
        raise InvalidActionError(f"action['motion'] must have 3 entries, got shape {motion.shape}")
    if not np.all(np.isfinite(motion)):
        raise InvalidActionError(f"action['motion'] has non-finite entries: {motion}")
    if np.any(np.abs(motion) > 1.0 + 1e-6):
        raise InvalidActionError(f"action['motion'] must lie in [-1, 1]^3, got {motion}")
    return idx, motion
