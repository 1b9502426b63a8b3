"""Env steps per second on one core with random valid actions, and where the time goes.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/bench_env.py [--variant single-planar] [--steps 100]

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


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--variant", default="single-planar")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-step", type=float, default=None, help="override the plant's time step [s]")
    ap.add_argument("--with-torch", action="store_true", help="import torch first, as a training worker does")
    args = ap.parse_args()

    try:
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core, as the goal is stated
    except (AttributeError, OSError):
        pass
    if args.with_torch:  # as inside a training worker, where torch shares the process
        import torch  # noqa: F401

    from hacman_drake.envs import make_env

    env = make_env(args.variant, seed=args.seed)
    if args.time_step is not None:
        env.unwrapped.scenario.plant_config.time_step = args.time_step
    print(f"plant time step {env.unwrapped.scenario.plant_config.time_step * 1000:.1f} ms, "
          f"{env.unwrapped.scenario.plant_config.discrete_contact_approximation} contact approximation")
    rng = np.random.default_rng(args.seed)
    t_build = time.perf_counter()
    obs, _ = env.reset()
    first_reset = time.perf_counter() - t_build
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
    tm = e.timing
    n = args.steps
    print(f"variant {args.variant}: {n} steps in {wall:.2f} s -> {n / wall:.2f} env steps/s (one core, resets included)")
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
