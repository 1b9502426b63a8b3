"""Pose conversions and pose errors, written once (quaternions are w, x, y, z; rpy is roll-pitch-yaw, ZYX).

Pure numpy, so the MuJoCo twin, the object pipeline and the tests share them without Drake.
"""

from __future__ import annotations

import numpy as np


def _axis_rotations(x: float, y: float, z: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rx(x), Ry(y), Rz(z): the elementary rotations both Euler conventions below compose."""
    cx, sx, cy, sy, cz, sz = np.cos(x), np.sin(x), np.cos(y), np.sin(y), np.cos(z), np.sin(z)
    return (np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]]), np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]]),
            np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]]))


def rpy_to_matrix(rpy: np.ndarray) -> np.ndarray:
    """SDFormat's fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    Rx, Ry, Rz = _axis_rotations(*rpy)
    return Rz @ Ry @ Rx


def matrix_to_rpy(R: np.ndarray) -> np.ndarray:
    pitch = np.arcsin(-np.clip(R[2, 0], -1.0, 1.0))
    if abs(np.cos(pitch)) < 1e-9:  # gimbal lock: put everything in yaw
        return np.array([0.0, pitch, np.arctan2(-R[0, 1], R[1, 1])])
    return np.array([np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])])


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """Rotation matrix -> unit quaternion (w, x, y, z), w >= 0."""
    m = np.asarray(R, float)
    t = np.trace(m)
    if t > 0:
        s = 2.0 * np.sqrt(t + 1.0)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = np.zeros(4)
        q[0] = (m[k, j] - m[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (m[j, i] + m[i, j]) / s
        q[1 + k] = (m[k, i] + m[i, k]) / s
    q = np.asarray(q, float)
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def pose_error(X_a: np.ndarray, X_b: np.ndarray) -> tuple[float, float]:
    """(translation distance in m, rotation angle in degrees) between two 4x4 poses."""
    dR = X_a[:3, :3].T @ X_b[:3, :3]
    angle = np.degrees(np.arccos(np.clip((np.trace(dR) - 1.0) / 2.0, -1.0, 1.0)))
    return float(np.linalg.norm(X_a[:3, 3] - X_b[:3, 3])), float(angle)


GOAL_TURN_DEG = 45.0  # a goal this far turned over from the start needs at least one tip or flip


def turn_over_deg(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """How far an object turned over from orientation R_a to R_b, in degrees: the angle between the
    world's up direction seen in the object's frame before and after. A spin about the vertical
    counts 0 whatever face the object rests on; a tip onto a neighbouring face of a cube is 90."""
    up_a, up_b = np.asarray(R_a)[2, :], np.asarray(R_b)[2, :]
    return float(np.degrees(np.arccos(np.clip(up_a @ up_b, -1.0, 1.0))))


def zyx_to_matrix(zyx: np.ndarray) -> np.ndarray:
    """ZYX Euler angles (z, y, x), as the paper's 6-D contact and motion: R = Rz(z) Ry(y) Rx(x)."""
    z, y, x = zyx
    return rpy_to_matrix(np.array([x, y, z]))


def _wrap_near(angle: float, near: float) -> float:
    """`angle` shifted by a multiple of 2 pi to lie within pi of `near` (joint continuity)."""
    return float(near + (angle - near + np.pi) % (2 * np.pi) - np.pi)


def gimbal_to_matrix(q: np.ndarray) -> np.ndarray:
    """The gripper's serial roll-pitch-yaw joints (x, then the new y, then the new z): R = Rx(a) Ry(b) Rz(c)."""
    Rx, Ry, Rz = _axis_rotations(*q)
    return Rx @ Ry @ Rz


def matrix_to_gimbal(R: np.ndarray, near: np.ndarray | None = None) -> np.ndarray:
    """Joint angles (a, b, c) with Rx(a) Ry(b) Rz(c) = R; a and c unwrapped to lie within pi of
    `near` (the previous waypoint's joints), so interpolating joint targets never spins the hand."""
    R = np.asarray(R, float)
    b = float(np.arcsin(np.clip(R[0, 2], -1.0, 1.0)))
    if abs(np.cos(b)) < 1e-9:  # gimbal lock (hand z along world x): keep a, put the rest in c
        a = 0.0 if near is None else float(near[0])
        Ra = gimbal_to_matrix(np.array([a, b, 0.0]))
        Rc = Ra.T @ R
        c = float(np.arctan2(Rc[1, 0], Rc[0, 0]))
    else:
        a = float(np.arctan2(-R[1, 2], R[2, 2]))
        c = float(np.arctan2(-R[0, 1], R[0, 0]))
    if near is not None:
        a, c = _wrap_near(a, float(near[0])), _wrap_near(c, float(near[2]))
    return np.array([a, b, c])
