"""The baselines' action modes and state observation (paper App. B), for every env.

  point    HACMan: {"point": object point index, "motion": [-1,1]^D (+ "primitive")} (envs/spaces.py:
           D and the primitive follow the action layout, spaces.ActionLayout: App. C options, poke)
  regress  Regress Contact Location: {"location": [-1,1]^3, "motion": [-1,1]^D}; the location is
           scaled into the object's bounding box (0 = its centre, +-1 = its faces along each axis)
           and approached from the top, from a height of the box's longest side
  delta    No Contact Location: {"motion": [-1,1]^D}, the gripper pushes from where it is; it starts
           each episode above the object (the box's longest side above its centre) and the reward
           adds -lambda_dist (d_min - 5 cm) when the gripper is farther than 5 cm from the object

The bounding box is the axis-aligned box of the observed object points in the world frame (what
a real setup sees too). Written once here; the Drake env, its MuJoCo twin and the toy call it.
Regress takes the push's App. C options too (D = 6 with motion="6d": the paper's "6D motion for
Regress Contact Location"; and contact="6d"); delta takes none; neither has a point to offset or
more than one primitive.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from hacman_drake.envs.spaces import ActionLayout, InvalidActionError, validate_action, validate_primitive

ACTION_MODES = ("point", "regress", "delta")
EE_DISTANCE_FREE = 0.05  # the paper's 5 cm within which the distance term is zero
POSE_DIM = 7  # position + quaternion (w, x, y, z)


def check_action_mode(mode: str) -> None:
    if mode not in ACTION_MODES:
        raise ValueError(f"unknown action_mode {mode!r}; choose one of {ACTION_MODES}")


def check_layout(mode: str, layout: ActionLayout) -> None:
    """The App. C options a baseline's action mode can take (ValueError otherwise)."""
    if mode == "point":
        return
    if layout.primitives != ("push",) or layout.contact_offset:
        raise ValueError(f"action_mode={mode} pushes without a chosen point: it takes one primitive (push) and no "
                         "contact_offset")
    if mode == "delta" and layout.contact != "point":
        raise ValueError("action_mode=delta has no contact to orient: contact=6d needs action_mode point or regress")
    if mode == "delta" and layout.motion != "3d":  # each delta plan starts from the fingers-down orientation
        raise ValueError("action_mode=delta takes motion=3d only (6-D motion is built for point and regress)")


def mode_action_space(mode: str, point_space: gym.spaces.Dict, layout: ActionLayout | None = None) -> gym.spaces.Dict:
    """The env's action space for `mode` (`point_space` is HACMan's; a baseline's motion is the push's
    parameters of `layout`)."""
    layout = layout or ActionLayout()
    box = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    motion = gym.spaces.Box(-1.0, 1.0, (layout.param_dims[0],), np.float32)
    if mode == "regress":
        return gym.spaces.Dict({"location": box, "motion": motion})
    if mode == "delta":
        return gym.spaces.Dict({"motion": motion})
    return point_space


def _unit_vector(action: dict, key: str, width: int = 3) -> np.ndarray:
    if not isinstance(action, dict) or key not in action:
        raise InvalidActionError(f"action must be a dict with {key!r}, got {action!r}")
    raw = np.asarray(action[key])
    if raw.dtype.kind not in "iuf":
        raise InvalidActionError(f"action[{key!r}] must be real numbers, got {action[key]!r}")
    v = raw.astype(np.float64).reshape(-1)
    if v.shape != (width,) or not np.all(np.isfinite(v)) or np.any(np.abs(v) > 1.0 + 1e-6):
        raise InvalidActionError(f"action[{key!r}] must be {width} finite numbers in [-1, 1], got {v}")
    return np.clip(v, -1.0, 1.0)


