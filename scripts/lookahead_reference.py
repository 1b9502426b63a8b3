"""A search in the env's own physics, one push ahead: what a perfect model adds to a policy's choice.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/lookahead_reference.py --variant single-6d --episodes 100 \
        --seed 5150 --workers 2 --candidates 32 [--cost distance|face-first|value] \
        [--checkpoint models/checkpoints/single-6d [--policy-samples 16]] --out runs/lookahead

Why: the learned 6D policies solve their episodes given more pushes (30-step evals) but not within
the paper's 10. This asks how much better each push could be chosen with the simulator as a
perfect model: at every step, each candidate primitive is run from the same state (the object put
back at rest at its pose, gripper home, as a reset does), the best one by `--cost` is executed for
real, and the episode goes on as in `eval` (success < 3 cm ends it, 10 steps at most).

Candidates: `--candidates` uniform object points of the env's observation with uniform motions in
[-1, 1]^3 (as `crosscheck --policy random` draws them); with `--checkpoint`, first the policy's
greedy action and `--policy-samples` draws from its exploration (the training distribution).
Costs: `distance`, the goal distance the push ends at; `face-first`, plus `--face-weight` m per
90 deg the object is turned over from the goal's face; `value`, minus TD3's target, the push's
reward (scaled as in training) plus gamma times the checkpoint critic's greedy value at the state
it leads to (its observation rendered there). A push that succeeds is always chosen. Each step
records the distance the policy's own pick reached beside the chosen one.

Env i of `--workers` runs env seed `--seed + i` episode after episode, as `eval --seed S --workers
N` does, so the starts and goals are the episodes `eval` runs (pair them by `env` and `episode`).
Each worker is pinned to one core; the machine should be otherwise idle. Writes `episodes.json`
(per step: the distances before, chosen and the policy's, whether replaying the chosen push gave
the same distance) and `summary.json` under `--out`, and prints the summary.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

FAILED = float("inf")  # a candidate that errs or leaves the bin is never chosen


def object_indices(obs: dict) -> np.ndarray:
    """Indices of the observation's valid object points."""
    return np.flatnonzero((np.asarray(obs["object_mask"]) > 0.5) & (np.asarray(obs["valid"]) > 0.5))


def body_points(obs: dict, X_WO: np.ndarray) -> np.ndarray:
    """The observed object points in the object's frame: where the distance to goal is measured."""
    p_W = np.asarray(obs["points"], float)[object_indices(obs)]
    return (p_W - X_WO[:3, 3]) @ X_WO[:3, :3]


def flow_distance(p_O: np.ndarray, X_WO: np.ndarray, X_WG: np.ndarray) -> float:
    """The env's goal distance (its ground-truth flow, averaged) of the body points p_O with the
    object at X_WO."""
    from hacman_drake.perception.goal_flow import ground_truth_flow, mean_flow_distance

    mask = np.ones(len(p_O))
    return mean_flow_distance(ground_truth_flow(p_O @ X_WO[:3, :3].T + X_WO[:3, 3], X_WO, X_WG, mask), mask)


def perturbed(X_WO: np.ndarray, rng: np.random.Generator, mm: float, deg: float) -> np.ndarray:
    """X_WO moved by a horizontal offset (sd `mm`) and turned about the vertical (sd `deg`): a model
    whose state estimate is off, with the object still resting on the same face."""
    if mm == 0 and deg == 0:
        return X_WO
    a = np.radians(rng.normal(0.0, deg))
    Rz = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    X = X_WO.copy()
    X[:3, :3] = Rz @ X_WO[:3, :3]
    X[:2, 3] += rng.normal(0.0, mm / 1000.0, 2)
    return X


def random_action(obs: dict, rng: np.random.Generator, width: int) -> dict:
    return {"point": int(rng.choice(object_indices(obs))), "motion": rng.uniform(-1.0, 1.0, width).astype(np.float32)}


