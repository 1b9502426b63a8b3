"""`hacman-drake crosscheck`: the same episodes in Drake and the MuJoCo twin, open and closed loop."""

from __future__ import annotations

import argparse
import os
import shlex
import sys

from hacman_drake.cli_args import RUNS_DIR, env_opts, out_dir, positive_int


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "crosscheck",
        help="run the same episodes in Drake and the MuJoCo twin; report divergence and success",
        description=__doc__,
    )
    who = p.add_mutually_exclusive_group()
    who.add_argument("--checkpoint", type=str, default=None, help="greedy policy from a HACMan checkpoint folder")
    who.add_argument("--policy", choices=["scripted", "random"], default=None,
                     help="scripted push policy (default), or seeded random pushes (long episodes)")
    p.add_argument("--object-set", default=None,
                   help="object set (default: the one the variant trains on: the cube for single-*, the train split for all-6d)")
    p.add_argument("--episodes", type=positive_int, default=20)
    p.add_argument("--variant", default=None,
                   help="task variant (default: the checkpoint's own, from its meta.json; else single-planar)")
    p.add_argument("--closed-loop-only", action="store_true",
                   help="only the closed-loop episodes in both engines (no open-loop replays; ~4x faster)")
    p.add_argument("--replay-modes", nargs="+", default=None, choices=("command", "resync", "action"),
                   help="open-loop replays to run: command, resync (the same push from the same pose; pairs "
                        "turn-overs per push), action (default: all three)")
    p.add_argument("--seed", type=int, default=0, help="first episode seed (episode i uses seed + i)")
    p.add_argument("--env-opt", action="append", default=[], metavar="KEY=VALUE",
                   help="env override for both engines, e.g. scene_objects=5 for a cluttered bin (repeatable)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="run the checkpoint's weights at another observation in both engines (the keys eval --set "
                        "takes), e.g. obs.map_subsamples=32")
    p.add_argument("--out", type=out_dir, default=RUNS_DIR / "crosscheck",
                   help="report folder (default runs/crosscheck; the shipped one is models/crosscheck)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from hacman_drake.twin.crosscheck import CrosscheckConfig, run_crosscheck, write_report

    config = CrosscheckConfig(
        variant=args.variant,
        object_set=args.object_set,
        episodes=args.episodes,
        seed=args.seed,
        policy="checkpoint" if args.checkpoint else (args.policy or "scripted"),
        checkpoint=args.checkpoint,
        observation=tuple(args.set),
        env_overrides=env_opts(args.env_opt),
        replays=not args.closed_loop_only,
        **({"replay_modes": tuple(args.replay_modes)} if args.replay_modes else {}),
    )
    if config.observation and config.policy != "checkpoint":
        print("crosscheck: --set applies to a --checkpoint policy", file=sys.stderr)
        return 2
    if config.episodes < 1:
        print("crosscheck: --episodes must be at least 1", file=sys.stderr)
        return 2
    try:
        result = run_crosscheck(config)
    except (RuntimeError, ValueError, KeyError, FileNotFoundError) as err:
        print(f"crosscheck: {err}", file=sys.stderr)
        return 1
    command = "hacman-drake " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:2] == ["crosscheck"] else "hacman-drake crosscheck"
    paths = write_report(result, args.out, command)
    print(paths["md"].read_text())
    print(f"wrote {', '.join(str(p) for p in paths.values())}")
    return 0
