"""Shared helpers for the object-set tests (imported by name: tests/ has no packages)."""

from __future__ import annotations

import numpy as np

from hacman_drake.poses import quat_to_matrix


def cube_face_up(q: np.ndarray, tol: float = 1e-3) -> tuple[int, int] | None:
    """(body axis, sign) pointing up if the cube rests on a face, else None."""
    up = quat_to_matrix(q)[2, :]  # world z in body coordinates
    k = int(np.argmax(np.abs(up)))
    return (k, int(np.sign(up[k]))) if abs(up[k]) > 1 - tol else None


