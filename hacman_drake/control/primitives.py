"""The primitive library: what the executor can do at a contact point (HACMan++'s spatially grounded primitives).

A primitive has a name, a parameter dimension, a precondition (`is_valid`, per point) and a plan
from a contact point, its outward normal and its parameters in [-1, 1]^param_dim. A plan is a
pre-contact pose (the driver places the gripper there and checks it for collision) and a list of
timed pose segments the executor interpolates; retreat, home and settle follow for every
primitive. The executor (control/primitive.py) only runs plans, so a new primitive is one class
here and one name in `PRIMITIVES`, and appears in every engine and driver.

Poses are 6-vectors: the tool position and the gripper's roll-pitch-yaw *joint* angles (a serial
x, then y, then z chain: R = Rx Ry Rz; poses.gimbal_to_matrix).
"""

from __future__ import annotations

import abc
import dataclasses as dc

import numpy as np

from hacman_drake.control.primitive import Phase, PrimitiveConfig
from hacman_drake.envs.spaces import CONTACT_MODES, MOTION_MODES, ActionLayout, param_dim
from hacman_drake.poses import gimbal_to_matrix, matrix_to_gimbal, zyx_to_matrix


@dc.dataclass(frozen=True)
class Segment:
    """Interpolate the gripper's desired pose from `start` to `end` over `duration` seconds."""

    phase: Phase
    start: np.ndarray
    end: np.ndarray
    duration: float


@dc.dataclass(frozen=True)
class PrimitivePlan:
    precontact: np.ndarray  # pose6 the driver teleports to (simulation) or the executor travels to ("move")
    segments: tuple[Segment, ...]


class Primitive(abc.ABC):
    """One entry of the library. Subclasses are pure functions of the config: no state, no Drake."""

    name: str = ""

    def __init__(self, config: PrimitiveConfig):
        self.config = config

    @property
    @abc.abstractmethod
    def param_dim(self) -> int:
        """Length of the parameter vector the policy outputs for this primitive."""

    @property
    @abc.abstractmethod
    def max_segments(self) -> int:
        """Most segments a plan can have (sizes the executor's plan state)."""

    def is_valid(self, points_n3: np.ndarray, normals_n3: np.ndarray) -> np.ndarray:
        """(n,) bool: where the primitive may be applied; invalid points are masked out of the critic map."""
        return np.ones(len(np.asarray(points_n3)), bool)

    @abc.abstractmethod
    def plan(self, contact_W: np.ndarray, normal_W: np.ndarray, params: np.ndarray) -> PrimitivePlan:
        """The pre-contact pose and the segments, from a contact point, a unit normal and clipped params."""

    # -- shared pieces -----------------------------------------------------------------------------
    def aligned_joints(self, normal: np.ndarray) -> np.ndarray:
        """Fingers down; with `align_yaw`, turned about z so the fingers' narrow side faces the normal."""
        n = normal
        yaw = float(np.arctan2(n[1], n[0])) if self.config.align_yaw and np.hypot(n[0], n[1]) > 0.3 else 0.0
        return np.array([0.0, 0.0, yaw])

    def retreat(self, end6: np.ndarray, normal: np.ndarray) -> Segment:
        """Back off along the normal and up, keeping the orientation."""
        cfg = self.config
        up = end6[:3] + cfg.retreat_distance * (0.5 * normal + np.array([0.0, 0.0, 1.0]))
        return Segment(Phase.RETREAT, end6, np.r_[up, end6[3:]], cfg.retreat_duration)


