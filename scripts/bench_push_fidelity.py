"""How far pushes land from a small-step reference, per plant setting (time step, object dissipation).

    OMP_NUM_THREADS=1 .venv/bin/python scripts/bench_push_fidelity.py [--starts 40] [--actions 2]
        [--settings 0.01:sdf,0.01:10] [--reference 0.002:sdf] [--variant single-planar]

Each start is an env reset (seed 1000 + k) followed by `--actions` seeded random actions (an
object point and a motion, the same in every setting); the object's final pose is compared with
the reference setting's. A setting is `time_step:dissipation`, the dissipation in s/m or `sdf`
for the object SDF's own value. Prints, per setting, the position and rotation error to the
reference, simulated and CPU seconds per step, and a paired comparison with the first setting.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from benchlib import pin_to_one_core  # noqa: E402


def parse_setting(text: str) -> tuple[float, float | None]:
    step, dissipation = text.split(":")
    return float(step), None if dissipation == "sdf" else float(dissipation)


def run(variant: str, setting: tuple[float, float | None], starts: int, actions: int) -> dict:
    from hacman_drake.envs import make_env

    env = make_env(variant, seed=0)
    scenario = env.unwrapped.scenario  # read when the first reset builds the world
    scenario.plant_config.time_step, scenario.object_dissipation = setting
    poses, cpu, steps = [], 0.0, 0
    for k in range(starts):
        obs, _ = env.reset(seed=1000 + k)
        rng = np.random.default_rng(k)
        for _ in range(actions):
            idx = np.flatnonzero((obs["object_mask"] > 0.5) & (obs["valid"] > 0.5))
            action = {"point": int(idx[int(rng.uniform() * len(idx))]), "motion": rng.uniform(-1, 1, 3).astype(np.float32)}
            t0 = time.process_time()
            obs, _, terminated, _, _ = env.step(action)
            cpu += time.process_time() - t0
            steps += 1
            if terminated:
                break
        poses.append(env.unwrapped.object_pose())
    sim = env.unwrapped.timing["sim_seconds"]
    env.close()
    return {"poses": np.array(poses), "cpu": cpu / steps, "sim": sim / steps}


def errors(X: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    dp = np.linalg.norm(X[:, :3, 3] - ref[:, :3, 3], axis=1)
    cos = (np.einsum("kij,kij->k", X[:, :3, :3], ref[:, :3, :3]) - 1.0) / 2.0
    return dp, np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--variant", default="single-planar")
    ap.add_argument("--starts", type=int, default=40)
    ap.add_argument("--actions", type=int, default=2)
    ap.add_argument("--settings", default="0.01:sdf,0.01:10")
    ap.add_argument("--reference", default="0.002:sdf")
    args = ap.parse_args()
    pin_to_one_core()

    def name(s: tuple[float, float | None]) -> str:
        return f"{1000 * s[0]:g} ms, dissipation {'SDF' if s[1] is None else f'{s[1]:g} s/m'}"

    ref_setting = parse_setting(args.reference)
    ref = run(args.variant, ref_setting, args.starts, args.actions)
    print(f"reference {name(ref_setting)}: {ref['sim']:.3f} simulated s/step, {1000 * ref['cpu']:.0f} ms CPU/step")
    first = None
    for text in args.settings.split(","):
        s = parse_setting(text)
        r = run(args.variant, s, args.starts, args.actions)
        dp, ang = errors(r["poses"], ref["poses"])
        line = (f"{name(s)}: position error to the reference median {1000 * np.median(dp):.1f} mm, "
                f"mean {1000 * dp.mean():.1f}, max {1000 * dp.max():.1f}; rotation median {np.median(ang):.1f} deg; "
                f"{r['sim']:.3f} simulated s/step, {1000 * r['cpu']:.0f} ms CPU/step")
        if first is None:
            first = dp
        else:
            closer = float(np.mean(dp < first))
            line += (f"; paired with the first setting: median difference {1000 * np.median(dp - first):+.1f} mm, "
                     f"closer to the reference in {100 * closer:.0f}% of {len(dp)} starts")
        print(line)


if __name__ == "__main__":
    main()
