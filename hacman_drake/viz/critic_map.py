"""The paper's Figure 6 view: object points coloured by Q, the chosen point, its push, the goal."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hacman_drake.policy.decision import CriticMap  # noqa: E402
from hacman_drake.viz.cloud_plot import save_figure  # noqa: E402

ACTION_SPAN_M = 0.06  # 3 repeats x 2 cm at |a| = 1


def _object_view(critic_map: CriticMap):
    """Object points with their Q and motion, the chosen contact and its push (by the learner's
    index, no search), and where the object's points go (the goal)."""
    obj = critic_map.object_mask_k > 0.5
    P, Q, M = critic_map.points_k3[obj], critic_map.q_k[obj], critic_map.motion_k3[obj]
    obs = critic_map.observation
    m = (obs["object_mask"] > 0.5) & (obs["valid"] > 0.5)
    goal = obs["points"][m] + obs["flow"][m]
    # the push's translation: the first three parameters (6-D options append rotation, orientation, offset)
    return P, Q, M, critic_map.chosen_point, critic_map.chosen_motion[:3], goal


MARKERS = ("o", "^", "s", "D", "v")  # one per primitive of the library, in its order


def planned_path(critic_map: CriticMap) -> tuple[np.ndarray, str] | None:
    """(the gripper's planned path: pre-contact, then each segment's end (m, 3); the primitive's name)
    for the decision, from the chosen primitive's own plan (control/primitives.py): the primitive's
    visualisation. None without an action layout (policies that do not say how to read their motion)."""
    layout = critic_map.layout
    if layout is None:
        return None
    from hacman_drake.control.primitive import PrimitiveConfig
    from hacman_drake.control.primitives import configure, make_library
    from hacman_drake.envs.action_modes import command_for

    k = critic_map.chosen_primitive
    action = {"point": critic_map.chosen_env_index, "motion": np.clip(critic_map.chosen_motion, -1.0, 1.0)}
    if layout.num_primitives > 1:
        action["primitive"] = k
    cmd = command_for("point", action, critic_map.observation, 0, layout)
    primitive = make_library(configure(PrimitiveConfig(), layout))[k]
    normal = np.asarray(cmd.normal_W, float) / max(np.linalg.norm(cmd.normal_W), 1e-9)
    plan = primitive.plan(np.asarray(cmd.contact_W, float), normal, np.asarray(cmd.motion, float)[:primitive.param_dim])
    return np.array([plan.precontact[:3], *(seg.end[:3] for seg in plan.segments)]), primitive.name


def plot_critic_map(critic_map: CriticMap, path: str | Path, title: str = "") -> Path:
    P, Q, _, chosen, motion, goal = _object_view(critic_map)
    obj = critic_map.object_mask_k > 0.5
    prims = None if critic_map.primitive_k is None else critic_map.primitive_k[obj]
    names = critic_map.layout.primitives if critic_map.layout is not None else ("push",)
    planned = planned_path(critic_map)
    fig = plt.figure(figsize=(11, 5))
    for k, (elev, azim) in enumerate(((30, -60), (88, -90))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        if prims is None:
            sc = ax.scatter(P[:, 0], P[:, 1], P[:, 2], c=Q, cmap="viridis", s=8)
        else:  # a marker per point's best valid primitive, one colour scale for all
            for j, name in enumerate(names):
                m = prims == j
                sc = ax.scatter(P[m, 0], P[m, 1], P[m, 2], c=Q[m], cmap="viridis", vmin=Q.min(), vmax=Q.max(), s=10,
                                marker=MARKERS[j % len(MARKERS)], label=f"best: {name}")
        ax.scatter(goal[:, 0], goal[:, 1], goal[:, 2], c="tab:green", s=2, alpha=0.3, label="goal")
        ax.scatter(*chosen, c="red", s=80, marker="*", label="chosen contact")
        if planned is not None and (prims is not None or planned[1] != "push"):
            path3 = planned[0]
            ax.plot(path3[:, 0], path3[:, 1], path3[:, 2], color="red", linewidth=2, label=f"{planned[1]} (planned)")
        else:
            d = ACTION_SPAN_M * motion
            ax.quiver(*chosen, *d, color="red", linewidth=2, arrow_length_ratio=0.2, label="push")
        ax.view_init(elev=elev, azim=azim)
        ax.set_box_aspect((1, 1, 0.5))
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        if k == 1:
            ax.set_zticks([])  # top view
        if k == 0:
            ax.legend(loc="upper left", fontsize=8)
            fig.colorbar(sc, ax=ax, shrink=0.6, label="Q (critic map)")
    return save_figure(fig, path, title or "critic map")


def show_critic_map(meshcat, critic_map: CriticMap, prefix: str = "critic_map") -> None:
    """The same picture in Meshcat: Q-coloured points, the push as a red line, the goal in green."""
    from pydrake.geometry import Rgba
    from pydrake.perception import BaseField, Fields, PointCloud

    P, Q, _, chosen, motion, goal = _object_view(critic_map)
    span = np.ptp(Q) if np.ptp(Q) > 0 else 1.0
    rgb = (plt.get_cmap("viridis")((Q - Q.min()) / span)[:, :3] * 255).astype(np.uint8)
    cloud = PointCloud(len(P), Fields(BaseField.kXYZs | BaseField.kRGBs))
    cloud.mutable_xyzs()[:] = P.T
    cloud.mutable_rgbs()[:] = rgb.T
    meshcat.SetObject(f"{prefix}/q", cloud, point_size=0.006)
    goal_cloud = PointCloud(len(goal))
    goal_cloud.mutable_xyzs()[:] = goal.T
    meshcat.SetObject(f"{prefix}/goal", goal_cloud, point_size=0.004, rgba=Rgba(0.2, 0.8, 0.2, 0.6))
    meshcat.SetLine(f"{prefix}/push", np.c_[chosen, chosen + ACTION_SPAN_M * motion], 4.0, Rgba(1, 0, 0, 1))
