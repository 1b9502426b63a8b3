"""How far objects creep from their recorded stable poses in the station, per plant setting.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/bench_rest_drift.py [--approx lagged] [--time-step 0.01]
        [--objects all|every] [--lift 0.0] [--seconds 1.0] [--dissipation D|sdf]

Each object is placed at three of its stable poses (spread over the list), optionally lifted by
`--lift` metres, simulated for `--seconds` in the full station (gripper parked at home), and the
largest displacement is reported. `every` includes the reserve objects outside the splits.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.analysis import Simulator

from hacman_drake.task.episodes import place
from hacman_drake.objects.dataset import load_object_set, load_spec, object_dirs
from hacman_drake.scenario import Scenario
from hacman_drake.station.builder import MakeStation


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--approx", default="lagged")
    ap.add_argument("--time-step", type=float, default=0.01)
    ap.add_argument("--objects", default="all")
    ap.add_argument("--lift", type=float, default=0.0)
    ap.add_argument("--seconds", type=float, default=1.0)
    ap.add_argument("--threshold", type=float, default=0.005)
    ap.add_argument("--dissipation", default=None,
                    help="object Hunt-Crossley dissipation (s/m); 'sdf' keeps the SDF's; default: the scenario's")
    args = ap.parse_args()
    specs = [load_spec(n) for n in object_dirs()] if args.objects == "every" else load_object_set(args.objects)
    bad, wall = [], 0.0
    for spec in specs:
        sc = Scenario(object_sdf=str(spec.sdf_path))
        if args.dissipation is not None:
            sc.object_dissipation = None if args.dissipation == "sdf" else float(args.dissipation)
        sc.plant_config.time_step = args.time_step
        sc.plant_config.discrete_contact_approximation = args.approx
        st = MakeStation(sc)
        sim = Simulator(st.diagram)
        ctx = sim.get_mutable_context()
        pc = st.plant.GetMyMutableContextFromRoot(ctx)
        st.diagram.GetInputPort("gripper.desired_state").FixValue(ctx, np.r_[sc.gripper_home, np.zeros(6)])
        st.plant.SetPositions(pc, st.gripper, sc.gripper_home)
        worst = 0.0
        for k in np.linspace(0, len(spec.stable_poses) - 1, 3).round().astype(int):
            pose = np.asarray(spec.stable_poses[k])
            X = place(pose, pose[4:6], 0.0)
            X[2, 3] += args.lift
            ctx.SetTime(0.0)
            st.plant.SetFreeBodyPose(pc, st.object_body, RigidTransform(X))
            st.plant.SetFreeBodySpatialVelocity(pc, st.object_body, SpatialVelocity(np.zeros(3), np.zeros(3)))
            sim.Initialize()
            t0 = time.perf_counter()
            sim.AdvanceTo(args.seconds)
            wall += time.perf_counter() - t0
            X1 = st.plant.GetFreeBodyPose(pc, st.object_body).GetAsMatrix4()
            worst = max(worst, float(np.linalg.norm(X1[:3, 3] - X[:3, 3])))
        if worst > args.threshold:
            bad.append(f"{spec.name} {1000 * worst:.1f} mm")
    d = "SDF's" if sc.object_dissipation is None else f"{sc.object_dissipation:g} s/m"
    print(f"{args.approx} {1000 * args.time_step:.0f} ms, object dissipation {d}, lift {1000 * args.lift:.1f} mm, {args.seconds:.1f} s: "
          f"{len(bad)} of {len(specs)} objects moved > {1000 * args.threshold:.0f} mm; "
          f"{wall / (3 * len(specs) * args.seconds):.3f} s wall per simulated second")
    for b in bad:
        print("  " + b)


if __name__ == "__main__":
    main()
