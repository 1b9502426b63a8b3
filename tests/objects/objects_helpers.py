"""Shared helpers for the object-set tests (imported by name: tests/ has no packages)."""

from __future__ import annotations

import numpy as np


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def cube_face_up(q: np.ndarray, tol: float = 1e-3) -> tuple[int, int] | None:
    """(body axis, sign) pointing up if the cube rests on a face, else None."""
    up = quat_to_matrix(q)[2, :]  # world z in body coordinates
    k = int(np.argmax(np.abs(up)))
    return (k, int(np.sign(up[k]))) if abs(up[k]) > 1 - tol else None


