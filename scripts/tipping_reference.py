"""Which engine's tipping is right for a policy's own pushes: each push of a closed-loop Drake episode
is executed again from the same pre-step pose in Drake at a finer step (the reference) and in the
MuJoCo twin, and the three are paired on whether the push turned the object over.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/tipping_reference.py --checkpoint models/checkpoints/single-6d \
        [--episodes 50] [--reference 0.002 --reference 0.002:1e9 ...] [--out DIR]

Each `--reference STEP[:MODULUS]` is a Drake setting to replay in: the plant's step in s and,
optionally, the object's hydroelastic modulus in Pa (default: the SDF's 1e7). Prints, for each pair
of (Drake as the env runs it, each reference, twin): pushes that turned the object over (>= 60 deg)
in both / the first only / the second only / neither, with the exact McNemar p-value. Pushes count
when every engine executed them (the pre-contact collision rule can refuse one). `--out DIR` writes
reference.json there.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def parse_reference(text: str) -> tuple[float, float | None]:
    step, _, modulus = text.partition(":")
    return float(step), (float(modulus) if modulus else None)


def reference_name(step: float, modulus: float | None) -> str:
    return f"drake {step * 1e3:g} ms" + (f" E {modulus:.0e}" if modulus is not None else "")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--variant", default=None, help="default: the checkpoint's own")
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0, help="first episode seed (episode i uses seed + i)")
    ap.add_argument("--reference", action="append", type=parse_reference, default=None,
                    help="STEP[:MODULUS], repeatable (default: 0.002)")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()

    from hacman_drake.envs import make_env
    from hacman_drake.task.summary import paired_counts
    from hacman_drake.twin.crosscheck import TURN_OVER_DEG, CrosscheckConfig, make_policy, replay, run_closed_loop

    cfg = CrosscheckConfig(policy="checkpoint", checkpoint=args.checkpoint, variant=args.variant, episodes=args.episodes)
    policy = make_policy(cfg)
    kw = dict(object_set=cfg.object_set)
    references = args.reference or [(0.002, None)]
    names = ["drake"] + [reference_name(*r) for r in references] + ["twin"]
    drake = make_env(cfg.variant, seed=args.seed, engine="drake", **kw)
    replays = [make_env(cfg.variant, seed=args.seed, engine="drake", drake_time_step=step, drake_object_modulus=modulus, **kw)
               for step, modulus in references] + [make_env(cfg.variant, seed=args.seed, engine="mujoco", **kw)]
    turns = []  # per push: turn-over in each of `names`
    try:
        for i in range(args.episodes):
            ep = run_closed_loop(drake, "drake", args.seed + i, policy)
            again = [replay(env, ep, "resync") for env in replays]
            turns += [(s.turn_over_deg, *(r.turn_over_replay_deg for r in rs))
                      for s, *rs in zip(ep.steps, *again) if s.executed and all(r.executed_replay for r in rs)]
            print(f"episode {i + 1}/{args.episodes}: {len(turns)} pushes executed in all {len(names)}", flush=True)
    finally:
        for env in (drake, *replays):
            env.close()
    t = np.array(turns, float).reshape(-1, len(names)) >= TURN_OVER_DEG
    out = {"checkpoint": args.checkpoint, "variant": cfg.variant, "object_set": cfg.object_set, "episodes": args.episodes,
           "seeds": [args.seed, args.seed + args.episodes - 1], "turn_over_deg": TURN_OVER_DEG,
           "references": [{"time_step": st, "object_hydroelastic_modulus": m} for st, m in references], "pushes": len(t),
           "turned_over": {n: int(t[:, k].sum()) for k, n in enumerate(names)}, "pairs": {}}
    print(f"{len(t)} pushes; turned over (>= {TURN_OVER_DEG:.0f} deg): "
          + ", ".join(f"{n} {v}" for n, v in out["turned_over"].items()))
    for i, j in itertools.combinations(range(len(names)), 2):
        c = paired_counts(t[:, i], t[:, j])
        row = dict(both=c["both"], first_only=c["a_only"], second_only=c["b_only"], neither=c["neither"],
                   mcnemar_p=c["mcnemar_p"])
        out["pairs"][f"{names[i]} | {names[j]}"] = row
        print(f"  {names[i]} vs {names[j]}: both {row['both']}, {names[i]} only {row['first_only']}, {names[j]} only "
              f"{row['second_only']}, neither {row['neither']}; exact McNemar p = {row['mcnemar_p']:.3g}")
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "reference.json").write_text(json.dumps(out, indent=1))
        print(f"wrote {args.out / 'reference.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
