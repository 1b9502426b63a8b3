"""Hybrid TD3 update throughput at batch 64, split into sampling ops, network and optimiser.

One "update" is what the learner does per critic step: a critic step (target actor + target
critic on s', critic on s, backward) plus, every `policy_delay`-th step, an actor step and the
target update; the figures are averaged over a multiple of policy_delay so the actor share is exact.
Usage: python scripts/bench_learner.py [--configs cpu-small paper] [--points 400 400] [--threads 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from hacman_drake.learning.configs import apply_overrides, named_config
from hacman_drake.learning.hybrid_td3 import HybridTD3
from hacman_drake.learning.pointnet2 import fps_indices
from hacman_drake.learning.train import batch_to_tensors


def fake_obs(rng, b: int, n_obj: int, n_bg: int) -> dict:
    """A cube-sized object on a table: the point layout the learner sees from the envs."""
    n = n_obj + n_bg
    pts = np.zeros((b, n, 3), np.float32)
    pts[:, :n_obj] = rng.uniform(-0.03, 0.03, (b, n_obj, 3)) + np.array([0, 0, 0.03])
    pts[:, n_obj:, :2] = rng.uniform(-0.3, 0.3, (b, n_bg, 2))
    flow = np.zeros((b, n, 3), np.float32)
    flow[:, :n_obj] = rng.normal(0, 0.05, (b, 1, 3))
    mask = np.zeros((b, n), np.float32)
    mask[:, :n_obj] = 1
    return {"points": pts, "flow": flow, "object_mask": mask, "valid": np.ones((b, n), np.float32)}


def bench(name: str, n_obj: int, n_bg: int, device: str, repeats: int, cache_fps: bool) -> dict:
    cfg = apply_overrides(named_config(name), [f"obs.num_object_points={n_obj}", f"obs.num_background_points={n_bg}"])
    rng = np.random.default_rng(0)
    b = cfg.algo.batch_size
    raw = {"obs": fake_obs(rng, b, n_obj, n_bg), "next_obs": fake_obs(rng, b, n_obj, n_bg),
           "point": rng.integers(0, n_obj, b), "motion": rng.uniform(-1, 1, (b, 3)).astype(np.float32),
           "reward": -rng.random(b).astype(np.float32), "terminated": np.zeros(b, bool)}
    if cache_fps:  # as in training: FPS indices are computed once when the observation is collected
        for k in ("obs", "next_obs"):
            i1, i2 = fps_indices(torch.as_tensor(raw[k]["points"]), torch.as_tensor(raw[k]["valid"]) > 0.5,
                                 cfg.network.backbone)
            raw[k]["fps1"], raw[k]["fps2"] = i1.numpy(), i2.numpy()
    dev = torch.device(device)
    agent = HybridTD3(cfg, dev)
    opt_time = [0.0]

    def timed(step):
        def wrapper(*a, **k):
            sync(dev)
            t = time.perf_counter()
            out = step(*a, **k)
            sync(dev)
            opt_time[0] += time.perf_counter() - t
            return out
        return wrapper

    agent.actor_opt.step = timed(agent.actor_opt.step)
    agent.critic_opt.step = timed(agent.critic_opt.step)
    agent.update(batch_to_tensors(raw, cfg, dev))  # warm-up
    n = repeats * cfg.algo.policy_delay
    t_plan = t_upd = 0.0
    opt_time[0] = 0.0
    for _ in range(n):
        sync(dev)
        t = time.perf_counter()
        batch = batch_to_tensors(raw, cfg, dev)
        sync(dev)
        t_plan += time.perf_counter() - t
        t = time.perf_counter()
        agent.update(batch)
        sync(dev)
        t_upd += time.perf_counter() - t
    per = (t_plan + t_upd) / n
    return {"config": name, "points": f"{n_obj}+{n_bg}", "device": device, "fps_cached": cache_fps,
            "updates_per_s": 1.0 / per, "s_per_update": per, "sampling_s": t_plan / n,
            "network_s": (t_upd - opt_time[0]) / n, "optimiser_s": opt_time[0] / n}


def sync(dev: torch.device) -> None:
    if dev.type == "cuda":
        torch.cuda.synchronize()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", nargs="+", default=["cpu-small", "paper"])
    ap.add_argument("--points", nargs=2, type=int, default=[400, 400], metavar=("OBJ", "BG"))
    ap.add_argument("--native", action="store_true", help="also bench each config at its own point count")
    ap.add_argument("--threads", type=int, default=torch.get_num_threads())
    ap.add_argument("--repeats", type=int, default=2, help="x policy_delay updates per measurement")
    ap.add_argument("--fps", choices=["cache", "live", "both"], default="both",
                    help="FPS indices cached with the observation (as in training) or recomputed per batch")
    ap.add_argument("--devices", nargs="+", default=["cpu"] + (["cuda"] if torch.cuda.is_available() else []))
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {args.threads} CPU threads, batch 64")
    print(f"{'config':<10} {'points':>8} {'dev':>4} {'fps':>6} {'upd/s':>8} {'s/upd':>8} {'sampling':>9} "
          f"{'network':>8} {'optim':>7}")
    runs = []
    for dev in args.devices:
        for name in args.configs:
            runs.append((name, *args.points, dev))
            if args.native:
                c = named_config(name).obs
                if (c.num_object_points, c.num_background_points) != tuple(args.points):
                    runs.append((name, c.num_object_points, c.num_background_points, dev))
    for name, no, nb, dev in runs:
        for cached in {"cache": (True,), "live": (False,), "both": (True, False)}[args.fps]:
            r = bench(name, no, nb, dev, args.repeats if name != "paper" or dev != "cpu" else 1, cached)
            print(f"{r['config']:<10} {r['points']:>8} {dev:>4} {'cache' if cached else 'live':>6} "
                  f"{r['updates_per_s']:>8.2f} {r['s_per_update']:>8.3f} {r['sampling_s']:>9.3f} "
                  f"{r['network_s']:>8.3f} {r['optimiser_s']:>7.3f}", flush=True)


if __name__ == "__main__":
    main()
