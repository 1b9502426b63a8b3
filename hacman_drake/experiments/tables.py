"""The paper's tables from a grid's trial results: TABLE.md, TABLE.csv and curves.png.

Table 5 (baselines) and Table 6 (ablations): methods as columns, variants as rows, success of the
final weights at the step budget, mean ± std over seeds. Table 2: per method and variant, the
train / unseen-instance / unseen-category success. A cell that has no finished trial is "–".
Beside them, the mean final goal distance of the same episodes: at a reduced budget, where most
successes are still 0, it is what shows whether and how far a method has learnt.
"""

from __future__ import annotations

import csv
import json
import warnings
from pathlib import Path

import numpy as np

from hacman_drake.experiments.grid import Grid
from hacman_drake.experiments.methods import METHODS, SPLIT_LABELS, VARIANT_LABELS
from hacman_drake.experiments.trial import trial_dir


def collect(grid: Grid, root: Path) -> list[dict]:
    out = []
    for spec in grid.trials():
        path = trial_dir(root, spec) / "result.json"
        if path.exists():
            result = json.loads(path.read_text())
            # trials write their paths relative to their folder, so an experiment folder can move
            # (runs/... to models/experiments/...); older results hold absolute paths
            result["progress_csv"] = str(path.parent / result["progress_csv"])
            if "final_distance" not in result:  # results written before the key: from their eval files
                result["final_distance"] = {}
                for split in result["success"]:
                    ev = path.parent / f"eval-{split}" / "results.json"
                    if ev.exists():
                        result["final_distance"][split] = json.loads(ev.read_text())["final_distance"]["mean"]
            out.append(result)
    return out


def _std(values: list[float]) -> float:
    return float(np.std(values, ddof=1)) if len(values) > 1 else 0.0


def _cell(values: list[float]) -> str:
    if not values:
        return "–"
    return f"{np.mean(values):.3f} ± {_std(values):.3f} (n={len(values)})"


def _values(results: list[dict], method: str, variant: str, split: str, key: str = "success") -> list[float]:
    """`key` ("success" or "final_distance") of each finished seed of this cell."""
    return [r[key][split] for r in results
            if r["method"] == method and r["variant"] == variant and split in r.get(key, {})]


def _ordered_variants(grid: Grid) -> list[str]:
    known = [v for v in VARIANT_LABELS if v in grid.variants]
    return known + [v for v in grid.variants if v not in VARIANT_LABELS]


def method_table(grid: Grid, results: list[dict], table: str | None, key: str = "success") -> list[str]:
    """Methods of `table` ("5", "6", "C"; None = all of the grid's) as columns; [] if it compares nothing."""
    methods = [m for m in grid.methods if table is None or table in METHODS[m].table]
    if table is not None and all(m == "hacman" for m in methods):
        return []
    head = "| Variant | " + " | ".join(METHODS[m].label for m in methods) + " |"
    lines = [head, "|---" * (len(methods) + 1) + "|"]
    for v in _ordered_variants(grid):
        cells = [_cell(_values(results, m, v, "train", key)) for m in methods]
        lines.append(f"| {VARIANT_LABELS.get(v, v)} | " + " | ".join(cells) + " |")
    return lines


def split_table(grid: Grid, results: list[dict]) -> list[str]:
    splits = [s for s in SPLIT_LABELS if s in grid.eval_splits]
    if splits == ["train"]:
        return []
    lines = ["| Method | Variant | " + " | ".join(SPLIT_LABELS[s] for s in splits) + " |",
             "|---|---" + "|---" * len(splits) + "|"]
    for m in grid.methods:
        for v in _ordered_variants(grid):
            cells = [_cell(_values(results, m, v, s)) for s in splits]
            lines.append(f"| {METHODS[m].label} | {VARIANT_LABELS.get(v, v)} | " + " | ".join(cells) + " |")
    return lines


