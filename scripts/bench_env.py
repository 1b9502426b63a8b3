"""Env steps per second on one core with random valid actions, and where the time goes.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/bench_env.py [--variant single-planar] [--steps 100]
        [--time-step 0.01] [--dissipation D|sdf] [--env-opt scene_objects=5 ...]

Prints steps/s, the wall-time split between physics (primitive execution), rendering
(3 depth+label cameras) and perception (cloud, voxels, normals, sampling, goal flow), resets,
and simulated seconds per step. Compare figures within one run: the machines are noisy.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from benchlib import pin_to_one_core  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--variant", default="single-planar")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-step", type=float, default=None, help="override the plant's time step [s]")
    ap.add_argument("--dissipation", default=None,
                    help="object Hunt-Crossley dissipation (s/m), or 'sdf' for the SDF's; default: the scenario's")
    ap.add_argument("--with-torch", action="store_true", help="import torch first, as a training worker does")
    ap.add_argument("--env-opt", action="append", default=[], metavar="KEY=VALUE",
                    help="make_env override, e.g. scene_objects=5 (repeatable)")
    args = ap.parse_args()

    pin_to_one_core()
    if args.with_torch:  # as inside a training worker, where torch shares the process
        import torch  # noqa: F401

    from hacman_drake.cli_args import env_opts
    from hacman_drake.envs import make_env

    overrides = env_opts(args.env_opt)
    env = make_env(args.variant, seed=args.seed, **overrides)
    scenario = env.unwrapped.scenario  # read when the first reset builds the world
    if args.time_step is not None:
        scenario.plant_config.time_step = args.time_step
    if args.dissipation is not None:
        scenario.object_dissipation = None if args.dissipation == "sdf" else float(args.dissipation)
    dissipation = getattr(scenario, "object_dissipation", None)  # absent before issue 13: runs on older checkouts
    d = "the SDF's" if dissipation is None else f"{dissipation:g} s/m"
    print(f"plant time step {scenario.plant_config.time_step * 1000:.1f} ms, "
          f"{scenario.plant_config.discrete_contact_approximation} contact approximation, object dissipation {d}")
    rng = np.random.default_rng(args.seed)
    cpu0 = time.process_time()
    t_build = time.perf_counter()
    obs, _ = env.reset()
    first_reset = time.perf_counter() - t_build
    first_cpu = time.process_time() - cpu0
    e = env.unwrapped
    e.reset_timing()
    reset_time, resets, executed = 0.0, 0, 0
    t0 = time.perf_counter()
    for _ in range(args.steps):
        idx = int(rng.choice(np.flatnonzero((obs["object_mask"] > 0.5) & (obs["valid"] > 0.5))))
        obs, _, terminated, truncated, info = env.step({"point": idx, "motion": rng.uniform(-1, 1, 3).astype(np.float32)})
        executed += int(info["action_executed"])
        if terminated or truncated:
            tr = time.perf_counter()
            obs, _ = env.reset()
            reset_time += time.perf_counter() - tr
            resets += 1
    wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu0 - first_cpu
    tm = e.timing
    n = args.steps
    opts = "".join(f", {k}={v}" for k, v in overrides.items())
    print(f"variant {args.variant}{opts}: {n} steps in {wall:.2f} s -> {n / wall:.2f} env steps/s (one core, resets included)")
    print(f"  process CPU time {cpu:.2f} s -> {n / cpu:.2f} steps per CPU second (wall/CPU {wall / cpu:.2f}: "
          f"above 1 when other processes share the core); load average {os.getloadavg()[0]:.2f}")
    print(f"  first reset (builds the diagram): {first_reset:.2f} s")
    print(f"  executed actions: {executed}/{n}; simulated seconds per step: {tm['sim_seconds'] / n:.3f}")
    step_wall = wall - reset_time
    for key in ("physics", "rendering", "perception"):
        print(f"  {key:<10} {1000 * tm[key] / n:7.1f} ms/step  ({100 * tm[key] / wall:4.1f}% of wall)")
    other = wall - tm["physics"] - tm["rendering"] - tm["perception"]
    print(f"  {'other':<10} {1000 * other / n:7.1f} ms/step  (resets {resets}, {1000 * reset_time / max(resets, 1):.0f} ms each, incl. their physics/render)")
    print(f"  physics real-time factor: {tm['sim_seconds'] / max(tm['physics'], 1e-9):.1f}x; steps/s excluding resets: {n / step_wall:.2f}")


if __name__ == "__main__":
    main()
