"""Generated open, non-manifold and multi-part meshes like real scanned/CAD assets (imported by name)."""

from __future__ import annotations

import numpy as np
import trimesh


def _drop_faces(mesh: trimesh.Trimesh, keep: np.ndarray) -> trimesh.Trimesh:
    return trimesh.Trimesh(mesh.vertices, mesh.faces[keep], process=False)


def open_can(radius: float = 0.033, height: float = 0.12, sections: int = 48) -> trimesh.Trimesh:
    """A soda-can-like cylinder whose top cap is missing (a 48-edge hole)."""
    can = trimesh.creation.cylinder(radius=radius, height=height, sections=sections)
    return _drop_faces(can, can.face_normals[:, 2] < 0.99)


def open_bottle(sections: int = 40) -> trimesh.Trimesh:
    """A revolved bottle profile: closed bottom, open mouth at the top of the neck."""
    profile = np.array([[0.0, 0.0], [0.035, 0.0], [0.036, 0.12], [0.03, 0.15], [0.012, 0.175], [0.012, 0.2]])
    bottle = trimesh.creation.revolve(profile, sections=sections)
    return bottle  # the profile does not return to the axis at the top: the mouth is open


def box_missing_faces(extents=(0.1, 0.07, 0.05)) -> trimesh.Trimesh:
    """A box with two adjacent faces missing (one 6-edge hole, beyond trimesh's quad filler)."""
    box = trimesh.creation.box(extents)
    n = box.face_normals
    return _drop_faces(box, ~((n[:, 2] > 0.99) | (n[:, 0] > 0.99)))


def overlapping_parts() -> trimesh.Trimesh:
    """Two closed boxes that interpenetrate, concatenated into one file (a common CAD export)."""
    a = trimesh.creation.box([0.1, 0.04, 0.04])
    b = trimesh.creation.box([0.04, 0.04, 0.1])
    b.apply_translation([0.03, 0.0, 0.02])
    return trimesh.util.concatenate([a, b])


def overlapping_parts_volume() -> float:
    return 0.1 * 0.04 * 0.04 + 0.04 * 0.04 * 0.1 - 0.04 * 0.04 * 0.04  # union: the overlap counted once


def milk_carton(w: float = 0.07, h: float = 0.16, roof: float = 0.03, fin: float = 0.012) -> trimesh.Trimesh:
    """A gable-top carton: box body without a top, a roof with open gable ends, and a zero-thickness
    fin along the ridge (edges shared by three faces: non-manifold)."""
    body = trimesh.creation.box([w, w, h])
    body.apply_translation([0, 0, h / 2])
    body = _drop_faces(body, body.face_normals[:, 2] < 0.99)
    a, r = w / 2, h + roof
    roof_v = np.array([[-a, -a, h], [a, -a, h], [a, 0, r], [-a, 0, r], [a, a, h], [-a, a, h]])
    roof_f = np.array([[0, 1, 2], [0, 2, 3], [3, 2, 4], [3, 4, 5]])  # two slopes, gable ends left open
    fin_v = np.array([[-a, 0, r], [a, 0, r], [a, 0, r + fin], [-a, 0, r + fin]])
    fin_f = np.array([[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]])  # a two-sided sheet
    verts = np.vstack([body.vertices, roof_v, fin_v])
    faces = np.vstack([body.faces, roof_f + len(body.vertices), fin_f + len(body.vertices) + 6])
    return trimesh.Trimesh(verts, faces, process=False)


def carton_volume(w: float = 0.07, h: float = 0.16, roof: float = 0.03) -> float:
    return w * w * h + 0.5 * w * w * roof


OPEN_MESHES = {
    "open_can": open_can,
    "open_bottle": open_bottle,
    "box_missing_faces": box_missing_faces,
    "overlapping_parts": overlapping_parts,
    "milk_carton": milk_carton,
}
