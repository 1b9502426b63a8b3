"""Greedy-policy evaluation: success rate with a Wilson interval, per-category table, distance histogram."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hacman_drake.learning.collect import Collector
from hacman_drake.learning.location_policy import HybridPolicy
from hacman_drake.learning.observations import to_learner_obs
from hacman_drake.perception.goal_flow import mean_flow_distance
from hacman_drake.poses import GOAL_TURN_DEG
from hacman_drake.task.summary import paired_counts, summarize, wilson_interval  # noqa: F401 (eval's summary is the task's)


def run_episodes(policy: HybridPolicy, collector: Collector, obs_cfg, episodes: int, rng: np.random.Generator,
                 mode: str = "greedy") -> list[dict]:
    """Run exactly `episodes` episodes, split evenly over the collector's envs (no short-episode bias).

    Env i runs its own fixed stream of episodes (its seed, then reset after reset) from its start,
    whatever the collector ran before, so its k-th episode has the same start and goal whatever the
    policy does and however the envs interleave. Each record names it (`env`, `episode`) and the
    records come back in that order: two evals with the same seed and number of envs can be
    compared episode by episode (`paired_comparison`), and so can the trainer's evals at two steps
    (one collector, reseeded). The learner's point subsample in episode k of env i comes from a
    generator of that episode's own (`rng`'s draw for env i, and k), so two evals with one seed
    see the same subsamples at each episode's start whatever the earlier episodes' lengths (also
    between `--max-steps 10` and 30). Evals written before 2026-12-22 drew from one generator per
    env that ran on from episode to episode; the same seed gives other draws now.
    """
    n = collector.num_envs
    quota = [episodes // n + (i < episodes % n) for i in range(n)]
    entropy = [int(x) for x in rng.integers(2**63 - 1, size=n)]
    obs = collector.reset(reseed=True)
    ret, length, index = [0.0] * n, [0] * n, [0] * n
    start = [_start_distance(o) for o in obs]
    records: list[dict] = []

    def episode_rng(i: int) -> np.random.Generator:
        return np.random.default_rng([entropy[i], index[i]])

    env_rngs = [episode_rng(i) for i in range(n)]

    def finish(i: int, record: dict, next_obs: dict) -> None:
        records.append({"env": i, "episode": index[i], "start_distance": start[i], **record})
        quota[i] -= 1
        index[i] += 1
        env_rngs[i] = episode_rng(i)
        obs[i], ret[i], length[i], start[i] = next_obs, 0.0, 0, _start_distance(next_obs)

    while any(q > 0 for q in quota):
        active = [i for i, q in enumerate(quota) if q > 0]
        lobs = [to_learner_obs(obs[i], obs_cfg, env_rngs[i]) for i in active]  # as HybridPolicy.observe
        acts, _ = policy.act(lobs, mode, rng)
        full: list = [None] * n
        for i, a in zip(active, acts):
            full[i] = a
        for i, res in enumerate(collector.step(full)):
            if res is None:
                continue
            if res.error is not None:
                finish(i, {"success": False, "goal_distance": float("nan"), "return": ret[i],
                           "length": length[i], "error": res.error.strip().splitlines()[-1]}, res.reset_obs)
                continue
            ret[i] += res.reward
            length[i] += 1
            if res.terminated or res.truncated:
                info = res.info
                finish(i, {"success": bool(info.get("success", False)),
                           "goal_distance": float(info.get("goal_distance", float("nan"))),
                           "return": ret[i], "length": length[i],
                           "category": str(info.get("object_category", "all")),
                           "object": str(info.get("object_name", "")),
                           "out_of_bin": bool(info.get("out_of_bin", False)),
                           "goal_turn_deg": float(info.get("goal_turn_deg", float("nan"))),
                           # ground truth beside the flow-based success (differs with registration)
                           "true_success": bool(info.get("true_success", info.get("success", False))),
                           "true_goal_distance": float(info.get("true_goal_distance",
                                                                info.get("goal_distance", float("nan"))))},
                       res.reset_obs)
            else:
                obs[i] = res.obs
    return sorted(records, key=lambda r: (r["env"], r["episode"]))


def _start_distance(obs: dict) -> float:
    """The goal distance an episode starts at: with the object and episode it identifies the
    episode, so a paired comparison can check that both evals ran the same ones."""
    if "flow" not in obs or "object_mask" not in obs:
        return float("nan")
    return float(mean_flow_distance(obs["flow"], obs["object_mask"]))


def paired_comparison(a: list[dict], b: list[dict], tolerance: float = 1e-4) -> dict:
    """Episode-by-episode comparison of two evals of the same episodes (same seed, episodes and
    envs): counts of both / a only / b only / neither and the exact McNemar p-value. Raises
    ValueError when the records are not the same episodes."""
    key = lambda r: (r.get("env"), r.get("episode"))  # noqa: E731
    if any(None in key(r) for r in (*a, *b)):
        raise ValueError("records without `env` and `episode` (evals before they were recorded) cannot be paired")
    ka, kb = {key(r): r for r in a}, {key(r): r for r in b}
    if ka.keys() != kb.keys():
        raise ValueError(f"the evals ran different episodes ({len(ka)} vs {len(kb)}, "
                         f"{len(ka.keys() & kb.keys())} in common): give both the same --seed, --episodes and --workers")
    keys = sorted(ka)
    for k in keys:
        ra, rb = ka[k], kb[k]
        da, db = ra.get("start_distance", float("nan")), rb.get("start_distance", float("nan"))
        differ = ra.get("object") != rb.get("object") or (
            np.isfinite(da) and np.isfinite(db) and abs(da - db) > tolerance)
        if differ:
            raise ValueError(f"env {k[0]} episode {k[1]} differs between the evals (object {ra.get('object')!r} "
                             f"vs {rb.get('object')!r}, start distance {da:.4f} vs {db:.4f} m): not the same episodes")
    return {"episodes": len(keys),
            **paired_counts([ka[k]["success"] for k in keys], [kb[k]["success"] for k in keys])}


def _add_row(summary: dict, rs: list[dict], label: str, **extra) -> None:
    k = sum(r["success"] for r in rs)
    summary.setdefault("rows", {})[label] = {
        "episodes": len(rs), "successes": k, "success_rate": k / len(rs) if rs else None,
        "ci95": list(wilson_interval(k, len(rs))), **extra,
        "objects": len({str(r.get("object")).split("@")[0] for r in rs})}  # name@scale -> name


def add_subset_row(summary: dict, records: list[dict], categories: set[str], label: str) -> None:
    """A row over the episodes of some categories (Table 3's "common categories"), in summary["rows"]."""
    _add_row(summary, [r for r in records if r.get("category") in categories], label,
             categories=sorted(categories))


def add_turn_over_rows(summary: dict, records: list[dict], threshold_deg: float = GOAL_TURN_DEG) -> None:
    """Rows for goals on the start face and goals turned over from it (which need a tip or a flip),
    when the episodes have both: 6D success is mostly decided by the second kind."""
    turned = [r for r in records if r.get("goal_turn_deg", float("nan")) >= threshold_deg]
    flat = [r for r in records if r.get("goal_turn_deg", float("nan")) < threshold_deg]
    if turned and flat:
        _add_row(summary, flat, f"goal on the start face (< {threshold_deg:.0f} deg)")
        _add_row(summary, turned, f"goal turned over (>= {threshold_deg:.0f} deg)")


def success_within_steps(records: list[dict], max_steps: int) -> list[float]:
    """Share of episodes solved within k steps, k = 1..max_steps (the paper's App. C.8 curve).

    An episode ends at its first success and the policy does not see the step count, so an eval at
    30 steps also gives, on the same episodes, what a limit of 10 would have: the k-th value."""
    n = len(records)
    lengths = np.array([r["length"] for r in records if r["success"]], int)
    return [float((lengths <= k).sum() / n) if n else 0.0 for k in range(1, max_steps + 1)]


def format_table(summary: dict) -> str:
    rows = summary.get("rows", {})
    w = max([20, *(len(label) for label in rows)])
    lines = [f"{'category':<{w}} {'episodes':>8} {'success':>8}  95% CI",
             "-" * (w + 32)]
    for c, s in summary["per_category"].items():
        lines.append(f"{c:<{w}} {s['episodes']:>8d} {s['success_rate']:>8.3f}  [{s['ci95'][0]:.3f}, {s['ci95'][1]:.3f}]")
    lo, hi = summary["ci95"]
    lines.append(f"{'all':<{w}} {summary['episodes']:>8d} {summary['success_rate']:>8.3f}  [{lo:.3f}, {hi:.3f}]")
    for label, s in rows.items():
        rate = "-" if s["success_rate"] is None else f"{s['success_rate']:.3f}"
        lines.append(f"{label:<{w}} {s['episodes']:>8d} {rate:>8}  [{s['ci95'][0]:.3f}, "
                     f"{s['ci95'][1]:.3f}]  ({s['objects']} objects)")
    return "\n".join(lines)


def write_report(records: list[dict], summary: dict, out_dir: str | Path, threshold: float = 0.03,
                 title: str = "") -> None:
    """results.json, episodes.json and final_distance_hist.png (as the paper's App. C.9 figure)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(summary, indent=2))
    (out / "episodes.json").write_text(json.dumps(records, indent=1))
    d = np.array([r["goal_distance"] for r in records], float)
    d = d[np.isfinite(d)] * 100.0
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.hist(d, bins=30, color="tab:blue", alpha=0.8)
    ax.axvline(threshold * 100, color="k", ls="--", label=f"success threshold {threshold * 100:.0f} cm")
    ax.set_xlabel("final distance to goal (cm)")
    ax.set_ylabel("episodes")
    ax.set_title(title or f"success {summary['success_rate']:.2f} over {summary['episodes']} episodes")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "final_distance_hist.png", dpi=120)
    plt.close(fig)
    within = summary.get("success_within_steps")
    if within and len(within) > 10:  # longer episodes than the paper's 10: where success comes from
        fig, ax = plt.subplots(figsize=(5, 3.2))
        k = np.arange(1, len(within) + 1)
        ax.step(k, within, where="post", color="tab:blue")
        ax.axvline(10, color="k", ls="--", label="the paper's limit (10 steps)")
        ax.set_xlabel("maximum episode length (steps)")
        ax.set_ylabel("success rate")
        ax.set_ylim(0, 1)
        ax.set_title(f"success within k steps ({len(records)} episodes)")
        ax.legend(loc="lower right")
        fig.tight_layout()
        fig.savefig(out / "success_within_steps.png", dpi=120)
        plt.close(fig)
