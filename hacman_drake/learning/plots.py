"""Learning-curve figure from a run's progress.csv (success vs env steps, with wall time)."""

from __future__ import annotations

import csv
from pathlib import Path


def read_progress(path: str | Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def plot_curve(progress_csv: str | Path, out_png: str | Path, title: str = "") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = read_progress(progress_csv)
    f = lambda r, k: float(r[k]) if r.get(k) not in (None, "") else None  # noqa: E731
    tr = [(f(r, "step"), f(r, "train_success")) for r in rows if f(r, "train_success") is not None]
    ev = [(f(r, "step"), f(r, "eval_success"), f(r, "time_s")) for r in rows if f(r, "eval_success") is not None]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    if tr:
        ax.plot(*zip(*tr), label="train (last 100 episodes, exploring)", color="tab:blue", alpha=0.7)
    if ev:
        ax.plot([e[0] for e in ev], [e[1] for e in ev], "o-", label="greedy eval", color="tab:orange")
    ax.set_xlabel("env steps")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    if ev:
        top = ax.secondary_xaxis("top")
        top.set_xlabel("(wall time at evaluations, min)")
        top.set_xticks([e[0] for e in ev][:: max(1, len(ev) // 6)])
        top.set_xticklabels([f"{e[2] / 60:.1f}" for e in ev][:: max(1, len(ev) // 6)])
    ax.legend(loc="lower right", fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    plt.close(fig)
