"""How much one learner subsample moves a checkpoint's critic map: the case for `obs.map_subsamples`.

    .venv/bin/python scripts/map_noise.py --checkpoint models/checkpoints/single-6d --observations 40 --subsamples 32

For each of `--observations` episode starts of the checkpoint's variant (env seed `--seed`, reset
after reset), the critic map is scored at every observed object point with each of `--subsamples`
learner subsamples as context (as `obs.dense_map` does). Prints, averaged over the observations:
how often one map's argmax is the mean map's, the share of points the mean map ranks above one
map's pick, the mean-map value one map's pick gives up, and the spread of a point's Q across
subsamples over the spread of the mean map across points. One process, one thread, a few seconds
per observation; read-only.
"""

from __future__ import annotations

import argparse
import dataclasses
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def map_noise(checkpoint: str, observations: int, subsamples: int, seed: int) -> dict[str, float]:
    import torch

    torch.set_num_threads(1)
    from hacman_drake.envs import make_env
    from hacman_drake.learning.agents import make_policy
    from hacman_drake.learning.checkpoint import load_policy, resolve
    from hacman_drake.learning.observations import stack, to_learner_obs

    agent, cfg, meta = load_policy(resolve(checkpoint), "cpu")
    dense = dataclasses.replace(cfg, obs=dataclasses.replace(cfg.obs, dense_map=True))
    policy = make_policy(agent, dense)
    env = make_env(meta.get("variant") or "single-6d", seed=seed)
    rng = np.random.default_rng(seed)
    rows = []
    try:
        for k in range(observations):
            obs, _ = env.reset(seed=seed if k == 0 else None)
            subs = [to_learner_obs(obs, dense.obs, rng) for _ in range(subsamples)]
            n = int((subs[0]["query_valid"] > 0.5).sum())  # the env's object points, first in the queries
            q_mn = np.stack([policy.maps_at_queries(stack([s]))[0][0, :n] for s in subs])
            mean_n = q_mn.mean(0)
            best, picks = int(mean_n.argmax()), q_mn.argmax(1)
            rows.append((np.mean(picks == best), np.mean([(mean_n > mean_n[j]).mean() for j in picks]),
                         np.mean(mean_n[best] - mean_n[picks]), q_mn.std(0).mean() / mean_n.std()))
    finally:
        env.close()
    same, above, lost, spread = np.mean(rows, axis=0)
    return {"observations": observations, "subsamples": subsamples, "one_map_pick_is_mean_argmax": float(same),
            "points_ranked_above_one_map_pick": float(above), "mean_q_given_up": float(lost),
            "q_spread_across_subsamples_over_across_points": float(spread)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--checkpoint", default="models/checkpoints/single-6d")
    p.add_argument("--observations", type=int, default=40)
    p.add_argument("--subsamples", type=int, default=32)
    p.add_argument("--seed", type=int, default=4242)
    a = p.parse_args()
    r = map_noise(a.checkpoint, a.observations, a.subsamples, a.seed)
    print(f"{a.checkpoint}: {r['observations']} episode starts, {r['subsamples']} subsamples each")
    print(f"  one map's argmax is the mean map's:              {r['one_map_pick_is_mean_argmax']:.3f}")
    print(f"  points the mean map ranks above one map's pick:  {r['points_ranked_above_one_map_pick']:.3f}")
    print(f"  mean-map Q one map's pick gives up:              {r['mean_q_given_up']:.3f} (reward-scaled)")
    print(f"  a point's Q spread across subsamples / the mean map's spread across points: "
          f"{r['q_spread_across_subsamples_over_across_points']:.2f}")


if __name__ == "__main__":
    main()