def validate_regress(action: dict, width: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """(location, motion) of a regress action, or InvalidActionError."""
    return _unit_vector(action, "location"), _unit_vector(action, "motion", width)


def validate_delta(action: dict, width: int = 3) -> np.ndarray:
    return _unit_vector(action, "motion", width)


def object_bbox(points_n3: np.ndarray, object_mask_n: np.ndarray, valid_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(centre, half extents) of the observed object points' axis-aligned box; InvalidActionError when none."""
    sel = (np.asarray(object_mask_n) > 0.5) & (np.asarray(valid_n) > 0.5)
    if not sel.any():
        raise InvalidActionError("no object points observed: the bounding box is undefined")
    pts = np.asarray(points_n3, float)[sel]
    lo, hi = pts.min(0), pts.max(0)
    return 0.5 * (lo + hi), 0.5 * (hi - lo)


def regress_contact(location: np.ndarray, centre: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(contact point, approach normal, pre-contact offset): the location scaled into the box,
    approached straight down from the box's longest side above it (App. B)."""
    contact = np.asarray(centre, float) + np.clip(location, -1.0, 1.0) * np.asarray(half, float)
    return contact, np.array([0.0, 0.0, 1.0]), float(2.0 * np.max(half))


def delta_start(centre: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Delta mode's gripper start (x y z roll pitch yaw): above the box centre by its longest side."""
    c = np.asarray(centre, float)
    return np.array([c[0], c[1], c[2] + 2.0 * float(np.max(half)), 0.0, 0.0, 0.0])


def ee_distance_term(p_WE: np.ndarray, points_n3: np.ndarray, object_mask_n: np.ndarray, valid_n: np.ndarray,
                     weight: float) -> float:
    """-lambda (d_min - 5 cm) when the gripper is over 5 cm from the nearest object point, else 0."""
    sel = (np.asarray(object_mask_n) > 0.5) & (np.asarray(valid_n) > 0.5)
    if weight == 0.0 or not sel.any():
        return 0.0
    d_min = float(np.linalg.norm(np.asarray(points_n3, float)[sel] - np.asarray(p_WE, float)[:3], axis=1).min())
    return -weight * max(d_min - EE_DISTANCE_FREE, 0.0)


def command_for(mode: str, action: dict, obs: dict, command_id: int, layout: ActionLayout | None = None):
    """The executor's PrimitiveCommand of an action in `mode` on observation `obs` (InvalidActionError
    if bad): what the env's step and the closed-loop policy system both send. In point mode: the
    chosen point (+ its contact offset, scaled to the observed object's half-extent), its normal,
    the primitive and its parameters."""
    from hacman_drake.control.primitive import PrimitiveCommand  # Drake: only where commands are made

    layout = layout or ActionLayout()
    if mode == "regress":
        location, motion = validate_regress(action, layout.param_dims[0])
        centre, half = object_bbox(obs["points"], obs["object_mask"], obs["valid"])
        contact, normal, offset = regress_contact(location, centre, half)
        return PrimitiveCommand(command_id, contact, normal, motion, precontact_offset=offset)
    if mode == "delta":
        return PrimitiveCommand(command_id, np.zeros(3), np.array([0.0, 0.0, 1.0]),
                                validate_delta(action, layout.param_dims[0]), delta=True)
    idx, motion = validate_action(action, obs, layout)
    k = validate_primitive(action, layout)
    params, offset = layout.split(motion, k)
    contact = np.asarray(obs["points"][idx]).astype(float)
    if layout.contact_offset:
        contact = contact + offset * object_bbox(obs["points"], obs["object_mask"], obs["valid"])[1]
    return PrimitiveCommand(command_id, contact, np.asarray(obs["normals"][idx]).astype(float), params, primitive=k)


def pose7(X: np.ndarray) -> np.ndarray:
    """Position and unit quaternion (w, x, y, z; w >= 0) of a 4x4 pose."""
    from hacman_drake.poses import matrix_to_quat

    q = np.asarray(matrix_to_quat(np.asarray(X)[:3, :3]), float)
    q = -q if q[0] < 0 else q
    return np.r_[np.asarray(X)[:3, 3], q]


def state_dim(action_mode: str) -> int:
    """Object pose + goal pose (+ gripper pose in delta mode), 7 numbers each."""
    return POSE_DIM * (3 if action_mode == "delta" else 2)


def state_vector(X_WO: np.ndarray, X_WG: np.ndarray, X_WE: np.ndarray | None = None) -> np.ndarray:
    """The state baselines' input (App. B): the poses as 7-vectors, concatenated (float32)."""
    parts = [pose7(X_WO), pose7(X_WG)] + ([] if X_WE is None else [pose7(X_WE)])
    return np.concatenate(parts).astype(np.float32)


def state_space(action_mode: str) -> gym.spaces.Box:
    return gym.spaces.Box(-10.0, 10.0, (state_dim(action_mode),), np.float32)


def pose6_to_matrix(pose6: np.ndarray) -> np.ndarray:
    """4x4 of a gripper pose (x y z roll pitch yaw)."""
    from hacman_drake.poses import rpy_to_matrix

    X = np.eye(4)
    X[:3, :3] = rpy_to_matrix(np.asarray(pose6, float)[3:6])
    X[:3, 3] = np.asarray(pose6, float)[:3]
    return X
