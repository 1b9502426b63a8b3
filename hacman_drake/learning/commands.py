"""`hacman-drake train` and `hacman-drake eval` (registered by hacman_drake.cli)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import yaml


def _default_device() -> str:
    import torch

    return "cuda" if torch.cuda.is_available() else "cpu"


def _kv(items: list[str]) -> dict:
    out = {}
    for item in items:
        if "=" not in item:
            raise SystemExit(f"--env-opt {item!r} must look like key=value")
        k, v = item.split("=", 1)
        out[k] = yaml.safe_load(v)
    return out


def add_parser(subparsers) -> None:
    t = subparsers.add_parser("train", help="train HACMan (hybrid TD3 with actor/critic maps)")
    t.add_argument("--variant", default="single-planar", help="env variant (hacman_drake.envs.VARIANTS)")
    t.add_argument("--steps", type=int, default=None, help="total env steps (default: the config's)")
    t.add_argument("--workers", type=int, default=None, help="env worker processes")
    t.add_argument("--out", required=True, help="run folder (logs, checkpoints)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--device", choices=["cpu", "cuda"], default=None, help="default: cuda when present")
    t.add_argument("--resume", action="store_true", help="continue the run in --out from its latest checkpoint")
    t.add_argument("--config", default=None,
                   help="named config (paper|cpu-small; default paper on CUDA, cpu-small on CPU) or a YAML file")
    t.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="config override, e.g. --set algo.initial_steps=500 (repeatable)")
    t.add_argument("--ablation", default=None, help="greedy | random-location | no-actor-map (configs.ABLATIONS)")
    t.add_argument("--env-opt", action="append", default=[], metavar="KEY=VALUE", help="make_env override")
    t.add_argument("--in-process", action="store_true", help="run envs in this process (fast toy envs)")
    t.add_argument("--max-minutes", type=float, default=None, help="stop with a checkpoint after this wall time")
    t.add_argument("--no-progress", action="store_true")
    t.set_defaults(func=run_train)

    e = subparsers.add_parser("eval", help="evaluate a checkpoint: success rate, per-category table, histogram")
    e.add_argument("--checkpoint", required=True, help="checkpoint folder, its weights.pt, or a run folder")
    e.add_argument("--variant", default=None, help="env variant (default: the one it was trained on)")
    e.add_argument("--split", default=None, choices=["train", "unseen-instance", "unseen-category"],
                   help="object set (passed to the env as object_set=...)")
    e.add_argument("--episodes", type=int, default=100)
    e.add_argument("--max-steps", type=int, default=None, help="episode length (passed to the env as max_steps)")
    e.add_argument("--workers", type=int, default=2)
    e.add_argument("--seed", type=int, default=12345)
    e.add_argument("--device", choices=["cpu", "cuda"], default=None)
    e.add_argument("--out", default=None, help="results folder (default: <checkpoint>/eval-<variant>-<split>)")
    e.add_argument("--env-opt", action="append", default=[], metavar="KEY=VALUE")
    e.add_argument("--goal-source", choices=["ground_truth", "registration"], default=None,
                   help="goal flow from ground truth (default) or point-cloud registration; with registration "
                        "both flow success and actual success are reported")
    e.add_argument("--in-process", action="store_true")
    e.set_defaults(func=run_eval)


def _load_cfg(name: str | None, device: str):
    from hacman_drake.learning.configs import load_config, named_config

    if name is None:
        name = "paper" if device == "cuda" else "cpu-small"
    if name.endswith((".yaml", ".yml")) or Path(name).is_file():
        return load_config(name)
    return named_config(name)


def run_train(args: argparse.Namespace) -> int:
    from hacman_drake.learning.checkpoint import CheckpointError
    from hacman_drake.learning.configs import apply_overrides, load_config
    from hacman_drake.learning.train import RunOptions, Trainer

    device = args.device or _default_device()
    out = Path(args.out)
    if args.resume:
        if not (out / "config.yaml").exists():
            print(f"hacman-drake train: nothing to resume in {out} (no config.yaml)", file=sys.stderr)
            return 2
        cfg = load_config(out / "config.yaml")
    else:
        if (out / "checkpoints" / "latest.json").exists():
            print(f"hacman-drake train: {out} already holds a run; pass --resume or choose another --out",
                  file=sys.stderr)
            return 2
        from hacman_drake.learning.configs import ABLATIONS

        if args.ablation and args.ablation not in ABLATIONS:
            print(f"hacman-drake train: unknown ablation {args.ablation!r}; known: {sorted(ABLATIONS)}", file=sys.stderr)
            return 2
        try:
            cfg = apply_overrides(_load_cfg(args.config, device), ABLATIONS.get(args.ablation, []) + args.set)
        except (ValueError, KeyError) as err:
            print(f"hacman-drake train: {err}", file=sys.stderr)
            return 2
    opts = RunOptions(variant=args.variant, out_dir=out, seed=args.seed, device=device, total_steps=args.steps,
                      num_workers=args.workers, env_overrides=_kv(args.env_opt), processes=not args.in_process,
                      max_minutes=args.max_minutes, progress=not args.no_progress)
    try:
        summary = Trainer(cfg, opts, resume=args.resume).run()
    except CheckpointError as err:
        print(f"hacman-drake train: {err}", file=sys.stderr)
        return 2
    print(json.dumps(summary))
    return 0


def run_eval(args: argparse.Namespace) -> int:
    import numpy as np

    from hacman_drake.learning.checkpoint import CheckpointError, load_policy, resolve
    from hacman_drake.learning.collect import make_collector
    from hacman_drake.learning.evaluate import format_table, run_episodes, summarize, write_report
    from hacman_drake.learning.location_policy import HybridPolicy

    device = args.device or _default_device()
    try:
        folder = resolve(args.checkpoint)
        agent, cfg, meta = load_policy(folder, device)
    except CheckpointError as err:
        print(f"hacman-drake eval: {err}", file=sys.stderr)
        return 2
    variant = args.variant or meta.get("variant") or "single-planar"
    overrides = dict(meta.get("env_overrides") or {})
    overrides.update(_kv(args.env_opt))
    if args.split:
        overrides["object_set"] = args.split
    if args.max_steps:
        overrides["max_steps"] = args.max_steps
    if args.goal_source is not None:
        overrides["goal_source"] = args.goal_source
    collector = make_collector(variant, min(args.workers, args.episodes), args.seed, overrides,
                               processes=not args.in_process)
    try:
        records = run_episodes(HybridPolicy(agent, cfg.network, cfg.algo), collector, cfg.obs, args.episodes,
                               np.random.default_rng(args.seed))
    finally:
        collector.close()
    summary = summarize(records)
    summary.update({"checkpoint": str(folder), "variant": variant, "split": args.split or "train",
                    "env_overrides": overrides, "trained_steps": meta.get("step")})
    out = Path(args.out or folder / f"eval-{variant}-{args.split or 'train'}")
    write_report(records, summary, out, title=f"{variant} {args.split or 'train'}: success "
                 f"{summary['success_rate']:.2f} ({summary['episodes']} ep)")
    print(format_table(summary))
    if overrides.get("goal_source") == "registration":
        alo, ahi = summary["actual_ci95"]
        print(f"flow success {summary['success_rate']:.3f}, actual success {summary['actual_success_rate']:.3f} "
              f"(95% CI {alo:.3f}-{ahi:.3f})")
    print(f"success {summary['success_rate']:.3f} (95% CI {summary['ci95'][0]:.3f}-{summary['ci95'][1]:.3f}), "
          f"results in {out}")
    return 0
