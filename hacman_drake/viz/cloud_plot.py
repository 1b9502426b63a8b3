"""Pictures of observations: the point cloud with its goal flow (and, later, critic maps)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_observation(obs: dict[str, np.ndarray], path: str | Path, title: str = "", max_arrows: int = 60) -> Path:
    """Object points (orange), background (grey) and goal-flow arrows on a subset of object points."""
    valid = obs["valid"] > 0.5
    obj = valid & (obs["object_mask"] > 0.5)
    bg = valid & ~obj
    fig = plt.figure(figsize=(11, 5))
    for k, (elev, azim) in enumerate(((35, -60), (88, -90))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        B, O = obs["points"][bg], obs["points"][obj]
        ax.scatter(B[:, 0], B[:, 1], B[:, 2], s=2, c="0.6", label="background")
        ax.scatter(O[:, 0], O[:, 1], O[:, 2], s=4, c="tab:orange", label="object")
        idx = np.flatnonzero(obj)
        if len(idx):
            pick = idx[np.linspace(0, len(idx) - 1, min(max_arrows, len(idx))).astype(int)]
            P, F = obs["points"][pick], obs["flow"][pick]
            ax.quiver(P[:, 0], P[:, 1], P[:, 2], F[:, 0], F[:, 1], F[:, 2], color="tab:blue", linewidth=0.6, arrow_length_ratio=0.1)
            G = O + obs["flow"][obj]
            ax.scatter(G[:, 0], G[:, 1], G[:, 2], s=2, c="tab:green", alpha=0.4, label="goal")
        ax.view_init(elev=elev, azim=azim)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        if k == 0:
            ax.set_zlabel("z [m]")
        else:
            ax.set_zticks([])
        ax.set_box_aspect((1, 1, 0.4))
        if k == 0:
            ax.legend(loc="upper left", fontsize=8)
    return save_figure(fig, path, title or "observed point cloud and goal flow")


def save_figure(fig, path: str | Path, title: str) -> Path:
    """Title, tight layout, write the PNG (creating its folder) and free the figure."""
    fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