class PushPrimitive(Primitive):
    """HACMan's contact-then-push (Appendix A.5) with the Appendix C options.

    params = [translation (3) | rotation (3), motion="6d" | contact orientation (3), contact="6d"]:
      translation  a * action_scale per action repeat, in the world frame;
      rotation     ZYX Euler delta a * rotation_scale per action repeat, about the fingertip, world frame;
      orientation  the gripper at contact as ZYX Euler (z, y, x) = (pi a_z, pi/2 a_y, pi/2 a_x).
    """

    name = "push"

    @property
    def param_dim(self) -> int:
        return param_dim(self.name, self.config.contact, self.config.motion)

    @property
    def max_segments(self) -> int:
        return self.config.action_repeat + 2

    def contact_joints(self, normal: np.ndarray, params: np.ndarray) -> np.ndarray:
        if self.config.contact != "6d":
            return self.aligned_joints(normal)
        k = 6 if self.config.motion == "6d" else 3
        zyx = np.array([np.pi, 0.5 * np.pi, 0.5 * np.pi]) * params[k:k + 3]
        return matrix_to_gimbal(zyx_to_matrix(zyx))

    def plan(self, contact_W: np.ndarray, normal_W: np.ndarray, params: np.ndarray) -> PrimitivePlan:
        cfg = self.config
        contact, n = np.asarray(contact_W, float), np.asarray(normal_W, float)
        q0 = self.contact_joints(n, params)
        delta = cfg.action_scale * params[:3]
        precontact = np.r_[contact + cfg.precontact_offset * n, q0]
        segments = [Segment(Phase.APPROACH, precontact, np.r_[contact, q0], cfg.approach_duration)]
        if cfg.motion == "6d":
            dR = zyx_to_matrix(cfg.rotation_scale * params[3:6])
            R, q = gimbal_to_matrix(q0), q0
            for k in range(cfg.action_repeat):
                start = contact + k * delta
                R = dR @ R
                q_next = matrix_to_gimbal(R, near=q)
                segments.append(Segment(Phase.PUSH, np.r_[start, q], np.r_[start + delta, q_next], cfg.push_duration))
                q = q_next
        else:  # translation only: the original executor's arithmetic, term for term
            for k in range(cfg.action_repeat):
                start = contact + k * delta
                segments.append(Segment(Phase.PUSH, np.r_[start, q0], np.r_[start + delta, q0], cfg.push_duration))
        segments.append(self.retreat(segments[-1].end, n))
        return PrimitivePlan(precontact, tuple(segments))


class PokePrimitive(Primitive):
    """A short, fast strike along the inward normal of a side face (HACMan++'s Poke).

    params = [strength]: strike depth poke_distance * (1 + 0.5 a) past the surface, in poke_duration.
    Valid only where the surface faces sideways (|n_z| < poke_max_normal_z): the down-pointing
    fingers strike with their narrow side, as the push approaches.
    """

    name = "poke"

    @property
    def param_dim(self) -> int:
        return param_dim(self.name)

    @property
    def max_segments(self) -> int:
        return 3

    def is_valid(self, points_n3: np.ndarray, normals_n3: np.ndarray) -> np.ndarray:
        return np.abs(np.asarray(normals_n3, float)[:, 2]) < self.config.poke_max_normal_z

    def plan(self, contact_W: np.ndarray, normal_W: np.ndarray, params: np.ndarray) -> PrimitivePlan:
        cfg = self.config
        contact, n = np.asarray(contact_W, float), np.asarray(normal_W, float)
        q0 = self.aligned_joints(n)
        depth = cfg.poke_distance * (1.0 + 0.5 * float(params[0]))
        precontact = np.r_[contact + cfg.precontact_offset * n, q0]
        at_contact = np.r_[contact, q0]
        segments = [Segment(Phase.APPROACH, precontact, at_contact, cfg.approach_duration),
                    Segment(Phase.PUSH, at_contact, np.r_[contact - depth * n, q0], cfg.poke_duration)]
        segments.append(self.retreat(segments[-1].end, n))
        return PrimitivePlan(precontact, tuple(segments))


PRIMITIVES: dict[str, type[Primitive]] = {"push": PushPrimitive, "poke": PokePrimitive}


def make_library(config: PrimitiveConfig) -> list[Primitive]:
    """The primitives named in `config.primitives`, in order (the order of the policy's heads)."""
    if config.contact not in CONTACT_MODES:
        raise ValueError(f"unknown contact mode {config.contact!r}; choose one of {CONTACT_MODES}")
    if config.motion not in MOTION_MODES:
        raise ValueError(f"unknown motion mode {config.motion!r}; choose one of {MOTION_MODES}")
    names = list(config.primitives)
    unknown = [n for n in names if n not in PRIMITIVES]
    if not names or unknown or len(set(names)) != len(names):
        raise ValueError(f"primitives must be distinct names from {sorted(PRIMITIVES)}, got {names}")
    return [PRIMITIVES[n](config) for n in names]


def configure(config: PrimitiveConfig, layout: ActionLayout) -> PrimitiveConfig:
    """The executor config that runs actions of `layout` (its primitives and push options)."""
    return dc.replace(config, primitives=layout.primitives, contact=layout.contact, motion=layout.motion)



def primitive_valid(library: list[Primitive], obs: dict) -> np.ndarray:
    """(N, P) float: each primitive's precondition at each valid object point, 0 elsewhere; the
    observation's `primitive_valid` for libraries of more than one (the critic map's argmax mask)."""
    obj = (np.asarray(obs["valid"]) > 0.5) & (np.asarray(obs["object_mask"]) > 0.5)
    return np.stack([p.is_valid(obs["points"], obs["normals"]) & obj for p in library], 1).astype(np.float32)