def search_cost(cost: str, distance: float, X1: np.ndarray, X_WG: np.ndarray, face_weight: float) -> float:
    """What the search minimises: the goal distance ("distance"), or ("face-first") the distance plus
    `face_weight` m per 90 deg the object is turned over from the goal's face, so a tip onto the
    goal's face wins over any push that keeps the wrong face down (the one-step distance search
    stalls there: a tip first moves the points away from the goal)."""
    if cost in ("distance", "value") or not np.isfinite(distance):  # value: set from the critic later
        return distance
    from hacman_drake.poses import turn_over_deg

    return distance + face_weight * turn_over_deg(X1[:3, :3], X_WG[:3, :3]) / 90.0


def try_action(env, action: dict, state_obs: dict, X_WO: np.ndarray, seed: int, p_O: np.ndarray,
               command_id: int) -> tuple[float, np.ndarray | None]:
    """(distance to goal, object pose) after running `action` (a point of `state_obs`, the env's
    observation of the state) from the object at rest at X_WO (FAILED, None if it errs or the
    object leaves the bin)."""
    from hacman_drake.control.driver import SimulationError
    from hacman_drake.envs import action_modes as modes
    from hacman_drake.task import rules

    env.backend.reset(X_WO, seed)
    cmd = modes.command_for(env.config.action_mode, action, state_obs, command_id, env.layout)
    try:
        env.backend.execute(cmd)
    except SimulationError:
        return FAILED, None
    X1 = env.object_pose()
    if not rules.object_in_bin(X1[:3, 3], env.scenario.bin_bounds, env.config.out_of_bin_margin):
        return FAILED, None
    return flow_distance(p_O, X1, env.goal_pose), X1


def run_worker(job: dict) -> list[dict]:
    """Env `job['env']`'s quota of episodes, each searched step by step."""
    import torch

    torch.set_num_threads(1)
    from hacman_drake.envs import make_env
    from hacman_drake.poses import turn_over_deg
    from hacman_drake.task import rules

    os.sched_setaffinity(0, {job["env"] % os.cpu_count()})
    wrapped = make_env(job["variant"], seed=job["seed"], **job["overrides"])
    env = wrapped.unwrapped
    width = env.layout.motion_dim
    rng = np.random.default_rng([job["seed"], 97])
    policy = obs_cfg = None
    if job["checkpoint"]:
        from hacman_drake.learning.agents import make_policy
        from hacman_drake.learning.checkpoint import load_policy, resolve

        agent, cfg, _ = load_policy(resolve(job["checkpoint"]), "cpu")
        policy, obs_cfg = make_policy(agent, cfg), cfg.obs
        scale, gamma = cfg.algo.reward_scale, cfg.algo.gamma
    elif job["cost"] == "value":
        raise SystemExit("--cost value needs --checkpoint (its critic is the value)")
    from hacman_drake.learning.observations import to_learner_obs

    records, command_id = [], 10**6
    for k in range(job["episodes"]):
        obs, info = wrapped.reset(seed=job["seed"] if k == 0 else None)
        start, steps, t0 = float(info["goal_distance"]), [], time.perf_counter()
        success = False
        for t in range(env.config.max_steps):
            X_WO = env.object_pose()
            p_O = body_points(obs, X_WO)
            here = flow_distance(p_O, X_WO, env.goal_pose)
            seed = int(rng.integers(2**31))
            cands = []
            if policy is not None:
                lobs = to_learner_obs(obs, obs_cfg, rng)
                cands.append(policy.act([lobs], "greedy", rng)[0][0])
                for _ in range(job["policy_samples"]):  # the policy's own exploration draws
                    cands.append(policy.act([lobs], "explore", rng)[0][0])
            n_cands = len(cands) + job["candidates"]
            while len(cands) < n_cands:
                cands.append(random_action(obs, rng, width))
            X_model = perturbed(X_WO, rng, *job["model_noise"])  # where the search believes the object is
            dists, costs, after = [], [], []
            # Every candidate's command is built from this state's observation; the value cost renders
            # the states candidates lead to, which must not leak into the next candidate or the real step.
            with env.what_if() as state_obs:
                for a in cands:  # a success ends the step's search: any success ends the episode
                    command_id += 1
                    d, X1 = try_action(env, a, state_obs, X_model, seed, p_O, command_id)
                    dists.append(d)
                    costs.append(-np.inf if d < env.config.success_threshold else
                                 search_cost(job["cost"], d, X1, env.goal_pose, job["face_weight"]))
                    if job["cost"] == "value" and np.isfinite(costs[-1]):
                        after.append((len(costs) - 1, to_learner_obs(env.observe(), obs_cfg, rng)))
                    if d < env.config.success_threshold:
                        break
            if after:  # reward of the push plus the critic's value of where it leads (TD3's target)
                _, extra = policy.act([lo for _, lo in after], "greedy", rng)
                for (i, _), q in zip(after, extra["q"]):
                    costs[i] = -(scale * rules.reward(dists[i]) + gamma * float(q))
            best = int(np.argmin(costs))
            env.backend.reset(X_WO, seed)  # the chosen one, for real, from the same state
            obs, _, term, trunc, info = wrapped.step(cands[best])
            kind = ("policy" if best == 0 else "policy_sample" if best <= job["policy_samples"] else "random") \
                if policy is not None else "random"
            steps.append({"before": here, "best": dists[best], "tried": len(dists), "chosen": kind,
                          # whether the chosen push touches where the policy's greedy one does
                          "same_point_as_policy": bool(policy is not None and cands[best]["point"] == cands[0]["point"]),
                          "replayed": flow_distance(p_O, env.object_pose(), env.goal_pose),
                          "policy": dists[0] if policy is not None else None,
                          "policy_best": bool(policy is not None and best == 0),
                          "executed": float(info["goal_distance"]), "failure": info["failure"]})
            success = bool(info["success"])
            if term or trunc:
                break
        final_turn = turn_over_deg(env.object_pose()[:3, :3], env.goal_pose[:3, :3])  # off the goal's face
        records.append({"env": job["env_index"], "episode": k, "success": success, "length": len(steps),
                        "final_turn_deg": final_turn,
                        "start_distance": start, "goal_distance": float(info["goal_distance"]),
                        "goal_turn_deg": float(info["goal_turn_deg"]), "seconds": time.perf_counter() - t0,
                        "steps": steps})
        print(f"env {job['env_index']} episode {k}: {'success' if success else 'fail'} in {len(steps)} steps, "
              f"{records[-1]['goal_distance'] * 100:.1f} cm, {records[-1]['seconds']:.0f} s", flush=True)
    wrapped.close()
    return records


