"""Greedy-policy evaluation: success rate with a Wilson interval, per-category table, distance histogram."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hacman_drake.learning.collect import Collector
from hacman_drake.learning.location_policy import HybridPolicy
from hacman_drake.learning.observations import to_learner_obs
from hacman_drake.poses import GOAL_TURN_DEG
from hacman_drake.task.summary import summarize, wilson_interval  # noqa: F401 (eval's summary is the task's)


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
        lobs = [to_learner_obs(obs[i], obs_cfg, rng) for i in active]  # as HybridPolicy.observe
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
                                "goal_turn_deg": float(info.get("goal_turn_deg", float("nan"))),
                                # ground truth beside the flow-based success (differs with registration)
                                "true_success": bool(info.get("true_success", info.get("success", False))),
                                "true_goal_distance": float(info.get("true_goal_distance", info.get("goal_distance", float("nan"))))})
                quota[i] -= 1
                obs[i], ret[i], length[i] = res.reset_obs, 0.0, 0
            else:
                obs[i] = res.obs
    return records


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
