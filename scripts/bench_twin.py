"""Env steps per second of the MuJoCo twin beside the Drake env, on the same actions, in one run.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/bench_twin.py [--variant single-planar] [--steps 60]

Both envs see the same action sequence: a seeded random motion at a seeded random object point
(the k-th object point of each engine's own cloud, so both act on comparable contacts); episodes
reset with the same seeds. Prints steps/s (resets included and excluded) and the time split
(physics / rendering / perception) per engine. Pinned to one core; compare within one run.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from benchlib import pin_to_one_core  # noqa: E402


def bench(engine: str, variant: str, actions: list[tuple[float, np.ndarray]], seed: int) -> dict:
    from hacman_drake.envs import make_env

    env = make_env(variant, seed=seed, engine=engine)
    t_build = time.perf_counter()
    obs, _ = env.reset(seed=seed)
    first_reset = time.perf_counter() - t_build
    e = env.unwrapped
    e.reset_timing()
    episode, reset_time, executed = 0, 0.0, 0
    cpu0 = time.process_time()
    t0 = time.perf_counter()
    for u, motion in actions:
        idx = np.flatnonzero((obs["object_mask"] > 0.5) & (obs["valid"] > 0.5))
        obs, _, terminated, truncated, info = env.step({"point": int(idx[int(u * len(idx))]), "motion": motion})
        executed += int(info["action_executed"])
        if terminated or truncated:
            episode += 1
            tr = time.perf_counter()
            obs, _ = env.reset(seed=seed + episode)
            reset_time += time.perf_counter() - tr
    wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    env.close()
    return dict(engine=engine, wall=wall, cpu=cpu, reset_time=reset_time, resets=episode, executed=executed,
                first_reset=first_reset, timing=dict(e.timing))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--variant", default="single-planar")
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    pin_to_one_core()
    rng = np.random.default_rng(args.seed)
    actions = [(float(rng.uniform()), rng.uniform(-1, 1, 3).astype(np.float32)) for _ in range(args.steps)]
    results = [bench(engine, args.variant, actions, args.seed) for engine in ("drake", "mujoco")]
    n = args.steps
    for r in results:
        tm = r["timing"]
        print(f"{r['engine']:>6}: {n} steps in {r['wall']:.2f} s -> {n / r['wall']:.2f} env steps/s "
              f"(resets included; {n / (r['wall'] - r['reset_time']):.2f} without), executed {r['executed']}/{n}, "
              f"resets {r['resets']}, first reset (build) {r['first_reset']:.2f} s")
        print(f"        process CPU {r['cpu']:.2f} s -> {n / r['cpu']:.2f} steps per CPU second")
        print("        per step: " + ", ".join(f"{k} {1000 * tm[k] / n:.1f} ms" for k in ("physics", "rendering", "perception"))
              + f"; simulated {tm['sim_seconds'] / n:.3f} s")
    d, m = results
    print(f"drake / twin step time: {d['wall'] / m['wall']:.2f}x wall, {d['cpu'] / m['cpu']:.2f}x CPU "
          f"(load average {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
