"""PNG grid of the object set (matplotlib, no display): each object in its first stable pose."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hacman_drake.poses import quat_to_matrix
import trimesh

from hacman_drake.objects.dataset import load_spec, object_dirs
from hacman_drake.objects.stable_poses import OBJECTS_DIR

PREVIEW_FILE = OBJECTS_DIR / "preview.png"
SPLIT_ORDER = ["train", "unseen-instance", "unseen-category", "single-cube", "reserve", "imported"]


def render_grid(path: Path, cols: int = 10) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    specs = [load_spec(n) for n in object_dirs()]
    specs.sort(key=lambda s: (SPLIT_ORDER.index(s.split) if s.split in SPLIT_ORDER else 99, s.category, s.name))
    rows = int(np.ceil(len(specs) / cols))
    fig = plt.figure(figsize=(cols * 1.6, rows * 1.8), dpi=80)
    light = np.array([0.4, -0.5, 0.77])
    for i, s in enumerate(specs):
        ax = fig.add_subplot(rows, cols, i + 1, projection="3d")
        visual = OBJECTS_DIR / s.name / "visual.obj"
        mesh = trimesh.load(visual, force="mesh") if visual.is_file() else trimesh.creation.box(s.extent_m)
        R = quat_to_matrix(s.stable_poses[0, :4]) if len(s.stable_poses) else np.eye(3)
        v = mesh.vertices @ R.T
        tris = v[mesh.faces]
        n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
        n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-12
        shade = 0.35 + 0.65 * np.clip(n @ (light / np.linalg.norm(light)), 0, 1)
        base = np.array({"train": (0.25, 0.5, 0.8), "unseen-instance": (0.9, 0.55, 0.15),
                         "unseen-category": (0.8, 0.25, 0.3)}.get(s.split, (0.5, 0.5, 0.5)))
        ax.add_collection3d(Poly3DCollection(tris, facecolors=shade[:, None] * base, edgecolor="none"))
        c, r = v.mean(0), 0.055
        ax.set_xlim(c[0] - r, c[0] + r), ax.set_ylim(c[1] - r, c[1] + r), ax.set_zlim(c[2] - r, c[2] + r)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=25, azim=-60)
        ax.set_axis_off()
        ax.set_title(f"{s.name}\n{s.split}", fontsize=7)
    fig.suptitle("hacman-drake objects (blue train, orange unseen-instance, red unseen-category, grey other)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
