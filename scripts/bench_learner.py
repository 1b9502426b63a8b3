"""Hybrid TD3 update throughput at batch 64, as a fraction of this machine's measured matmul peak.

One "update" is what the learner does per critic step: a critic step (target actor + target
critic on s', critic on s, backward) plus, every `policy_delay`-th step, an actor step and the
target update; figures are averaged over a multiple of policy_delay so the actor share is exact.

Per config it prints: updates/s, the split into sampling (replay batch -> tensors + the xyz-only
sampling plan) and network (forward, backward, optimiser), the FLOPs of one update counted
analytically per layer (torch's FlopCounterMode over the matmuls of one actor period, without
the checkpoint recompute), the fraction of the fp32/bf16 matmul peak measured in the same run
(the config's precision decides which), and the replay memory per transition.
The default CPU config (`cpu`) is always in the table, at the same points as the others; "+c" after
the precision: timed with its networks compiled, as it trains (train.compile).

With `--set algo.replay_resample=true` the replay holds whole observations of `--stored` points
(the env's 400 + 400) and sampling includes each update's fresh subsamples (s, and
algo.target_subsamples of s') and their FPS plans.

Usage: python scripts/bench_learner.py [--configs cpu-small paper] [--points 400 400] [--threads 2]
       [--device cuda] [--set network.precision=fp32] [--layers] [--ab-compile]
       [--set algo.replay_resample=true --set algo.target_subsamples=2 --stored 400 400]
"""

from __future__ import annotations

import argparse
import os
import time
from collections import defaultdict

import hacman_drake  # noqa: F401  (before torch: sets the OpenMP wait policy)
import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode

from hacman_drake.learning import neighbours_cpu
from hacman_drake.learning.configs import apply_overrides, named_config
from hacman_drake.learning.hybrid_td3 import HybridTD3
from hacman_drake.learning.compile import compile_agent
from hacman_drake.learning.hardware import native_bf16, resolve_compile, resolve_precision
from hacman_drake.learning.pointnet2 import SetAbstraction, fps_indices, fps_sizes
from hacman_drake.learning.replay_buffer import ReplayBuffer
from hacman_drake.learning.runtime import tune_allocator
from hacman_drake.learning.train import batch_to_tensors

DEFAULT_CPU = "cpu"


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


def sync(dev: torch.device) -> None:
    if dev.type == "cuda":
        torch.cuda.synchronize()


def matmul_peak(dtype: torch.dtype, dev: torch.device, m: int = 4096, k: int = 1024, n: int = 1024,
                seconds: float = 1.0) -> float:
    """Best GFLOP/s of an (m,k)@(k,n) matmul over ~`seconds` (the machine's practical peak)."""
    a = torch.randn(m, k, device=dev).to(dtype)
    b = torch.randn(k, n, device=dev).to(dtype)
    a @ b
    best, t_end = float("inf"), time.perf_counter() + seconds
    while time.perf_counter() < t_end:
        sync(dev)
        t = time.perf_counter()
        a @ b
        sync(dev)
        best = min(best, time.perf_counter() - t)
    return 2.0 * m * k * n / best / 1e9


def make_cfg(name: str, n_obj: int, n_bg: int, overrides: list[str]):
    return apply_overrides(named_config(name), [f"obs.num_object_points={n_obj}",
                                                f"obs.num_background_points={n_bg}", *overrides])


def make_raw(cfg, n_obj: int, n_bg: int, plan: bool = True) -> dict:
    rng = np.random.default_rng(0)
    b = cfg.algo.batch_size
    raw = {"obs": fake_obs(rng, b, n_obj, n_bg), "next_obs": fake_obs(rng, b, n_obj, n_bg),
           "point": rng.integers(0, n_obj, b), "motion": rng.uniform(-1, 1, (b, 3)).astype(np.float32),
           "reward": -rng.random(b).astype(np.float32), "terminated": np.zeros(b, bool)}
    for k in ("obs", "next_obs") if plan else ():  # as in training: FPS is computed once, when the obs enters the buffer
        i1, i2 = fps_indices(torch.as_tensor(raw[k]["points"]), torch.as_tensor(raw[k]["valid"]) > 0.5,
                             cfg.network.backbone)
        raw[k]["fps1"], raw[k]["fps2"] = i1.numpy(), i2.numpy()
    return raw


def whole_obs_buffer(cfg, n_obj: int, n_bg: int) -> ReplayBuffer:
    """A replay buffer of 64 whole observations and transitions between them (algo.replay_resample)."""
    raw = make_raw(cfg, n_obj, n_bg, plan=False)
    b = cfg.algo.batch_size
    buf = ReplayBuffer(2 * b, n_obj + n_bg, fps_sizes=(0, 0))
    for i in range(b):
        h = buf.add_obs({k: v[i].copy() for k, v in raw["obs"].items()})
        nh = buf.add_obs({k: v[i].copy() for k, v in raw["next_obs"].items()})
        buf.add(h, int(raw["point"][i]), raw["motion"][i], float(raw["reward"][i]), False, nh)
    return buf