def summarize(records: list[dict], threshold: float) -> dict:
    from hacman_drake.task.summary import wilson_interval

    n = len(records)
    ok = sum(r["success"] for r in records)
    steps = [s for r in records for s in r["steps"]]
    out = {"episodes": n, "success": ok, "success_rate": ok / max(n, 1), "ci95": list(wilson_interval(ok, n)),
           "mean_length": float(np.mean([r["length"] for r in records])),
           "median_final_distance": float(np.median([r["goal_distance"] for r in records])),
           "turned_over": _rate([r for r in records if r["goal_turn_deg"] >= 45.0]),
           "start_face": _rate([r for r in records if r["goal_turn_deg"] < 45.0]),
           "replay_abs_error_cm_median": float(np.median([abs(s["replayed"] - s["best"]) * 100 for s in steps
                                                         if np.isfinite(s["best"])] or [0.0])),
           "replay_abs_error_cm_max": float(max([abs(s["replayed"] - s["best"]) * 100 for s in steps
                                                 if np.isfinite(s["best"])] or [0.0])),
           "chosen": {k: sum(s.get("chosen") == k for s in steps) for k in ("policy", "policy_sample", "random")},
           "chosen_at_the_policy_point": sum(bool(s.get("same_point_as_policy")) for s in steps),
           "steps": len(steps)}
    pol = [s for s in steps if s["policy"] is not None]
    if pol:
        gap = np.array([(s["policy"] - s["best"]) * 100 for s in pol if np.isfinite(s["policy"])])
        out.update({"policy_pick_best_share": float(np.mean([s["policy_best"] for s in pol])),
                    "policy_gap_cm_median": float(np.median(gap)), "policy_gap_cm_mean": float(gap.mean()),
                    "policy_gap_over_1cm_share": float(np.mean(gap > 1.0)),
                    "policy_failed_steps": int(sum(not np.isfinite(s["policy"]) for s in pol)),
                    "policy_step_success_share": float(np.mean([s["policy"] < threshold for s in pol]))})
    return out


