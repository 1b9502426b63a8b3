"""Where scene objects (clutter) wait while they are not in the bin.

A world is built with its scene objects here (the default state of the Drake station and of the
MuJoCo twin alike) and an episode reset moves them into the bin; a registration goal cloud of the
target alone is recorded with them here. Off the table, out of every camera's depth range and
workspace crop, and apart from each other.
"""

from __future__ import annotations

import numpy as np

PARKING_XYZ = np.array([3.0, 3.0, 0.5])
PARKING_SPACING = 0.3


def parking_pose(i: int) -> np.ndarray:
    """The 4x4 pose scene object `i` waits at."""
    X = np.eye(4)
    X[:3, 3] = PARKING_XYZ + np.array([PARKING_SPACING * i, 0.0, 0.0])
    return X
