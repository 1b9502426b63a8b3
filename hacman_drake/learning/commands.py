"""`hacman-drake train` and `hacman-drake eval` (registered by hacman_drake.cli)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


from hacman_drake.cli_args import RUNS_DIR, check_out_dir, env_opts, out_dir, positive_float, positive_int


def _default_device() -> str:
    import torch

    return "cuda" if torch.cuda.is_available() else "cpu"


def add_parser(subparsers) -> None:
    t = subparsers.add_parser("train", help="train HACMan (hybrid TD3 with actor/critic maps)")
    t.add_argument("--variant", default=None,
                   help="env variant (hacman_drake.envs.VARIANTS; default single-planar, or the resumed run's)")
    t.add_argument("--steps", type=positive_int, default=None, help="total env steps (default: the config's)")
    t.add_argument("--workers", type=positive_int, default=None, help="env worker processes")
    t.add_argument("--out", type=out_dir, required=True, help="run folder (logs, checkpoints)")
    t.add_argument("--seed", type=int, default=None, help="default 0, or the resumed run's")
    t.add_argument("--device", choices=["cpu", "cuda"], default=None, help="default: cuda when present")
    t.add_argument("--resume", action="store_true",
                   help="continue the run in --out from its latest checkpoint, with its recorded variant, "
                        "seed, config and env options")
    t.add_argument("--init-from", metavar="CHECKPOINT", default=None,
                   help="a new run that starts from this checkpoint's networks and optimiser state, with its "
                        "config unless --config is given (counters start at 0; add --set algo.initial_steps=0 "
                        "to act with the loaded policy from the first step)")
    t.add_argument("--init-buffer", action="store_true",
                   help="with --init-from: also its replay buffer (valid experience when only the start "
                        "distribution differs, e.g. single-6d-fixed-init -> single-6d)")
    t.add_argument("--config", default=None,
                   help="named config (paper|cpu|cpu-small; default paper on CUDA, cpu on CPU) or a YAML file")
    t.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="config override, e.g. --set algo.initial_steps=500 (repeatable)")
    t.add_argument("--ablation", default=None,
                   help="method other than HACMan: greedy | random-location | no-actor-map | goal-pc | goal-transform "
                        "| global-query | regress-location | regress-location-state | no-location | no-location-state "
                        "| 6d-motion | 6d-contact | contact-offset | push-poke | regress-location-6d-motion (configs.ABLATIONS; "
                        "the baselines set the env's action mode and state observation themselves)")
    t.add_argument("--env-opt", action="append", default=[], metavar="KEY=VALUE",
                   help="make_env override, e.g. motion=6d, contact=6d, contact_offset=true, primitives=[push,poke]")
    t.add_argument("--max-steps", type=positive_int, default=None,
                   help="episode length (default: the variant's, 10; recorded in the run's meta)")
    t.add_argument("--in-process", action="store_true", help="run envs in this process (fast toy envs)")
    t.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="env workers as Ray actors: 'local' (this machine's Ray) or a Ray cluster address")
    t.add_argument("--max-minutes", type=positive_float, default=None,
                   help="stop with a checkpoint after this wall time")
    t.add_argument("--no-progress", action="store_true")
    t.set_defaults(func=run_train)

    s = subparsers.add_parser("ship", help="copy a run's checkpoint into a folder to commit (weights at the top, "
                                           "resumable, without its replay buffer unless --with-buffer)")
    s.add_argument("--run", required=True, help="run folder (as given to train --out)")
    s.add_argument("--out", type=out_dir, required=True, help="new folder, e.g. models/checkpoints/<variant>")
    s.add_argument("--step", type=int, default=None, help="which ckpt-<step> (default: the run's latest)")
    s.add_argument("--with-buffer", action="store_true", help="also copy the replay buffer (buffer.npz)")
    s.set_defaults(func=run_ship)

    e = subparsers.add_parser("eval", help="evaluate a checkpoint: success rate, per-category table, histogram")
    e.add_argument("--checkpoint", required=True, help="checkpoint folder, its weights.pt, or a run folder")
    e.add_argument("--variant", default=None, help="env variant (default: the one it was trained on)")
    e.add_argument("--split", default=None, choices=["train", "unseen-instance", "unseen-category"],
                   help="evaluation split (default: the set the variant trains on); the cylindrical variants "
                        "evaluate on that split's cylindrical subset")
    e.add_argument("--episodes", type=positive_int, default=100)
    e.add_argument("--max-steps", type=positive_int, default=None,
                   help="episode length (passed to the env as max_steps)")
    e.add_argument("--workers", type=positive_int, default=2)
    e.add_argument("--seed", type=int, default=12345)
    e.add_argument("--device", choices=["cpu", "cuda"], default=None)
    e.add_argument("--out", type=out_dir, default=None,
                   help="results folder (default: runs/eval-<checkpoint>-<variant>-<object set>)")
    e.add_argument("--env-opt", action="append", default=[], metavar="KEY=VALUE")
    e.add_argument("--goal-source", choices=["ground_truth", "registration"], default=None,
                   help="goal flow from ground truth (default) or point-cloud registration; with registration "
                        "both flow success and actual success are reported")
    e.add_argument("--in-process", action="store_true")
    e.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="run the weights at another observation: point counts or sampling plan "
                        "(obs.num_object_points, network.backbone.sa1_ratio, ...), or act on the mean of several "
                        "subsamples' maps (obs.map_subsamples=32); the results folder says so")
    e.set_defaults(func=run_eval)

    c = subparsers.add_parser("compare", help="compare two evals of the same episodes (same --seed, --episodes "
                                              "and --workers) episode by episode: exact McNemar test; several "
                                              "pairs (one per seed) are pooled")
    c.add_argument("evals", nargs="+", metavar="EVAL",
                   help="eval results folders (holding episodes.json), in pairs A B [A B ...]: the two of a pair "
                        "ran the same episodes")
    c.set_defaults(func=run_compare)


def _load_cfg(name: str | None, device: str):
    from hacman_drake.learning.configs import load_config, named_config

    if name is None:
        name = "paper" if device == "cuda" else "cpu"
    if name.endswith((".yaml", ".yml")) or Path(name).is_file():
        return load_config(name)
    return named_config(name)


def _fail(command: str, msg: str) -> int:
    print(f"hacman-drake {command}: {msg}", file=sys.stderr)
    return 2


def _resume_settings(args: argparse.Namespace, out: Path) -> tuple[dict, str | None]:
    """(the run's recorded variant, seed and env options; an error message for a conflicting flag)."""
    from hacman_drake.envs import episode_steps
    from hacman_drake.learning.checkpoint import load_checkpoint_config

    _, _, meta = load_checkpoint_config(out, prefer="latest")
    rec = {"variant": meta.get("variant"), "seed": meta.get("seed"), "env_overrides": meta.get("env_overrides") or {},
           "total_steps": meta.get("total_steps"), "num_workers": meta.get("num_workers")}
    if rec["variant"] is None or rec["seed"] is None:
        return rec, f"the latest checkpoint in {out} does not record its variant and seed; cannot resume safely"
    given = {"--variant": (args.variant, rec["variant"]), "--seed": (args.seed, rec["seed"]),
             "--env-opt": (env_opts(args.env_opt) if args.env_opt else None, rec["env_overrides"]),
             "--max-steps": (args.max_steps, episode_steps(rec["variant"], rec["env_overrides"]))}
    for flag, (value, recorded) in given.items():
        if value is not None and value != recorded:
            return rec, (f"--resume continues the run recorded in {out} ({flag.lstrip('-')} {recorded!r}); "
                         f"{flag} {value!r} conflicts with it. Drop the flag, or start a new run with another --out")
    from hacman_drake.learning.configs import RUNTIME_KEYS, overrides_outside

    learning_sets = overrides_outside(args.set, RUNTIME_KEYS)
    for flag, value in (("--config", args.config), ("--set", learning_sets), ("--ablation", args.ablation),
                        ("--init-from", args.init_from)):
        if value:
            return rec, (f"--resume keeps the config recorded in {out / 'config.yaml'}; {flag} cannot change it "
                         f"(--set may change only {', '.join(RUNTIME_KEYS)}). "
                         "Drop the flag, or start a new run with another --out")
    return rec, None


def run_train(args: argparse.Namespace) -> int:
    from hacman_drake.envs import VARIANTS
    from hacman_drake.learning.checkpoint import CheckpointError
    from hacman_drake.learning.configs import apply_overrides, load_config
    from hacman_drake.learning.train import RunOptions, Trainer

    device = args.device or _default_device()
    out = Path(args.out)
    if args.resume:
        if not (out / "config.yaml").exists():
            return _fail("train", f"nothing to resume in {out} (no config.yaml)")
        try:
            cfg = load_config(out / "config.yaml", complete=True)
            rec, conflict = _resume_settings(args, out)
        except (CheckpointError, ValueError) as err:
            return _fail("train", str(err))
        if conflict:
            return _fail("train", conflict)
        if args.set:  # runtime keys only (checked above); later resumes keep them
            from hacman_drake.learning.configs import save_config

            cfg = apply_overrides(cfg, args.set)
            save_config(cfg, out / "config.yaml")
            print(f"hacman-drake train: resuming with {', '.join(args.set)}", file=sys.stderr)
        variant, seed, env_overrides = rec["variant"], rec["seed"], rec["env_overrides"]
        # the recorded budget and worker count unless given (checkpoints before they were recorded: the config's)
        args.steps = args.steps or rec["total_steps"]
        args.workers = args.workers or rec["num_workers"]
    else:
        if (out / "checkpoints" / "latest.json").exists():
            return _fail("train", f"{out} already holds a run; pass --resume or choose another --out")
        from hacman_drake.learning.configs import ABLATIONS

        if args.ablation and args.ablation not in ABLATIONS:
            return _fail("train", f"unknown ablation {args.ablation!r}; known: {sorted(ABLATIONS)}")
        if args.init_buffer and not args.init_from:
            return _fail("train", "--init-buffer needs --init-from CHECKPOINT")
        try:
            if args.init_from and args.config is None:  # the networks it holds are sized by its config
                from hacman_drake.learning.checkpoint import load_checkpoint_config

                base = load_checkpoint_config(args.init_from, prefer="latest")[1]
            else:
                base = _load_cfg(args.config, device)
            cfg = apply_overrides(base, ABLATIONS.get(args.ablation, []) + args.set)
        except (ValueError, KeyError, OSError, CheckpointError) as err:
            return _fail("train", str(err))
        variant, seed, env_overrides = args.variant or "single-planar", args.seed or 0, env_opts(args.env_opt)
        if args.max_steps:
            env_overrides["max_steps"] = args.max_steps
    if variant not in VARIANTS:
        return _fail("train", f"unknown variant {variant!r}; known: {sorted(VARIANTS)}")
    opts = RunOptions(variant=variant, out_dir=out, seed=seed, device=device, total_steps=args.steps,
                      num_workers=args.workers, env_overrides=env_overrides, processes=not args.in_process,
                      ray_address=args.ray,
                      max_minutes=args.max_minutes, progress=not args.no_progress,
                      init_from=Path(args.init_from) if args.init_from else None,  # refused on --resume above
                      init_buffer=args.init_buffer)
    try:
        summary = Trainer(cfg, opts, resume=args.resume).run()
    except CheckpointError as err:
        return _fail("train", str(err))
    print(json.dumps(summary))
    if summary.get("interrupted"):
        print(f"hacman-drake train: interrupted at step {summary['env_steps']}; checkpoint written. Continue with "
              f"`hacman-drake train --resume --out {out}`", file=sys.stderr)
        return 130
    return 0


def run_ship(args: argparse.Namespace) -> int:
    from hacman_drake.learning.checkpoint import CheckpointError, ship

    try:
        out = ship(args.run, args.out, step=args.step, with_buffer=args.with_buffer)
    except CheckpointError as err:
        return _fail("ship", str(err))
    meta = json.loads((out / "meta.json").read_text())
    print(f"shipped {args.run} step {meta['step']} ({meta['variant']}) to {out}; buffer "
          f"{'included' if meta['buffer_saved'] else 'left out (a resume refills it)'}; resume with "
          f"`cp -r {out} runs/NAME && hacman-drake train --resume --out runs/NAME`")
    return 0


def run_eval(args: argparse.Namespace) -> int:
    import numpy as np

    from hacman_drake.envs import VARIANTS, variant_object_set
    from hacman_drake.learning.checkpoint import CheckpointError, load_policy, resolve
    from hacman_drake.learning.collect import make_collector
    from hacman_drake.learning.runtime import machine_summary
    from hacman_drake.learning.evaluate import (add_subset_row, add_turn_over_rows, format_table, run_episodes,
                                                success_within_steps, summarize, write_report)
    from hacman_drake.learning.agents import env_options, make_policy
    from hacman_drake.objects.dataset import common_categories, object_set_for_split, object_set_members

    device = args.device or _default_device()
    try:
        folder = resolve(args.checkpoint)
        agent, cfg, meta = load_policy(folder, device, observation=args.set)
    except CheckpointError as err:
        return _fail("eval", str(err))
    variant = args.variant or meta.get("variant") or "single-planar"
    if variant not in VARIANTS:
        return _fail("eval", f"unknown variant {variant!r}; known: {sorted(VARIANTS)}")
    overrides = dict(meta.get("env_overrides") or {})
    overrides.update(env_opts(args.env_opt))
    from hacman_drake.learning.configs import sync_action

    try:  # the env must take the actions the networks were sized for (App. C options, primitives)
        synced, overrides = sync_action(cfg, overrides)
    except ValueError as err:
        return _fail("eval", f"--env-opt: {err}")
    if synced.action != cfg.action:
        return _fail("eval", f"the checkpoint was trained with action layout {cfg.action.layout}; --env-opt "
                             f"asks for {synced.action.layout}")
    try:
        overrides = env_options(cfg, overrides)  # a baseline's action mode (and state observation)
    except ValueError as err:
        return _fail("eval", str(err))
    train_set = overrides.get("object_set") or variant_object_set(variant)
    if args.split:
        overrides["object_set"] = object_set_for_split(train_set, args.split)
    object_set = overrides.get("object_set") or train_set
    if args.max_steps:
        overrides["max_steps"] = args.max_steps
    if args.goal_source is not None:
        overrides["goal_source"] = args.goal_source
    from hacman_drake.envs import episode_steps

    max_steps = episode_steps(variant, overrides)
    suffix = "" if max_steps == 10 else f"-{max_steps}steps"  # a result says its episode length
    if args.set:  # and the observation it ran at, when not the trained one
        suffix += f"-obs{cfg.obs.num_object_points}+{cfg.obs.num_background_points}"
    out = Path(args.out) if args.out else RUNS_DIR / f"eval-{folder.name}-{variant}-{object_set}{suffix}"
    problem = check_out_dir(out)
    if problem:
        return _fail("eval", problem)
    collector = make_collector(variant, min(args.workers, args.episodes), args.seed, overrides,
                               processes=not args.in_process)
    try:
        records = run_episodes(make_policy(agent, cfg), collector, cfg.obs, args.episodes,
                               np.random.default_rng(args.seed))
    finally:
        collector.close()
    summary = summarize(records)
    common = common_categories(object_set)
    ran_on_the_set = set(object_set_members(object_set)) >= {r["object"].split("@")[0] for r in records if "object" in r}
    if common is not None and ran_on_the_set:  # the paper's Table 3 "common categories" row (not for the toy); names carry "@<scale>"
        add_subset_row(summary, records, common, f"{object_set} (common categories)")
    add_turn_over_rows(summary, records)
    summary["success_within_steps"] = success_within_steps(records, max_steps)
    summary.update({"checkpoint": str(folder), "variant": variant, "split": object_set, "max_steps": max_steps,
                    "env_overrides": overrides, "trained_steps": meta.get("step"),
                    # what makes two evals the same episodes (`compare` checks it), and the observation
                    "seed": args.seed, "workers": collector.num_envs, "observation_overrides": args.set,
                    "decision_rule": cfg.obs.decision_rule, "machine": machine_summary()})
    write_report(records, summary, out, title=f"{variant} {object_set}: success "
                 f"{summary['success_rate']:.2f} ({summary['episodes']} ep)")
    print(format_table(summary))
    if overrides.get("goal_source") == "registration":
        alo, ahi = summary["actual_ci95"]
        print(f"flow success {summary['success_rate']:.3f}, actual success {summary['actual_success_rate']:.3f} "
              f"(95% CI {alo:.3f}-{ahi:.3f})")
    if max_steps > 10:
        print(f"success within 10 steps {summary['success_within_steps'][9]:.3f} (the same episodes)")
    print(f"success {summary['success_rate']:.3f} (95% CI {summary['ci95'][0]:.3f}-{summary['ci95'][1]:.3f}), "
          f"results in {out}")
    return 0


def run_compare(args: argparse.Namespace) -> int:
    import json

    from hacman_drake.learning.evaluate import paired_comparison
    from hacman_drake.task.summary import mcnemar_exact

    if len(args.evals) % 2:
        return _fail("compare", f"give eval folders in pairs A B [A B ...]; got {len(args.evals)}")
    runs = []
    for d in map(Path, args.evals):
        try:
            records = json.loads((d / "episodes.json").read_text())
            summary = json.loads((d / "results.json").read_text()) if (d / "results.json").exists() else {}
        except (OSError, ValueError) as err:
            return _fail("compare", f"{d}: no readable episodes.json ({err})")
        runs.append((d, records, summary))
    pooled = {"episodes": 0, "both": 0, "a_only": 0, "b_only": 0, "neither": 0}
    machines = set()
    for (da, ra, sa), (db, rb, sb) in zip(runs[::2], runs[1::2]):
        for key in ("variant", "split", "max_steps", "seed", "workers"):
            if key in sa and key in sb and sa[key] != sb[key]:
                return _fail("compare", f"{da} and {db} differ in {key} ({sa[key]!r} vs {sb[key]!r}): "
                                        "not the same episodes")
        try:
            c = paired_comparison(ra, rb)
        except ValueError as err:
            return _fail("compare", f"{da} vs {db}: {err}")
        _print_paired(f"A {da}", f"B {db}", c)
        for key in pooled:
            pooled[key] += c[key]
        machines |= {s.get("machine", {}).get("cpu") for s in (sa, sb)} - {None}
    if len(runs) > 2:
        pooled["mcnemar_p"] = mcnemar_exact(pooled["a_only"], pooled["b_only"])
        print(f"pooled over {len(runs) // 2} pairs:")
        _print_paired("A", "B", pooled)
    if len(machines) > 1:  # the same episodes, but float results may differ a little across CPUs
        print(f"note: the evals ran on different CPUs ({', '.join(sorted(map(repr, machines)))}); a policy "
              "evaluated twice can differ in a few episodes across machines (learning/README.md, Repeatability)")
    return 0


def _print_paired(label_a: str, label_b: str, c: dict) -> None:
    n = c["episodes"]
    ka, kb = c["both"] + c["a_only"], c["both"] + c["b_only"]
    print(f"{label_a}: {ka}/{n} = {ka / n:.3f}\n{label_b}: {kb}/{n} = {kb / n:.3f}")
    print(f"same {n} episodes: both succeed {c['both']}, A only {c['a_only']}, B only {c['b_only']}, "
          f"neither {c['neither']}; exact McNemar p = {c['mcnemar_p']:.3g}")
