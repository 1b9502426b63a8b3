"""What a policy returns: the env action and, for learned policies, the critic map behind it.

Every policy (learned, scripted, random) has one method, `decide(obs) -> Decision`, where `obs`
is the env's observation dict (points, normals, flow, object_mask, valid).
"""

from __future__ import annotations

import dataclasses as dc
from typing import Any, Protocol

import numpy as np


@dc.dataclass
class CriticMap:
    """The learner's view of one decision: the K points it saw, Q and motion per point, its choice.

    `chosen` indexes these K arrays (the learner's index); `chosen_env_index` is the same point in
    the env observation, which `observation` keeps (the one the decision was made on).
    """

    points_k3: np.ndarray
    object_mask_k: np.ndarray
    q_k: np.ndarray
    motion_k3: np.ndarray
    chosen: int
    chosen_env_index: int
    observation: dict[str, np.ndarray]
    # With a primitive library: each point's shown primitive (its best valid one) and the action
    # layout (envs/spaces.ActionLayout) that says how to read the motion and name the primitives.
    primitive_k: np.ndarray | None = None
    layout: Any = None

    @property
    def chosen_primitive(self) -> int:
        return 0 if self.primitive_k is None else int(self.primitive_k[self.chosen])

    @property
    def chosen_point(self) -> np.ndarray:
        return self.points_k3[self.chosen]

    @property
    def chosen_motion(self) -> np.ndarray:
        return self.motion_k3[self.chosen]


@dc.dataclass
class Decision:
    action: dict  # {"point": env index, "motion": (3,) in [-1, 1]}
    critic_map: CriticMap | None = None


class Policy(Protocol):
    def decide(self, obs: dict[str, np.ndarray]) -> Decision:
        """The action for this observation."""