def count_flops(agent: HybridTD3, batch, by_layer: bool) -> tuple[float, dict[str, float]]:
    """Matmul FLOPs of one update (mean over one actor period), per top-level layer block."""
    sas = [m for net in (agent.actor, agent.critic, agent.actor_target, agent.critic_target)
           for m in net.modules() if isinstance(m, SetAbstraction)]
    saved = [m.chunk_rows for m in sas]
    for m in sas:
        m.chunk_rows = 0  # count the model's FLOPs, not the checkpoint recompute
    period = agent.cfg.algo.policy_delay
    with FlopCounterMode(display=False, depth=None) as fc:
        for _ in range(period):
            agent.update(batch)
    for m, r in zip(sas, saved):
        m.chunk_rows = r
    blocks: dict[str, float] = defaultdict(float)
    for mod, ops in fc.get_flop_counts().items():
        parts = mod.split(".")  # e.g. ActorMap.backbone.sa1, or PointNet2Seg.sa1 (critic.features)
        if parts[-1] in ("sa1", "sa2", "sa3", "fp1", "fp2", "fp3") and (len(parts) == 2 or parts[-2] == "backbone"):
            blocks[parts[-1]] += sum(ops.values()) / period
    blocks["heads"] = fc.get_total_flops() / period - sum(blocks.values())
    return fc.get_total_flops() / period, dict(blocks)


def bench(name: str, n_obj: int, n_bg: int, dev: torch.device, repeats: int, overrides: list[str],
          peaks: dict[str, float], by_layer: bool, stored: tuple[int, int] = (400, 400)) -> dict:
    cfg = make_cfg(name, n_obj, n_bg, overrides)
    resample = cfg.algo.replay_resample
    rng = np.random.default_rng(1)
    if resample:  # a buffer of whole observations, each update drawing its subsamples from it
        whole = whole_obs_buffer(cfg, *stored)
        sample = lambda: whole.sample_subsampled(cfg.algo.batch_size, rng, cfg.obs, cfg.algo.target_subsamples)  # noqa: E731
    else:
        raw = make_raw(cfg, n_obj, n_bg)
        sample = lambda: raw  # noqa: E731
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
    warm = batch_to_tensors(sample(), cfg, dev)
    flops, blocks = count_flops(agent, warm, by_layer)  # also the warm-up (eager: FLOPs are the model's)
    compiled = resolve_compile(cfg.train.compile, cfg.network.precision, dev)
    if compiled:  # timed as the config trains (train.compile), after its compile
        compile_agent(agent)
        for _ in range(2 * cfg.algo.policy_delay):  # fresh batches: their plans fill lazily (other guards)
            agent.update(batch_to_tensors(sample(), cfg, dev))
    n = repeats * cfg.algo.policy_delay
    t_plan = t_upd = 0.0
    opt_time[0] = 0.0
    for _ in range(n):
        sync(dev)
        t = time.perf_counter()
        batch = batch_to_tensors(sample(), cfg, dev)
        sync(dev)
        t_plan += time.perf_counter() - t
        t = time.perf_counter()
        agent.update(batch)
        sync(dev)
        t_upd += time.perf_counter() - t
    per = (t_plan + t_upd) / n
    n_pts = sum(stored) if resample else n_obj + n_bg  # what one stored observation holds
    buf = ReplayBuffer(16, n_pts, fps_sizes=(0, 0) if resample else fps_sizes(n_pts, cfg.network.backbone))
    bpt = buf.bytes_per_transition(mean_episode_length=10)
    prec = resolve_precision(cfg.network.precision, dev)  # "auto" as this machine runs it
    return {"config": name, "points": f"{n_obj}+{n_bg}", "device": dev.type,
            "precision": prec + ("+c" if compiled else ""),
            "updates_per_s": 1.0 / per, "s_per_update": per, "sampling_s": t_plan / n,
            "network_s": t_upd / n, "optimiser_s": opt_time[0] / n, "gflop": flops / 1e9,
            "peak_frac": flops / (t_upd / n) / 1e9 / peaks[prec], "blocks": blocks,
            "replay_bytes": bpt, "replay_gb_200k": bpt * 200_000 / 1e9,
            "replay_alloc_gb_200k": ReplayBuffer.allocated_bytes_for(200_000, n_pts, buf.fps_sizes) / 1e9}


def ab_compile(name: str, n_obj: int, n_bg: int, dev: torch.device, repeats: int, overrides: list[str]) -> dict:
    """Eager vs compiled networks (train.compile), same seed and batches, updates interleaved (ratios survive load)."""
    cfg = make_cfg(name, n_obj, n_bg, overrides)
    raw = make_raw(cfg, n_obj, n_bg)
    torch.manual_seed(0)
    eager = HybridTD3(cfg, dev)
    torch.manual_seed(0)
    compiled = HybridTD3(cfg, dev)
    compile_agent(compiled)
    t = time.perf_counter()
    for agent in (compiled, eager):  # warm-up on fresh batches, as bench(): their plans fill lazily (other guards)
        for _ in range(2 * cfg.algo.policy_delay):
            agent.update(batch_to_tensors(raw, cfg, dev))
    t_compile = time.perf_counter() - t
    spent = [0.0, 0.0]
    n = repeats * cfg.algo.policy_delay
    for i in range(n):
        for j in ((0, 1) if i % 2 == 0 else (1, 0)):
            batch = batch_to_tensors(raw, cfg, dev)  # a fresh batch, as in training (its plan caches)
            sync(dev)
            t = time.perf_counter()
            (eager, compiled)[j].update(batch)
            sync(dev)
            spent[j] += time.perf_counter() - t
    return {"eager_s": spent[0] / n, "compiled_s": spent[1] / n, "warmup_s": t_compile}