def write_tables(grid: Grid, root: Path, command: str = "") -> dict[str, Path]:
    root = Path(root)
    results = collect(grid, root)
    md = [f"# {grid.name}", "",
          f"{len(results)}/{len(grid.trials())} trials finished; success of the final weights after {grid.steps} env "
          f"steps, greedy, {grid.eval_episodes} episodes per split (eval seed {grid.eval_seed}); mean ± std over seeds.",
          f"Learner config `{grid.config}`" + (f" with {', '.join(grid.set)}" if grid.set else "") + ".", ""]
    if command:
        md += ["Command:", "", f"    {command}", ""]
    for title, lines in (("Table 5: baselines", method_table(grid, results, "5")),
                         ("Table 6: ablations", method_table(grid, results, "6")),
                         ("Appendix C: motion parameters", method_table(grid, results, "C")),
                         ("Table 2: generalisation", split_table(grid, results))):
        if lines:
            md += [f"## {title}", "", *lines, ""]
    if not any(line.startswith("## ") for line in md):  # HACMan alone: one plain table
        md += ["## Success", "", *method_table(grid, results, None), ""]
    md += ["## Final goal distance (m)", "",
           "Mean over the same episodes of the final mean goal-flow distance (success is < 0.03 m).", "",
           *method_table(grid, results, None, key="final_distance"), ""]
    md_path = root / "TABLE.md"
    md_path.write_text("\n".join(md))
    csv_path = root / "TABLE.csv"
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["method", "variant", "split", "seeds", "mean", "std", "values", "final_distance_mean",
                    "final_distance_std"])
        for m in grid.methods:
            for v in grid.variants:
                for s in grid.eval_splits:
                    vals = _values(results, m, v, s)
                    if vals:
                        dist = _values(results, m, v, s, "final_distance")
                        w.writerow([m, v, s, len(vals), f"{np.mean(vals):.4f}", f"{_std(vals):.4f}",
                                    " ".join(f"{x:.4f}" for x in vals),
                                    f"{np.mean(dist):.4f}" if dist else "", f"{_std(dist):.4f}" if dist else ""])
    paths = {"md": md_path, "csv": csv_path}
    png = plot_curves(grid, results, root / "curves.png")
    if png is not None:
        paths["png"] = png
    return paths


def _curve(progress_csv: str, quantity: str = "success") -> tuple[np.ndarray, np.ndarray] | None:
    """(env steps, eval `quantity`) rows of a run's progress.csv ("success" or "final_distance");
    the training episodes' where no eval ran."""
    path = Path(progress_csv)
    if not path.exists():
        return None
    rows = list(csv.DictReader(path.open()))
    for column in (f"eval_{quantity}", f"train_{quantity}"):
        pts = [(float(r["step"]), float(r[column])) for r in rows if r.get(column) not in ("", None)]
        if pts:
            a = np.array(sorted(pts))
            return a[:, 0], a[:, 1]
    return None


def plot_curves(grid: Grid, results: list[dict], path: Path) -> Path | None:
    """Success (top) and final goal distance (bottom) against env steps, one column per variant:
    one line per method (mean over seeds), band = min..max."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    variants = _ordered_variants(grid)
    fig, axes = plt.subplots(2, len(variants), figsize=(5 * len(variants), 7.2), squeeze=False)
    drew = False
    colours = plt.get_cmap("tab20" if len(grid.methods) > 10 else "tab10").colors  # one per method
    for row, quantity in enumerate(("success", "final_distance")):
        for ax, v in zip(axes[row], variants):
            drew |= _plot_methods(ax, grid, results, v, quantity, colours)
    if not drew:
        plt.close(fig)
        return None
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _plot_methods(ax, grid: Grid, results: list[dict], v: str, quantity: str, colours) -> bool:
    """One panel: each method's mean curve of `quantity` over its seeds; False if none had one."""
    drew = False
    for k, m in enumerate(grid.methods):
        curves = [c for r in results if r["method"] == m and r["variant"] == v
                  for c in [_curve(r["progress_csv"], quantity)] if c is not None]
        if not curves:
            continue
        xs = np.linspace(0, grid.steps, 50)
        ys = np.array([np.interp(xs, x, y, left=np.nan) for x, y in curves])  # nan before a run's first log
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-nan columns before the first log
            mean, lo, hi = np.nanmean(ys, axis=0), np.nanmin(ys, axis=0), np.nanmax(ys, axis=0)
        colour = colours[k % len(colours)]
        ax.plot(xs, mean, color=colour, label=f"{METHODS[m].label} ({len(curves)} seed{'' if len(curves) == 1 else 's'})")
        ax.fill_between(xs, lo, hi, color=colour, alpha=0.2)
        drew = True
    ax.set_title(VARIANT_LABELS.get(v, v), fontsize=9)
    ax.set_xlabel("env steps")
    if quantity == "success":
        ax.set_ylabel("greedy success")
        ax.set_ylim(-0.02, 1.02)
    else:
        ax.set_ylabel("final goal distance (m)")
        ax.set_ylim(bottom=0.0)
    if quantity == "success" and ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    return drew
