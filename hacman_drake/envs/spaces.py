"""The observation and action contract shared by every HACMan env (Drake, MuJoCo twin, toy).

Keeping it in one place is what lets learners, policies and envs be swapped freely.
"""

from __future__ import annotations

import dataclasses as dc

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


CONTACT_MODES = ("point", "6d")
MOTION_MODES = ("3d", "6d")


def param_dim(primitive: str, contact: str = "point", motion: str = "3d") -> int:
    """Parameters a primitive reads (control/primitives.py plans from them; the learner sizes its heads):
    push: translation 3, + rotation 3 with motion="6d", + contact orientation 3 with contact="6d";
    poke: strength 1."""
    if primitive == "push":
        return 3 + 3 * (motion == "6d") + 3 * (contact == "6d")
    if primitive == "poke":
        return 1
    raise ValueError(f"unknown primitive {primitive!r}; known: push, poke")


@dc.dataclass(frozen=True)
class ActionLayout:
    """What an action's `motion` vector holds (paper App. C options; HACMan++-style primitives):
    [the chosen primitive's parameters, zero-padded to the widest primitive | contact offset (3)].
    The default (push, point contact, 3-D motion, no offset) is HACMan's [-1, 1]^3."""

    primitives: tuple[str, ...] = ("push",)
    contact: str = "point"
    motion: str = "3d"
    contact_offset: bool = False

    def __post_init__(self) -> None:
        if self.contact not in CONTACT_MODES:
            raise ValueError(f"contact must be one of {CONTACT_MODES}, got {self.contact!r}")
        if self.motion not in MOTION_MODES:
            raise ValueError(f"motion must be one of {MOTION_MODES}, got {self.motion!r}")
        if not isinstance(self.contact_offset, bool):
            raise ValueError(f"contact_offset must be true or false, got {self.contact_offset!r}")
        names = tuple(self.primitives)
        if not names or len(set(names)) != len(names):
            raise ValueError(f"primitives must be distinct names, got {list(names)}")
        for n in names:
            param_dim(n)
        object.__setattr__(self, "primitives", names)

    @property
    def param_dims(self) -> tuple[int, ...]:
        return tuple(param_dim(p, self.contact, self.motion) for p in self.primitives)

    @property
    def param_width(self) -> int:
        return max(self.param_dims)

    @property
    def motion_dim(self) -> int:
        return self.param_width + 3 * self.contact_offset

    @property
    def num_primitives(self) -> int:
        return len(self.primitives)

    def used(self, k: int) -> np.ndarray:
        """(motion_dim,) bool: the entries primitive k reads (its parameters, and the offset)."""
        m = np.zeros(self.motion_dim, bool)
        m[:self.param_dims[k]] = True
        m[self.param_width:] = True
        return m

    def split(self, motion: np.ndarray, k: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """(primitive k's parameters, the contact offset in [-1, 1]^3, zeros without the option)."""
        motion = np.asarray(motion, float)
        offset = motion[self.param_width:self.param_width + 3] if self.contact_offset else np.zeros(3)
        return motion[:self.param_dims[k]], offset


def action_space(num_points: int, num_candidates: int | None = None, layout: ActionLayout | None = None) -> gym.spaces.Dict:
    """Contact point (index into the observed points) + motion parameters in [-1, 1]^motion_dim
    (3 by default), + the primitive's index when the library has more than one.

    Envs that put the object points first may pass `num_candidates` (their object slots) so the
    space covers only indices that can be object points; padding there is still rejected.
    """
    layout = layout or ActionLayout()
    spaces = {
        "point": gym.spaces.Discrete(num_candidates or num_points),
        "motion": gym.spaces.Box(-1.0, 1.0, (layout.motion_dim,), np.float32),
    }
    if layout.num_primitives > 1:
        spaces["primitive"] = gym.spaces.Discrete(layout.num_primitives)
    return gym.spaces.Dict(spaces)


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


def validate_action(action: dict, obs: dict, layout: ActionLayout | None = None) -> tuple[int, np.ndarray]:
    """Return (point index, motion) or raise InvalidActionError with a message a user can act on."""
    layout = layout or ActionLayout()
    width = layout.motion_dim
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
    if motion.shape != (width,):
        raise InvalidActionError(f"action['motion'] must have {width} entries, got shape {motion.shape}")
    if not np.all(np.isfinite(motion)):
        raise InvalidActionError(f"action['motion'] has non-finite entries: {motion}")
    if np.any(np.abs(motion) > 1.0 + 1e-6):
        raise InvalidActionError(f"action['motion'] must lie in [-1, 1]^{width}, got {motion}")
    return idx, motion


def validate_primitive(action: dict, layout: ActionLayout | None = None) -> int:
    """The action's primitive index (0 when the library has one primitive and the action names none)."""
    layout = layout or ActionLayout()
    if "primitive" not in action:
        if layout.num_primitives > 1:
            raise InvalidActionError(f"action must name a 'primitive' in [0, {layout.num_primitives}) "
                                     f"({', '.join(layout.primitives)})")
        return 0
    k = _point_index(action["primitive"])
    if not 0 <= k < layout.num_primitives:
        raise InvalidActionError(f"action['primitive']={k} is outside [0, {layout.num_primitives})")
    return k
