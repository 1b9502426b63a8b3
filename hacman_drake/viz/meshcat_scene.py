"""Meshcat staging for recordings: a camera that frames the bin and a translucent goal ghost.

Meshcat's default camera looks at the world origin from a few metres away, so the 40 cm bin is
a small thing in the middle of a recording; and the goal pose is otherwise invisible. Both are
set through Meshcat's own API, so they are part of `Meshcat.StaticHtml()` as well as the live view.
"""

from __future__ import annotations

import base64
import re

import numpy as np
from pydrake.geometry import Meshcat, Rgba, Role
from pydrake.math import RigidTransform

from hacman_drake.scenario import BinBounds

GHOST_PATH = "/goal_ghost"
GHOST_RGBA = Rgba(0.15, 0.85, 0.3, 0.35)
VIEW_DIRECTION = np.array([0.55, -0.85, 0.75])  # from the bin towards the camera: front right, above


def bin_view(bounds: BinBounds, fov_deg: float = 75.0, fill: float = 0.65) -> tuple[np.ndarray, np.ndarray]:
    """(camera position, target) in the world frame such that the bin's bounding sphere spans
    `fill` of Meshcat's vertical field of view (three.js default camera: 75 degrees)."""
    lo, hi = np.asarray(bounds.lower, float), np.asarray(bounds.upper, float)
    target = np.r_[(lo[:2] + hi[:2]) / 2, lo[2] + 0.25 * (hi[2] - lo[2])]  # the floor region, where objects sit
    radius = 0.5 * float(np.linalg.norm(hi - lo))
    distance = radius / np.tan(np.radians(fill * fov_deg / 2))
    direction = VIEW_DIRECTION / np.linalg.norm(VIEW_DIRECTION)
    return target + distance * direction, target


def frame_bin(meshcat: Meshcat, bounds: BinBounds) -> tuple[np.ndarray, np.ndarray]:
    """Point Meshcat's camera at the bin (see `bin_view`); returns (camera position, target)."""
    eye, target = bin_view(bounds)
    meshcat.SetCameraPose(eye, target)
    return eye, target


def set_goal_ghost(meshcat: Meshcat, station, X_WG: np.ndarray, rgba: Rgba = GHOST_RGBA) -> int:
    """Draw the station's object at the goal pose X_WG as a translucent copy under GHOST_PATH.

    The shapes are the object's illustration geometries as loaded (so a scaled object has a
    scaled ghost); returns how many were drawn.
    """
    inspector = station.scene_graph.model_inspector()
    frame = station.plant.GetBodyFrameIdOrThrow(station.object_body.index())
    meshcat.Delete(GHOST_PATH)
    n = 0
    for gid in inspector.GetGeometries(frame, Role.kIllustration):
        path = f"{GHOST_PATH}/g{n}"
        meshcat.SetObject(path, inspector.GetShape(gid), rgba)
        meshcat.SetTransform(path, inspector.GetPoseInFrame(gid))
        n += 1
    meshcat.SetTransform(GHOST_PATH, RigidTransform(np.asarray(X_WG, float)))
    return n


def static_html_commands(html: str) -> list[dict]:
    """The commands a `Meshcat.StaticHtml()` page replays (set_object, set_transform,
    set_property, set_target, ...), decoded; for checking a recording without a browser."""
    blobs = re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html)
    return [_unpack(base64.b64decode(b), 0)[0] for b in blobs]


def _unpack(b: bytes, i: int):
    """(value, next index) of the msgpack value at b[i]: the subset Meshcat writes."""
    t = b[i]
    if t <= 0x7F:
        return t, i + 1
    if t >= 0xE0:
        return t - 0x100, i + 1
    if 0x80 <= t <= 0x8F or t in (0xDE, 0xDF):
        n, i = (t & 0x0F, i + 1) if t <= 0x8F else _length(b, i, 2 if t == 0xDE else 4)
        out = {}
        for _ in range(n):
            k, i = _unpack(b, i)
            out[k], i = _unpack(b, i)
        return out, i
    if 0x90 <= t <= 0x9F or t in (0xDC, 0xDD):
        n, i = (t & 0x0F, i + 1) if t <= 0x9F else _length(b, i, 2 if t == 0xDC else 4)
        out = []
        for _ in range(n):
            v, i = _unpack(b, i)
            out.append(v)
        return out, i
    if 0xA0 <= t <= 0xBF or t in (0xD9, 0xDA, 0xDB):
        n, i = (t & 0x1F, i + 1) if t <= 0xBF else _length(b, i, {0xD9: 1, 0xDA: 2, 0xDB: 4}[t])
        return b[i:i + n].decode("utf-8", "replace"), i + n
    if t in (0xC4, 0xC5, 0xC6):
        n, i = _length(b, i, {0xC4: 1, 0xC5: 2, 0xC6: 4}[t])
        return b[i:i + n], i + n
    if t in (0xC7, 0xC8, 0xC9):  # ext: (type, data), e.g. typed arrays
        n, i = _length(b, i, {0xC7: 1, 0xC8: 2, 0xC9: 4}[t])
        return b[i + 1:i + 1 + n], i + 1 + n
    if 0xD4 <= t <= 0xD8:  # fixext 1..16
        n = 1 << (t - 0xD4)
        return b[i + 2:i + 2 + n], i + 2 + n
    fixed = {0xC0: (None, 0), 0xC2: (False, 0), 0xC3: (True, 0)}
    if t in fixed:
        return fixed[t][0], i + 1
    fmt = {0xCA: ">f4", 0xCB: ">f8", 0xCC: ">u1", 0xCD: ">u2", 0xCE: ">u4", 0xCF: ">u8",
           0xD0: ">i1", 0xD1: ">i2", 0xD2: ">i4", 0xD3: ">i8"}[t]
    size = np.dtype(fmt).itemsize
    return np.frombuffer(b[i + 1:i + 1 + size], fmt)[0].item(), i + 1 + size


def _length(b: bytes, i: int, size: int) -> tuple[int, int]:
    return int.from_bytes(b[i + 1:i + 1 + size], "big"), i + 1 + size