def load() -> str:
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", nargs="+", default=["cpu-small", DEFAULT_CPU, "paper"])
    ap.add_argument("--points", nargs=2, type=int, default=[400, 400], metavar=("OBJ", "BG"))
    ap.add_argument("--stored", nargs=2, type=int, default=[400, 400], metavar=("OBJ", "BG"),
                    help="with algo.replay_resample: the points of one stored (whole) observation")
    ap.add_argument("--native", action="store_true", help="also bench each config at its own point count")
    ap.add_argument("--threads", type=int, default=torch.get_num_threads())
    ap.add_argument("--repeats", type=int, default=2, help="x policy_delay updates per measurement")
    ap.add_argument("--device", dest="devices", action="append", default=None,
                    help="cpu or cuda (repeatable; default: cpu, and cuda when present)")
    ap.add_argument("--set", action="append", default=[], help="config override for every config")
    ap.add_argument("--layers", action="store_true", help="print the FLOP split per layer block")
    ap.add_argument("--no-tune", action="store_true", help="leave glibc malloc at its defaults")
    ap.add_argument("--ab-compile", action="store_true",
                    help="also time torch.compile'd networks (train.compile) against eager, interleaved, per config")
    args = ap.parse_args()
    if not args.no_tune:
        tune_allocator()
    torch.set_num_threads(args.threads)
    neighbours_cpu.set_threads(args.threads)
    devices = args.devices or (["cpu"] + (["cuda"] if torch.cuda.is_available() else []))
    configs = list(dict.fromkeys(args.configs + [DEFAULT_CPU]))
    print(f"torch {torch.__version__}, {args.threads} CPU threads, batch 64, {load()}")
    for dev_name in devices:
        dev = torch.device(dev_name)
        peaks = {"fp32": matmul_peak(torch.float32, dev), "bf16": matmul_peak(torch.bfloat16, dev)}
        print(f"[{dev_name}] matmul peak 4096x1024x1024: fp32 {peaks['fp32']:.0f} GFLOP/s, "
              f"bf16 {peaks['bf16']:.0f} GFLOP/s, native bf16: {'yes' if native_bf16(dev.type) else 'no'} ({load()})")
        print(f"{'config':<10} {'points':>8} {'prec':>5} {'upd/s':>7} {'s/upd':>7} {'sampl':>6} {'netw':>6} "
              f"{'optim':>6} {'GFLOP':>7} {'%peak':>6} {'B/trans':>8} {'GB@200k':>8}")
        runs = []
        for name in configs:
            runs.append((name, *args.points))
            if args.native:
                c = named_config(name).obs
                if (c.num_object_points, c.num_background_points) != tuple(args.points):
                    runs.append((name, c.num_object_points, c.num_background_points))
        for name, no, nb in runs:
            reps = 1 if name == "paper" and dev.type == "cpu" else args.repeats
            r = bench(name, no, nb, dev, reps, args.set, peaks, args.layers, tuple(args.stored))
            print(f"{r['config']:<10} {r['points']:>8} {r['precision']:>5} {r['updates_per_s']:>7.2f} "
                  f"{r['s_per_update']:>7.3f} {r['sampling_s']:>6.3f} {r['network_s']:>6.3f} {r['optimiser_s']:>6.3f} "
                  f"{r['gflop']:>7.1f} {100 * r['peak_frac']:>5.1f}% {r['replay_bytes']:>8.0f} "
                  f"{r['replay_alloc_gb_200k']:>8.2f}", flush=True)
            if args.ab_compile:
                c = ab_compile(name, no, nb, dev, reps, args.set)
                print(f"    compiled networks: eager {c['eager_s']:.3f} s/update, compiled {c['compiled_s']:.3f} "
                      f"({c['eager_s'] / c['compiled_s']:.2f}x; warm-up with compile {c['warmup_s']:.0f} s)", flush=True)
            if args.layers:
                tot = sum(r["blocks"].values()) or 1.0
                print("    GFLOP by layer: " + ", ".join(f"{k} {v / 1e9:.1f} ({100 * v / tot:.0f}%)"
                                                         for k, v in sorted(r["blocks"].items())))
    print(f"done ({load()}); GB@200k = replay arrays allocated for 200k transitions "
          f"(B/trans counts 1.1 observations per transition: 10-step episodes)")


if __name__ == "__main__":
    main()
