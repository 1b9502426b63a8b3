"""Two training runs side by side at equal env steps: exploring success, exploring final distance,
q_mean and the greedy evals, in windows of --window steps (a table on stdout, a figure with --out).

Why windows: one progress row is a running mean over the last few episodes, so single rows are
noisy; a window of 2,000 steps is ~200 episodes at 10 steps each.

Usage: python scripts/compare_curves.py RUN_A/progress.csv RUN_B/progress.csv \
           [--labels A B] [--window 2000] [--until STEPS] [--out compare.png]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[1]))
from hacman_drake.learning.plots import read_progress  # noqa: E402

KEYS = ("train_success", "train_final_distance", "q_mean")


def windowed(rows: list[dict], key: str, window: int, until: int) -> list[tuple[int, float]]:
    """[(window end, mean of `key` over the rows with lo < step <= end)], empty windows skipped."""
    out = []
    for lo in range(0, until, window):
        hi = min(lo + window, until)
        vals = [float(r[key]) for r in rows if lo < int(r["step"]) <= hi and r.get(key) not in ("", None)]
        vals = [v for v in vals if not math.isnan(v)]
        if vals:
            out.append((hi, sum(vals) / len(vals)))
    return out


def evals(rows: list[dict], until: int) -> dict[int, float]:
    return {int(r["step"]): float(r["eval_success"]) for r in rows
            if r.get("eval_success") not in ("", None) and int(r["step"]) <= until}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs=2, help="two progress.csv files")
    ap.add_argument("--labels", nargs=2, default=None)
    ap.add_argument("--window", type=int, default=2000)
    ap.add_argument("--until", type=int, default=None, help="last env step compared (default: the shorter run's)")
    ap.add_argument("--out", default=None, help="write the figure here (png)")
    args = ap.parse_args(argv)
    rows = [read_progress(p) for p in args.runs]
    if not all(rows):
        raise SystemExit("a progress.csv without rows")
    labels = args.labels or [str(Path(p).parent.name) for p in args.runs]
    until = args.until or min(max(int(r["step"]) for r in rs) for rs in rows)
    curves = [{k: windowed(rs, k, args.window, until) for k in KEYS} for rs in rows]
    print(f"{'steps':>12} | " + " | ".join(f"{lab[:28]:<28}" for lab in labels))
    print(f"{'':>12} | " + " | ".join(f"{'success':>8} {'dist m':>8} {'q_mean':>9}" for _ in labels))
    ends = sorted({end for c in curves for end, _ in c["train_success"]})
    for end in ends:
        cells = []
        for c in curves:
            vals = [dict(c[k]).get(end, math.nan) for k in KEYS]
            cells.append(f"{vals[0]:>8.3f} {vals[1]:>8.3f} {vals[2]:>9.2f}")
        print(f"{(end - 1) // args.window * args.window:>5}-{end:<6} | " + " | ".join(cells))
    ev = [evals(rs, until) for rs in rows]
    print("greedy evals (" + " / ".join(labels) + "): " + ", ".join(
        f"{s}: " + " / ".join(f"{e.get(s, math.nan):.2f}" for e in ev) for s in sorted(set(ev[0]) | set(ev[1]))))
    if args.out:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
        for c, e, lab in zip(curves, ev, labels):
            for ax, k in zip(axes, ("train_success", "train_final_distance")):
                xs, ys = zip(*c[k]) if c[k] else ((), ())
                ax.plot(xs, ys, marker="o", ms=3, label=lab)
            if e:
                axes[2].plot(sorted(e), [e[s] for s in sorted(e)], marker="o", ms=3, label=lab)
        titles = (f"exploring success ({args.window}-step windows)", "exploring final distance (m)",
                  "greedy success (training evals)")
        for ax, t in zip(axes, titles):
            ax.set_title(t, fontsize=10)
            ax.set_xlabel("env steps")
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(args.out, dpi=110)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
