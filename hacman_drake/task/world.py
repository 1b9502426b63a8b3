"""The world an episode runs in, engine-neutral: what the task needs of Drake or the MuJoCo twin.

`TaskWorld` extends the primitive driver's `World` with the few things a reset and an
observation need. `reset_episode` is the one episode reset every driver uses: restore the saved
initial state, seed the point sampling, place the object at rest, gripper home, settle.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from hacman_drake.control.driver import World
from hacman_drake.perception.observation import Observation


class TaskWorld(World, Protocol):
    def restore_initial(self) -> None:
        """Back to the state saved when the world was built (time 0, executor idle)."""

    def set_sampling_seed(self, seed: int) -> None:
        """Seed of the observation's point sampling for this episode."""

    def set_object_pose(self, X_WO: np.ndarray) -> None:
        """Teleport the object to X_WO (4x4), at rest."""

    def object_pose(self) -> np.ndarray:
        """Ground-truth X_WO (4x4)."""

    def initialize(self) -> None:
        """Make the engine consistent after state was set by hand (before simulating)."""

    def observe(self, timing: dict | None = None) -> Observation:
        """The observation at the current state; adds `rendering`/`perception` seconds to `timing`."""


def reset_episode(world: TaskWorld, X_WO: np.ndarray, sampling_seed: int, home: np.ndarray, settle: float) -> None:
    """Object at X_WO at rest, gripper home, sampling seeded; simulate `settle` seconds."""
    world.restore_initial()
    world.set_sampling_seed(sampling_seed)
    world.set_object_pose(X_WO)
    world.set_gripper(np.asarray(home, float))
    world.initialize()
    world.advance_to(settle)
