"""When does a pushed box tip over instead of sliding? A quasi-static reference, and the controlled push.

A box of base width `b` (along the push) rests on the table (friction mu_g); the finger pushes
its rear face horizontally at height h (the finger's bottom edge: once the box starts to turn
about its leading bottom edge, the rear face leaves the finger everywhere but there). Moments
about the leading bottom edge and the no-slip condition of that edge give, quasi-statically:

* finger friction absent (or not yet built up: the gripper is compliant in z, so the finger's
  vertical friction grows only as the rear face lifts it): tipping starts when N h >= m g b / 2
  with N <= mu_g m g, i.e. **h > b / (2 mu_g)**;
* finger sliding *down* the face at mu_f (the rear face rises while the finger moves level):
  N h - mu_f N b >= m g b / 2 with N (1 - mu_g mu_f) <= mu_g m g, i.e.
  **h > b (1 / (2 mu_g) + mu_f / 2)**;
* finger sliding *up* the face at mu_f (a push with an upward motion component, the finger
  rising faster than the face): N h + mu_f N b >= m g b / 2 with N (1 + mu_g mu_f) <= mu_g m g,
  i.e. **h > b (1 / (2 mu_g) - mu_f / 2)**.

For the scenario's 6 cm cube (mu_g = 0.5 cube-table, mu_f = 0.545 cube-finger, Drake's
combined coefficients) these are 6.0 cm (the top edge: a level push never tips it), 7.6 cm and
4.4 cm. `controlled_push` runs the project's primitive at a given contact height in either
engine's backend, slowly (quasi-static) and with a stiff wrist so the finger stays upright
(the policy's soft wrist pitches the finger ~5 deg and moves the contact to the cube's top edge).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np

from hacman_drake.control.primitive import PrimitiveCommand, PrimitiveConfig
from hacman_drake.poses import turn_over_deg as tilt_deg
from hacman_drake.scenario import Scenario
from hacman_drake.twin.mjcf import combined_friction


@dc.dataclass(frozen=True)
class TipThresholds:
    """Contact heights (m above the table) above which a quasi-static push tips the box."""

    level_push: float  # finger friction not engaged: b / (2 mu_g)
    finger_sliding_down: float  # b (1/(2 mu_g) + mu_f/2)
    finger_sliding_up: float  # b (1/(2 mu_g) - mu_f/2)


def tip_thresholds(base: float, mu_ground: float, mu_finger: float) -> TipThresholds:
    if mu_ground <= 0:
        raise ValueError("a frictionless table never tips a box pushed at any height below its top")
    return TipThresholds(base / (2 * mu_ground), base * (1 / (2 * mu_ground) + mu_finger / 2),
                         base * (1 / (2 * mu_ground) - mu_finger / 2))


def scenario_frictions(scenario: Scenario, object_sdf: str | None = None) -> tuple[float, float]:
    """(object-table, object-finger) friction as both engines combine them, read from the SDF files."""
    from hacman_drake.twin.scene import scene_from_scenario

    scene = scene_from_scenario(scenario, object_sdf=object_sdf)

    def mu(geoms, name=None):
        return [g.contact.mu_dynamic for g in geoms if g.collision and (name is None or g.name == name)][0]

    obj = mu(scene.object.links[0].geoms)
    table = mu([g for link in scene.table.links for g in link.geoms])
    finger = mu([g for link in scene.gripper.links for g in link.geoms], "fingers")
    return combined_friction(obj, table), combined_friction(obj, finger)


def quasi_static_setup(scenario: Scenario | None = None, wrist_kp: float = 2500.0,
                       push_duration: float = 0.4) -> tuple[Scenario, PrimitiveConfig]:
    """The scenario with a stiff wrist (the finger stays upright) and a slow primitive (2 cm in 0.4 s)."""
    sc = dc.replace(scenario or Scenario())
    sc.gripper_gains = dc.replace(sc.gripper_gains, kp_rotation=wrist_kp, kd_rotation=2.0 * np.sqrt(wrist_kp))
    return sc, PrimitiveConfig(push_duration=push_duration, approach_duration=push_duration)


@dc.dataclass
class PushResult:
    executed: bool
    peak_tilt_deg: float  # during the primitive, sampled every control period
    final_tilt_deg: float
    moved_m: np.ndarray  # object displacement
    # How far the object's leading bottom edge (-x) went below its height at rest while the finger
    # was on the object: the sink of a compliant object's edge into the table.
    edge_sink_m: float = 0.0


def _push_from_rest(backend, half_size: float, command: PrimitiveCommand) -> PushResult:
    """The object at rest at the origin on its base, then `command`, sampled every control period."""
    X0 = np.eye(4)
    X0[2, 3] = half_size
    backend.reset(X0, 0)
    X0 = backend.object_pose()
    world = backend.world
    period = world.executor.config.update_period
    advance, peak, low = world.advance_to, [0.0], [np.inf]
    edge_B = np.array([-half_size, 0.0, -half_size])
    edge_z0 = (X0[:3, :3] @ edge_B + X0[:3, 3])[2]

    def stepping(t: float) -> None:
        while world.time < t - 1e-9:
            advance(min(t, world.time + period))
            X = world.object_pose()
            peak[0] = max(peak[0], tilt_deg(X0[:3, :3], X[:3, :3]))
            if world.gripper_collides():
                low[0] = min(low[0], (X[:3, :3] @ edge_B + X[:3, 3])[2])

    world.advance_to = stepping
    try:
        out = backend.execute(command)
    finally:
        del world.advance_to
    X = backend.object_pose()
    sink = max(0.0, edge_z0 - low[0]) if np.isfinite(low[0]) else 0.0
    return PushResult(out.executed, peak[0], tilt_deg(X0[:3, :3], X[:3, :3]), X[:3, 3] - X0[:3, 3], sink)


def controlled_push(backend, half_size: float, height: float, motion, gap: float = 0.01) -> PushResult:
    """The object at rest at the origin on its base; the primitive aimed at its rear (-x) face at
    `height`, `gap` outside it so the approach ends with the finger touching (no shove), then the
    motion. `backend`: a Drake or twin WorldBackend with the object loaded."""
    return _push_from_rest(backend, half_size, PrimitiveCommand(
        1, np.array([-half_size - gap, 0.0, height]), np.array([-1.0, 0.0, 0.0]), np.asarray(motion, float)))


def top_face_drag(backend, half_size: float, inset: float, motion_z: float) -> PushResult:
    """The finger presses on the top face `inset` from its leading (-x) edge and drags toward -x
    while pressing down (motion (-1, 0, motion_z)): the policy's commonest turn-over push. It tilts
    the object about its leading bottom edge to about 30 deg when the finger leaves; whether the
    object then falls over or back is the marginal event the engines disagree on."""
    return _push_from_rest(backend, half_size, PrimitiveCommand(
        1, np.array([-half_size + inset, 0.0, 2.0 * half_size]), np.array([0.0, 0.0, 1.0]),
        np.array([-1.0, 0.0, float(motion_z)])))
