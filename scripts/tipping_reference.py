"""Which engine's tipping is right for a policy's own pushes: each push of a closed-loop Drake episode
is executed again from the same pre-step pose in Drake at a finer step (the reference) and in the
MuJoCo twin, and the three are paired on whether the push turned the object over.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/tipping_reference.py --checkpoint models/checkpoints/single-6d \
        [--episodes 50] [--reference-time-step 0.002] [--out DIR]

Prints, for each pair of (Drake at the env's step, Drake at the reference step, twin): pushes that
turned the object over (>= 60 deg) in both / the first only / the second only / neither, with the
exact McNemar p-value. Pushes count when all three executed them (the pre-contact collision rule
can refuse one). `--out DIR` writes reference.json there.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--variant", default=None, help="default: the checkpoint's own")
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0, help="first episode seed (episode i uses seed + i)")
    ap.add_argument("--reference-time-step", type=float, default=0.002)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()

    from hacman_drake.envs import make_env
    from hacman_drake.task.summary import paired_counts
    from hacman_drake.twin.crosscheck import TURN_OVER_DEG, CrosscheckConfig, make_policy, replay, run_closed_loop

    cfg = CrosscheckConfig(policy="checkpoint", checkpoint=args.checkpoint, variant=args.variant, episodes=args.episodes)
    policy = make_policy(cfg)
    kw = dict(object_set=cfg.object_set)
    envs = {"drake": make_env(cfg.variant, seed=args.seed, engine="drake", **kw),
            "drake_ref": make_env(cfg.variant, seed=args.seed, engine="drake", drake_time_step=args.reference_time_step, **kw),
            "twin": make_env(cfg.variant, seed=args.seed, engine="mujoco", **kw)}
    turns = []  # per push: turn-over in drake, drake_ref, twin
    try:
        for i in range(args.episodes):
            ep = run_closed_loop(envs["drake"], "drake", args.seed + i, policy)
            ref, twin = replay(envs["drake_ref"], ep, "resync"), replay(envs["twin"], ep, "resync")
            turns += [(s.turn_over_deg, a.turn_over_replay_deg, b.turn_over_replay_deg)
                      for s, a, b in zip(ep.steps, ref, twin) if s.executed and a.executed_replay and b.executed_replay]
            print(f"episode {i + 1}/{args.episodes}: {len(turns)} pushes executed in all three", flush=True)
    finally:
        for env in envs.values():
            env.close()
    t = np.array(turns, float).reshape(-1, 3) >= TURN_OVER_DEG
    names = ["drake", f"drake {args.reference_time_step * 1e3:g} ms", "twin"]
    out = {"checkpoint": args.checkpoint, "variant": cfg.variant, "object_set": cfg.object_set, "episodes": args.episodes,
           "seeds": [args.seed, args.seed + args.episodes - 1], "turn_over_deg": TURN_OVER_DEG, "pushes": len(t),
           "turned_over": {n: int(t[:, k].sum()) for k, n in enumerate(names)}, "pairs": {}}
    print(f"{len(t)} pushes; turned over (>= {TURN_OVER_DEG:.0f} deg): "
          + ", ".join(f"{n} {v}" for n, v in out["turned_over"].items()))
    for i, j in ((0, 1), (0, 2), (1, 2)):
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
