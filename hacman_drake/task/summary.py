"""Episode summaries written once: success with a Wilson interval, per category, final distances.

`hacman-drake eval`, `hacman-drake run` and the cross-check all summarise their episode records
with `summarize`; a record is a dict with at least `success` and `goal_distance`, and optionally
`true_success`/`true_goal_distance` (registration runs), `category`, `return`, `length`, `error`.
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95% Wilson score interval for k successes in n trials (sensible at 0% and 100%)."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


def mean_interval(x: np.ndarray) -> tuple[float, float, float]:
    """(mean, lo, hi): the mean of the finite values and its 95% Student-t interval (nan for n < 2)."""
    from scipy.stats import t as student_t

    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if len(x) == 0:
        return (float("nan"),) * 3
    m = float(x.mean())
    if len(x) < 2:
        return (m, float("nan"), float("nan"))
    h = float(student_t.ppf(0.975, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x)))
    return (m, m - h, m + h)


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """Two-sided exact McNemar p-value from the discordant pairs (one side succeeds, the other not)."""
    n = only_a + only_b
    if n == 0:
        return 1.0
    k = min(only_a, only_b)
    return min(1.0, 2.0 * sum(math.comb(n, i) for i in range(k + 1)) / 2.0**n)


def paired_counts(a, b) -> dict:
    """Two paired boolean outcomes (the same episodes or pushes under two conditions): counts of
    both / a only / b only / neither, and the exact McNemar p-value of the discordant pairs."""
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    a_only, b_only = int((a & ~b).sum()), int((b & ~a).sum())
    return dict(both=int((a & b).sum()), a_only=a_only, b_only=b_only, neither=int((~a & ~b).sum()),
                mcnemar_p=mcnemar_exact(a_only, b_only))


def _rate(records: list[dict], key: str = "success") -> dict:
    n = len(records)
    k = sum(bool(r.get(key, r["success"])) for r in records)
    return {"episodes": n, "successes": k, "success_rate": k / n if n else 0.0, "ci95": list(wilson_interval(k, n))}


def summarize(records: list[dict]) -> dict:
    """Success (the goal flow's verdict) and actual success (ground truth), per category too."""
    overall = _rate(records)
    actual = _rate(records, "true_success")
    per_cat: dict[str, list[dict]] = defaultdict(list)
    for r in records:
        per_cat[r.get("category", "all")].append(r)
    d = np.array([r["goal_distance"] for r in records], float)
    d = d[np.isfinite(d)]

    def mean_of(key: str) -> float:
        vals = [r[key] for r in records if key in r]
        return float(np.mean(vals)) if vals else float("nan")

    return {**overall,
            # the paper's Table 7: "flow success" (what the goal flow says) and "actual success"
            "actual_successes": actual["successes"], "actual_success_rate": actual["success_rate"],
            "actual_ci95": actual["ci95"],
            "mean_return": mean_of("return"), "mean_length": mean_of("length"),
            "final_distance": {"median": float(np.median(d)) if len(d) else None,
                               "mean": float(d.mean()) if len(d) else None,
                               "std": float(d.std()) if len(d) else None},
            "errors": sum("error" in r for r in records),
            "per_category": {c: _rate(rs) for c, rs in sorted(per_cat.items())}}
