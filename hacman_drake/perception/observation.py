"""The observation: a fixed-size point set with per-point normals, masks and (once known) goal flow.

One typed value travels between the Drake systems (observer -> goal flow -> policy); the gym env
hands it out as a plain dict of arrays (`as_dict`), the format learners and policies consume.
Shapes: N points; object points fill the first `num_object_points` slots, then background.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np

OBS_KEYS = ("points", "normals", "flow", "object_mask", "valid")


@dc.dataclass
class Observation:
    points_n3: np.ndarray  # float32, world frame, zero where padding
    normals_n3: np.ndarray  # float32, outward unit normals on object points, zero elsewhere
    object_mask_n: np.ndarray  # float32 1/0
    valid_n: np.ndarray  # float32 1/0 (0 = padding)
    flow_n3: np.ndarray | None = None  # goal flow per point (object points), None until computed

    @classmethod
    def empty(cls, n: int = 0) -> "Observation":
        z3, z = np.zeros((n, 3), np.float32), np.zeros(n, np.float32)
        return cls(z3, z3.copy(), z, z.copy())

    @classmethod
    def from_dict(cls, d: dict) -> "Observation":
        flow = d.get("flow")
        return cls(d["points"], d["normals"], d["object_mask"], d["valid"], None if flow is None else flow)

    def as_dict(self) -> dict[str, np.ndarray]:
        out = {"points": self.points_n3, "normals": self.normals_n3, "object_mask": self.object_mask_n,
               "valid": self.valid_n}
        if self.flow_n3 is not None:
            out["flow"] = self.flow_n3
        return out

    def copy(self) -> "Observation":
        arrays = (getattr(self, f.name) for f in dc.fields(self))  # dc.astuple would deep-copy first
        return Observation(*(None if a is None else a.copy() for a in arrays))

    def with_flow(self, flow_n3: np.ndarray) -> "Observation":
        return dc.replace(self, flow_n3=flow_n3)

    @property
    def object_points_mask(self) -> np.ndarray:
        """Valid object points (the candidates a policy may choose)."""
        return (self.object_mask_n > 0.5) & (self.valid_n > 0.5)

    def object_points(self) -> np.ndarray:
        return self.points_n3[self.object_points_mask]

    @property
    def num_object_points(self) -> int:
        return int((self.object_mask_n > 0.5).sum())
