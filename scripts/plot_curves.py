"""Greedy-eval success of several runs on one env-step axis (from their progress.csv files).

Usage: python scripts/plot_curves.py --run "LABEL=path/progress.csv[@OFFSET]" [--run ...] --out FIG.png

OFFSET shifts a run's steps, for a run started from another one's checkpoint (`train --init-from`):
its step 0 is the OFFSET-th env step of the whole history.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hacman_drake.learning.plots import read_progress


def parse_run(text: str) -> tuple[str, Path, float]:
    label, _, rest = text.partition("=")
    path, _, offset = rest.partition("@")
    if not label or not path:
        raise argparse.ArgumentTypeError(f"--run wants LABEL=path/progress.csv[@OFFSET], got {text!r}")
    return label, Path(path), float(offset or 0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", type=parse_run, action="append", required=True)
    ap.add_argument("--out", required=True, help="figure path")
    ap.add_argument("--title", default="")
    args = ap.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.8))
    for label, path, offset in args.run:
        rows = [r for r in read_progress(path) if r.get("eval_success") not in (None, "")]
        if not rows:
            raise SystemExit(f"{path} has no greedy evaluations")
        ax.plot([float(r["step"]) + offset for r in rows], [float(r["eval_success"]) for r in rows],
                "o-", ms=3, label=label)
    ax.set_xlabel("env steps")
    ax.set_ylabel("greedy success (eval episodes during training)")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    if args.title:
        ax.set_title(args.title, fontsize=10)
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
