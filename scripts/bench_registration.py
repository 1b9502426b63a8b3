"""Registration accuracy and time on rendered clouds of the project's objects with known poses.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/bench_registration.py [--objects cube,...] [--trials 20]

For each trial: the object at a random stable pose (goal) and at another (observed), both rendered
by the Drake station's cameras and run through the project's perception; FPFH+RANSAC+ICP estimates
goal <- observed; compared with the true X_WG X_WO^-1. Prints rotation/translation error
percentiles, the flow error (mean |T_est p - T_true p| over observed points, what the policy and
the success test actually consume) and seconds per registration.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--objects", default="cube", help="comma-separated object names or one object-set name")
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    from hacman_drake.task.episodes import random_placement
    from hacman_drake.envs.pose_alignment import PoseAlignmentConfig, PoseAlignmentEnv
    from hacman_drake.objects.dataset import load_object_set
    from hacman_drake.perception.registration import register
    from hacman_drake.poses import pose_error

    names = args.objects.split(",")
    specs = [s for n in names for s in load_object_set(n)]
    env = PoseAlignmentEnv(PoseAlignmentConfig(task="6d", object_set=names[0]))
    rng = np.random.default_rng(args.seed)
    print(f"{'object':<22}{'n':>4}{'rot med':>9}{'rot p90':>9}{'trans med':>11}{'flow err med':>14}{'flow<1cm':>10}{'centre err':>12}{'s/reg':>8}")
    for spec in specs:
        env.backend.load_object(spec)
        poses = np.asarray(spec.stable_poses, float)
        rot, trans, flow_err, centre_err, secs = [], [], [], [], []
        for _ in range(args.trials):
            XG = random_placement(poses, env.scenario.bin_bounds, env.config.placement_margin, rng)
            XO = random_placement(poses, env.scenario.bin_bounds, env.config.placement_margin, rng)
            clouds = []
            for X in (XG, XO):
                env.backend.reset(X, int(rng.integers(2**31)))
                obs = env.backend.observe()
                clouds.append((obs["points"][(obs["object_mask"] > 0.5) & (obs["valid"] > 0.5)], env.backend.object_pose()))
            (goal_pts, XG_true), (obs_pts, XO_true) = clouds
            T_true = XG_true @ np.linalg.inv(XO_true)
            res = register(obs_pts, goal_pts)
            t_err, r_err = pose_error(res.T_goal_obs, T_true)
            est = obs_pts @ res.T_goal_obs[:3, :3].T + res.T_goal_obs[:3, 3]
            tru = obs_pts @ T_true[:3, :3].T + T_true[:3, 3]
            rot.append(r_err)
            trans.append(t_err)
            flow_err.append(np.linalg.norm(est - tru, axis=1).mean())
            centre_err.append(np.linalg.norm(est.mean(axis=0) - tru.mean(axis=0)))
            secs.append(res.seconds)
        rot, trans, flow_err, centre_err = map(np.asarray, (rot, trans, flow_err, centre_err))
        print(
            f"{spec.name:<22}{len(rot):>4}{np.median(rot):>8.1f}°{np.percentile(rot, 90):>8.1f}°"
            f"{100 * np.median(trans):>9.2f}cm{100 * np.median(flow_err):>12.2f}cm{np.mean(flow_err < 0.01):>10.2f}{100 * np.median(centre_err):>10.2f}cm{np.mean(secs):>8.3f}"
        )
    print("(symmetric objects such as the cube register to a symmetric twin: large pose error, same shape;"
          " the flow error column shows what it costs the task)")


if __name__ == "__main__":
    main()
