"""One trial of a grid: `hacman-drake train` for one (method, variant, seed), then `eval` on each split.

A trial lives in a stable folder (DIR/trials/<method>/<variant>/seed<k>), so running the grid
again resumes an interrupted trial from its last checkpoint instead of starting over, and skips
a finished one. Its outcome is DIR/trials/.../result.json, which the tables are made from.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import hacman_drake
from hacman_drake.experiments.grid import Grid, TrialSpec
from hacman_drake.experiments.methods import METHODS


class TrialError(RuntimeError):
    """A trial's train or eval command failed; the message names the command and its exit code."""


def _cli(argv: list[str]) -> None:
    from hacman_drake.cli import main

    rc = main(argv)
    if rc != 0:
        raise TrialError(f"`hacman-drake {' '.join(argv)}` exited with {rc}")


def trial_dir(root: Path, spec: TrialSpec) -> Path:
    return Path(root) / "trials" / spec.key


def run_trial(grid: Grid, spec: TrialSpec, root: Path, device: str = "cpu", code: dict | None = None) -> dict:
    """Train to the budget (resuming if a checkpoint exists), evaluate the final weights, write result.json.

    `code` (runner.code_version) is recorded with the result, and where the package was imported from."""
    from hacman_drake.learning.checkpoint import resolve

    folder = trial_dir(root, spec)
    result_path = folder / "result.json"
    if result_path.exists():
        return json.loads(result_path.read_text())
    run = folder / "run"
    train = ["train", "--variant", spec.variant, "--out", str(run), "--seed", str(spec.seed), "--steps", str(grid.steps),
             "--workers", str(grid.workers), "--config", grid.config, "--device", device, "--no-progress"]
    train += METHODS[spec.method].train_args()
    for item in grid.set:
        train += ["--set", item]
    for k, v in grid.env_opts.items():
        train += ["--env-opt", f"{k}={json.dumps(v)}"]
    if grid.in_process:
        train.append("--in-process")
    if (run / "checkpoints" / "latest.json").exists():
        # resume keeps the recorded method, variant, seed and env options; the budget is the grid's
        train = ["train", "--out", str(run), "--resume", "--steps", str(grid.steps), "--no-progress"]
        train += ["--in-process"] if grid.in_process else []
    _cli(train)
    final = resolve(run, prefer="latest")  # the weights at the budget, not the best seen on the way
    evals = {}
    for split in grid.eval_splits:
        out = folder / f"eval-{split}"
        argv = ["eval", "--checkpoint", str(final), "--episodes", str(grid.eval_episodes), "--seed", str(grid.eval_seed),
                "--workers", str(grid.workers), "--device", device, "--out", str(out)]
        if split != "train":
            argv += ["--split", split]
        if grid.in_process:
            argv.append("--in-process")
        _cli(argv)
        evals[split] = json.loads((out / "results.json").read_text())
    # paths relative to the trial folder: the experiment folder may be moved or shipped
    result = {"method": spec.method, "variant": spec.variant, "seed": spec.seed, "steps": grid.steps,
              "checkpoint": str(final.relative_to(folder)), "success": {s: e["success_rate"] for s, e in evals.items()},
              "ci95": {s: e["ci95"] for s, e in evals.items()},
              "final_distance": {s: e["final_distance"]["mean"] for s, e in evals.items()},
              "progress_csv": "run/progress.csv",
              "code": {**(code or {}), "package": str(Path(hacman_drake.__file__).parent)}}
    tmp = result_path.with_suffix(".tmp")
    tmp.write_text(json.dumps(result, indent=2))
    os.replace(tmp, result_path)
    return result
