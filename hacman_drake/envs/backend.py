"""The engine behind the env: what a physics backend (Drake, the MuJoCo twin) must provide.

The env owns the task (goals, flow, reward, termination); a backend owns the world (physics,
cameras, the primitive). Both backends run the project's own perception code on their images.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from hacman_drake.control.primitive import PrimitiveCommand
from hacman_drake.station.sim_driver import PrimitiveOutcome


class Backend(Protocol):
    # Wall-clock accounting: physics, rendering, perception (s), steps, sim_seconds.
    timing: dict

    def load_object(self, spec) -> None:
        """Make `spec` (an objects.dataset.ObjectSpec) the object in the world; cached per object."""

    def reset(self, X_WO: np.ndarray, sampling_seed: int) -> None:
        """Object at X_WO (4x4) at rest, gripper home, let it settle; seed the point sampling."""

    def execute(self, command: PrimitiveCommand) -> PrimitiveOutcome:
        """Run one contact-then-push primitive to completion. Raises SimulationError on bad physics."""

    def observe(self) -> dict[str, np.ndarray]:
        """points, normals (N,3), object_mask, valid (N,), from the simulated cameras."""

    def object_pose(self) -> np.ndarray:
        """Ground-truth X_WO (4x4)."""

    def render_rgb(self) -> np.ndarray | None:
        """An RGB picture of the scene, or None."""
