"""The engine-neutral primitive driver: runs one PrimitiveExecutor command to completion in a world.

The executor is a state machine that only writes the gripper's desired state. In simulation the
pre-contact and home moves are "teleports" the driver performs (the paper sets the gripper pose
directly and skips an action whose pre-contact pose collides), and the driver ends the settle
phase early once the object is still. This loop is written once, against the small `World`
protocol; the Drake task world (task/drake_world.py) and the MuJoCo twin (twin/world.py)
implement that protocol, so both engines run the very same hand-shake, timing and skip rule.
"""

from __future__ import annotations

import dataclasses as dc
from typing import Protocol

import numpy as np
from pydrake.systems.framework import Context

from hacman_drake.control.primitive import Phase, PrimitiveCommand, PrimitiveExecutor


class SimulationError(RuntimeError):
    """The physics produced a non-finite state; the step is recorded as failed."""


@dc.dataclass
class PrimitiveOutcome:
    executed: bool
    reason: str
    sim_seconds: float


class World(Protocol):
    """What the driver needs of an engine: one executor, its context, time, and three sim privileges."""

    executor: PrimitiveExecutor

    @property
    def time(self) -> float:
        """Simulated seconds now."""

    def executor_context(self) -> Context:
        """The executor's mutable context, at the world's current time."""

    def command(self, command: PrimitiveCommand | None) -> None:
        """Put `command` on the executor's `command` input."""

    def advance_to(self, t: float) -> None:
        """Simulate to time t (raises SimulationError on a non-finite state)."""

    def set_gripper(self, pose6: np.ndarray) -> None:
        """Teleport the gripper to pose6 (x y z roll pitch yaw), at rest."""

    def gripper_collides(self) -> bool:
        """True if any gripper collision geometry touches or penetrates another geometry."""

    def object_is_still(self) -> bool:
        """True if the object moves slower than the executor's settle thresholds."""

    def gripper_pose(self) -> np.ndarray:
        """The gripper's pose now (x y z roll pitch yaw)."""


def run_primitive(world: World, command: PrimitiveCommand, max_iterations: int = 1000) -> PrimitiveOutcome:
    """Feed `command`, let the executor latch it at its next tick, then drive it until idle."""
    ex = world.executor
    period = ex.config.update_period
    t_start = world.time
    if command.delta:  # from where the gripper is, not where it was told to be: no wind-up against contacts
        ex.hold(world.executor_context(), world.gripper_pose())
    world.command(command)
    world.advance_to(t_start + period * 1.0001)  # the executor latches the command
    ctx = world.executor_context()
    phase = ex.phase(ctx)
    status = ex.status(ctx)
    if command.delta and phase == Phase.PUSH:  # a delta motion has no pre-contact to answer
        return _drive(world, max_iterations, t_start)
    if phase == Phase.IDLE and status.command_id == int(command.command_id) and not status.executed:
        return PrimitiveOutcome(False, "primitive precondition not met", world.time - t_start)
    if phase != Phase.PRECONTACT_REQUEST:
        raise RuntimeError(f"executor did not take command {command.command_id} (phase {phase.name})")
    return drive_until_idle(world, max_iterations, t_start=t_start)


def drive_until_idle(world: World, max_iterations: int = 1000, t_start: float | None = None) -> PrimitiveOutcome:
    """The executor holds a command in PRECONTACT_REQUEST: teleport, run it, answer HOME_REQUEST.
    (A delta command, which has no pre-contact, is driven to idle as it is.)"""
    ex = world.executor
    period = ex.config.update_period
    t_start = world.time if t_start is None else t_start
    ctx = world.executor_context()
    if ex.running_delta(ctx):  # a delta motion (closed loop): nothing to teleport
        return _drive(world, max_iterations, t_start)
    world.set_gripper(ex.precontact_pose(ctx))
    if world.gripper_collides():
        world.set_gripper(ex.home)
        ex.acknowledge_precontact(ctx, reached=False)
        return PrimitiveOutcome(False, "pre-contact pose in collision", world.time - t_start)
    ex.acknowledge_precontact(ctx, reached=True)
    return _drive(world, max_iterations, t_start)


def _drive(world: World, max_iterations: int, t_start: float) -> PrimitiveOutcome:
    """Advance phase by phase until idle, answering HOME_REQUEST and ending a still settle early."""
    ex = world.executor
    period = ex.config.update_period
    for _ in range(max_iterations):
        ctx = world.executor_context()
        phase = ex.phase(ctx)
        if phase == Phase.IDLE:
            break
        if phase == Phase.HOME_REQUEST:
            world.set_gripper(ex.home)
            ex.acknowledge_home(ctx)
            continue
        if phase == Phase.SETTLE and world.object_is_still():
            ex.acknowledge_settled(ctx)
            continue
        t_next = max(ex.status(ctx).phase_end_time, world.time) + period * 1.0001
        if phase == Phase.SETTLE:  # check for rest every few control periods
            t_next = min(t_next, world.time + 5 * period)
        world.advance_to(t_next)
    else:
        raise RuntimeError("primitive did not finish: executor stuck")
    return PrimitiveOutcome(True, "executed", world.time - t_start)
