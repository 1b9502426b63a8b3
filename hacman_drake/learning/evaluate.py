"""Greedy-policy evaluation: success rate with a Wilson interval, per-category table, distance histogram."""

from __future__ import annotations

import json
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from hacman_drake.learning.collect import Collector
from hacman_drake.learning.location_policy import HybridPolicy
from hacman_drake.learning.observations import to_learner_obs


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95% Wilson score interval for k successes in n trials (sensible at 0% and 100%)."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


def run_episodes(policy: HybridPolicy, collector: Collector, obs_cfg, episodes: int, rng: np.random.Generator,
                 mode: str = "greedy") -> list[dict]:
    """Run exactly `episodes` episodes, split evenly over the collector's envs (no short-episode bias)."""
    quota = [episodes // collector.num_envs + (i < episodes % collector.num_envs) for i in range(collector.num_envs)]
    obs = collector.reset()
    ret = [0.0] * collector.num_envs
    length = [0] * collector.num_envs
    records: list[dict] = []
    while any(q > 0 for q in quota):
        active = [i for i, q in enumerate(quota) if q > 0]
        lobs = [to_learner_obs(obs[i], obs_cfg, rng) for i in active]
        acts, _ = policy.act(lobs, mode, rng)
        full: list = [None] * collector.num_envs
        for i, a in zip(active, acts):
            full[i] = a
        for i, res in enumerate(collector.step(full)):
            if res is None:
                continue
            if res.error is not None:
                records.append({"success": False, "goal_distance": float("nan"), "return": ret[i],
                                "length": length[i], "error": res.error.strip().splitlines()[-1]})
                quota[i] -= 1
                obs[i], ret[i], length[i] = res.reset_obs, 0.0, 0
                continue
            ret[i] += res.reward
            length[i] += 1
            if res.terminated or res.truncated:
                info = res.info
                records.append({"success": bool(info.get("success", False)),
                                "goal_distance": float(info.get("goal_distance", float("nan"))),
                                "return": ret[i], "length": length[i],
                                "category": str(info.get("object_category", "all")),
                                "object": str(info.get("object_name", "")),
                                "out_of_bin": bool(info.get("out_of_bin", False)),
                                # ground truth beside the flow-based success (differs with registration)
                                "true_success": bool(info.get("true_success", info.get("success", False))),
                                "true_goal_distance": float(info.get("true_goal_distance", info.get("goal_distance", float("nan"))))})
                quota[i] -= 1
                obs[i], ret[i], length[i] = res.reset_obs, 0.0, 0
            else:
                obs[i] = res.obs
    return records


def summarize(records: list[dict]) -> dict:
    n = len(records)
    k = sum(r["success"] for r in records)
    lo, hi = wilson_interval(k, n)
    per_cat: dict[str, list[dict]] = defaultdict(list)
    for r in records:
        per_cat[r.get("category", "all")].append(r)
    cats = {}
    for c, rs in sorted(per_cat.items()):
        kc = sum(r["success"] for r in rs)
        cats[c] = {"episodes": len(rs), "successes": kc, "success_rate": kc / len(rs),
                   "ci95": list(wilson_interval(kc, len(rs)))}
    d = np.array([r["goal_distance"] for r in records], float)
    d = d[np.isfinite(d)]
    # The paper's Table 7: "flow success" (success as the goal flow says) and "actual success".
    k_true = sum(r.get("true_success", r["success"]) for r in records)
    return {"episodes": n, "successes": k, "success_rate": k / n if n else 0.0, "ci95": [lo, hi],
            "actual_successes": k_true, "actual_success_rate": k_true / n if n else 0.0,
            "actual_ci95": list(wilson_interval(k_true, n)),
            "mean_return": float(np.mean([r["return"] for r in records])) if n else float("nan"),
            "mean_length": float(np.mean([r["length"] for r in records])) if n else float("nan"),
            "final_distance": {"median": float(np.median(d)) if len(d) else None,
                               "mean": float(d.mean()) if len(d) else None,
                               "std": float(d.std()) if len(d) else None},
            "errors": sum("error" in r for r in records), "per_category": cats}


def format_table(summary: dict) -> str:
    lines = [f"{'category':<20} {'episodes':>8} {'success':>8}  95% CI",
             "-" * 52]
    for c, s in summary["per_category"].items():
        lines.append(f"{c:<20} {s['episodes']:>8d} {s['success_rate']:>8.3f}  [{s['ci95'][0]:.3f}, {s['ci95'][1]:.3f}]")
    lo, hi = summary["ci95"]
    lines.append(f"{'all':<20} {summary['episodes']:>8d} {summary['success_rate']:>8.3f}  [{lo:.3f}, {hi:.3f}]")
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