def _rate(rs: list[dict]) -> list:
    return [sum(r["success"] for r in rs), len(rs)]


def plot_within_steps(out_png: str, runs: list[str], max_steps: int = 10) -> None:
    """Success within k pushes for each `DIR[=LABEL]` (a search run's or an eval's folder, both
    hold episodes.json): the search beside the policy it steers by."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hacman_drake.learning.evaluate import success_within_steps

    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for item in runs:
        folder, _, label = item.partition("=")
        records = json.loads((Path(folder) / "episodes.json").read_text())
        curve = success_within_steps(records, max_steps)
        ax.plot(range(1, max_steps + 1), curve, marker="o", ms=3, label=f"{label or Path(folder).name} ({curve[-1]:.2f})")
    ax.set_xlabel("pushes")
    ax.set_ylabel("share of episodes solved")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    print(f"wrote {out_png}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--plot", nargs="+", metavar=("OUT.png", "DIR[=LABEL]"),
                   help="only plot success within k pushes for these runs' or evals' episodes.json")
    p.add_argument("--variant", default="single-6d")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=5150)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--candidates", type=int, default=32, help="random candidates per step (K)")
    p.add_argument("--checkpoint", default=None, help="its greedy action is candidate 0, and its gap is recorded")
    p.add_argument("--max-steps", type=int, default=None)
    p.add_argument("--cost", choices=("distance", "face-first", "value"), default="distance",
                   help="what the search minimises one step ahead (see search_cost); value: minus the push's "
                        "reward plus gamma times the checkpoint critic's value of the state it leads to")
    p.add_argument("--policy-samples", type=int, default=0,
                   help="with --checkpoint: this many more candidates drawn from the policy's exploration")
    p.add_argument("--model-noise", type=float, nargs=2, default=(0.0, 0.0), metavar=("MM", "DEG"),
                   help="the search simulates each step from the object moved by this much (sd, horizontal mm and "
                        "degrees about the vertical, one draw per step) and the chosen push runs from the true state")
    p.add_argument("--face-weight", type=float, default=0.1, help="face-first: metres per 90 deg turned over")
    p.add_argument("--out")
    args = p.parse_args()
    if args.plot:
        return plot_within_steps(args.plot[0], args.plot[1:])
    if not args.out:
        p.error("--out is required (or --plot)")
    out = Path(args.out)
    if out.exists() and any(out.iterdir()):
        raise SystemExit(f"{out} is not empty; choose a new --out")
    out.mkdir(parents=True, exist_ok=True)
    overrides = {} if args.max_steps is None else {"max_steps": args.max_steps}
    n = args.workers
    jobs = [{"env": i, "env_index": i, "seed": args.seed + i, "episodes": args.episodes // n + (i < args.episodes % n),
             "variant": args.variant, "overrides": overrides, "candidates": args.candidates,
             "checkpoint": args.checkpoint, "cost": args.cost, "face_weight": args.face_weight,
             "policy_samples": args.policy_samples, "model_noise": tuple(args.model_noise)} for i in range(n)]
    t0 = time.perf_counter()
    with mp.get_context("spawn").Pool(n) as pool:
        records = [r for rs in pool.map(run_worker, jobs) for r in rs]
    summary = summarize(records, 0.03)
    summary.update({"variant": args.variant, "seed": args.seed, "workers": n, "candidates": args.candidates,
                    "cost": args.cost, "face_weight": args.face_weight, "policy_samples": args.policy_samples,
                    "model_noise": list(args.model_noise),
                    "checkpoint": args.checkpoint, "wall_seconds": time.perf_counter() - t0,
                    "loadavg_end": os.getloadavg()})
    (out / "episodes.json").write_text(json.dumps(records, indent=1))
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
