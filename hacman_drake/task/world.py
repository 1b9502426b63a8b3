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

    def set_scene_object_poses(self, poses: list[np.ndarray]) -> None:
        """Teleport the scene objects (clutter, in the world's order) to `poses`, at rest."""

    def scene_object_poses(self) -> list[np.ndarray]:
        """Ground-truth poses (4x4) of the scene objects; empty without clutter."""

    def initialize(self) -> None:
        """Make the engine consistent after state was set by hand (before simulating)."""

    def observe(self, timing: dict | None = None) -> Observation:
        """The observation at the current state; adds `rendering`/`perception` seconds to `timing`."""


def on_table(p_W: np.ndarray) -> bool:
    """Above the table top (z = 0): a body that fell off it is out of the scene for good."""
    return bool(p_W[2] > -0.05)


# With clutter, the reset goes on settling in steps of this many simulated seconds until all is still.
SETTLE_CHECK_PERIOD = 0.05


def reset_episode(world: TaskWorld, X_WO: np.ndarray, sampling_seed: int, home: np.ndarray, settle: float,
                  scene_poses: list[np.ndarray] | tuple = (), settle_max: float = 0.0) -> None:
    """Object at X_WO and scene objects at `scene_poses`, at rest, gripper home, sampling seeded;
    simulate `settle` seconds. With scene objects, go on until the target and the clutter on the
    table are still (the driver's rule), up to `settle_max` simulated seconds in all: a lying
    cylinder placed at its drop-test pose may rock or roll a while at the 10 ms step."""
    world.restore_initial()
    world.set_sampling_seed(sampling_seed)
    world.set_object_pose(X_WO)
    if len(scene_poses):
        world.set_scene_object_poses(list(scene_poses))
    world.set_gripper(np.asarray(home, float))
    world.initialize()
    world.advance_to(settle)
    if len(scene_poses):
        while world.time + 1e-9 < settle_max and not world.object_is_still():
            world.advance_to(min(world.time + SETTLE_CHECK_PERIOD, settle_max))
