"""The engine behind the env: one `TaskWorld` per object (Drake or the MuJoCo twin), cached.

The env owns the task (goals, flow, reward, termination, through task/); a backend owns the
worlds: it builds one per object on first use, resets it with the one `reset_episode`, runs
primitives with the one engine-neutral driver and times where the env's wall clock goes.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from hacman_drake.control.driver import PrimitiveOutcome, run_primitive
from hacman_drake.control.primitive import PrimitiveCommand
from hacman_drake.perception.observation import Observation
from hacman_drake.task.world import TaskWorld, reset_episode


def zero_timing() -> dict:
    """Wall-clock accounting: physics, rendering, perception (s), steps, sim_seconds."""
    return {"physics": 0.0, "rendering": 0.0, "perception": 0.0, "steps": 0, "sim_seconds": 0.0}


class WorldBackend:
    """Worlds cached by object name (and scene-object names, with clutter); `make_world(spec, scene)`
    builds one for a target spec (an objects.dataset.ObjectSpec) and a tuple of scene-object specs."""

    def __init__(self, make_world: Callable[[object, tuple], TaskWorld], home: np.ndarray, reset_settle: float):
        self._make_world = make_world
        self._home = np.asarray(home, float)
        self._reset_settle = reset_settle
        self._worlds: dict[str | tuple, TaskWorld] = {}
        self.world: TaskWorld | None = None
        self.timing = zero_timing()

    def load_object(self, spec, scene: tuple = ()) -> None:
        """Make `spec` the object in the world, with the scene objects `scene` beside it (clutter);
        built once per combination per process."""
        key = spec.name if not scene else (spec.name, *(s.name for s in scene))
        if key not in self._worlds:
            self._worlds[key] = self._make_world(spec, tuple(scene))
        self.world = self._worlds[key]

    def reset(self, X_WO: np.ndarray, sampling_seed: int, scene_poses: list | tuple = (), settle_max: float = 0.0) -> None:
        """Object at X_WO (scene objects at `scene_poses`) at rest, gripper home, let it settle
        (with clutter: until still, up to `settle_max`); seed the point sampling."""
        reset_episode(self.world, X_WO, sampling_seed, self._home, self._reset_settle, scene_poses, settle_max)

    def execute(self, command: PrimitiveCommand) -> PrimitiveOutcome:
        """Run one contact-then-push primitive to completion. Raises SimulationError on bad physics."""
        t0 = time.perf_counter()
        try:
            outcome = run_primitive(self.world, command)
        finally:
            self.timing["physics"] += time.perf_counter() - t0
            self.timing["steps"] += 1
        self.timing["sim_seconds"] += outcome.sim_seconds
        return outcome

    def place_gripper(self, pose6: np.ndarray) -> None:
        """Teleport the gripper to pose6 at rest and have the idle executor hold it there (the
        delta action mode's start above the object)."""
        self.world.set_gripper(np.asarray(pose6, float))
        self.world.executor.hold(self.world.executor_context(), pose6)
        self.world.initialize()

    def gripper_pose(self) -> np.ndarray:
        """The gripper's pose now (x y z roll pitch yaw)."""
        return self.world.gripper_pose()

    def observe(self) -> Observation:
        return self.world.observe(self.timing)

    def object_pose(self) -> np.ndarray:
        return self.world.object_pose()

    def set_object_pose(self, X_WO: np.ndarray) -> None:
        self.world.set_object_pose(X_WO)

    def scene_object_poses(self) -> list[np.ndarray]:
        return self.world.scene_object_poses()

    def render_rgb(self) -> np.ndarray | None:
        """An RGB picture of the scene, or None."""
        return self.world.render_rgb()
