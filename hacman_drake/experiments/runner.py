"""Running a grid on Ray Tune: each (method, variant, seed) is one trial; the same grid runs on this
machine's local Ray or, with `address`, on a Ray cluster.

Nothing here schedules or retries by itself: Tune places trials on the CPUs it has
(`cpus_per_trial` each), retries a crashed trial (`max_failures`), and `Tuner.restore` picks an
interrupted experiment up where it stopped. Each trial also resumes its own training from its
last checkpoint (experiments/trial.py), so no finished work is redone. A Tune experiment is
named by the grid it runs: grow a grid (more methods, seeds or steps) and the next run is a new
experiment over the same trial folders, in which the finished trials return at once.
"""

from __future__ import annotations

import dataclasses as dc
import hashlib
import json
import os
from pathlib import Path

from hacman_drake.experiments.grid import Grid, TrialSpec


def _trainable(config: dict) -> None:
    """A Tune function trainable: `config["trial"]` is the grid_search choice of this trial."""
    from ray import tune

    from hacman_drake.experiments.trial import run_trial

    grid = Grid(**config["grid"])
    spec = TrialSpec(**config["trial"])
    result = run_trial(grid, spec, Path(config["root"]), device=config["device"], code=config.get("code"))
    tune.report({**{f"success_{k}": v for k, v in result["success"].items()}, "trial": spec.key})


def code_snapshot(out: Path) -> dict | None:
    """Ray's runtime_env that ships this checkout (package, sdf/, models/) to every trial.

    Trials then import the code as it was when the grid started: editing the package while a grid
    runs cannot hand a trial a mix of old and new modules (it once failed one with an ImportError),
    and a cluster's nodes (`--address`) need the dependencies but not the checkout. Ray skips what
    .gitignore names (.venv, runs/); .git, the shipped results and the grid's own output stay behind
    too (a trial trains from scratch, on the meshes under models/objects). An installed
    package (no checkout around it) is imported as installed.
    """
    from hacman_drake import REPO_ROOT

    if not (REPO_ROOT / "pyproject.toml").exists():
        return None
    excludes = [".git", "__pycache__", "/models/checkpoints", "/models/crosscheck", "/models/experiments"]
    if out.is_relative_to(REPO_ROOT):
        excludes.append("/" + out.relative_to(REPO_ROOT).as_posix())
    return {"working_dir": str(REPO_ROOT), "excludes": excludes}


def code_version() -> dict:
    """The commit the grid started from (and whether the checkout had changes), for each result."""
    import subprocess

    from hacman_drake import REPO_ROOT

    def git(*argv: str) -> str:
        try:
            return subprocess.run(["git", *argv], cwd=REPO_ROOT, capture_output=True, text=True,
                                  timeout=30).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""

    commit = git("rev-parse", "HEAD")
    return {"commit": commit or None, "dirty": bool(git("status", "--porcelain", "--untracked-files=no"))
            if commit else None}


def experiment_name(grid: Grid) -> str:
    """The Tune experiment of this exact grid (a restored experiment keeps the trials it was made with)."""
    digest = hashlib.sha1(json.dumps(dc.asdict(grid), sort_keys=True).encode()).hexdigest()[:10]
    return f"tune-{digest}"


def run_grid(grid: Grid, out: str | Path, address: str | None = None, num_cpus: int | None = None,
             device: str = "cpu", max_failures: int = 2) -> Path:
    """Run every trial of `grid` under `out` (resuming what is there); return `out`."""
    import ray
    from ray import tune

    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    grid.check_methods_build()
    runtime_env = code_snapshot(out)
    if address:
        ray.init(address=address, log_to_driver=False, runtime_env=runtime_env)
    else:
        ray.init(num_cpus=num_cpus or os.cpu_count(), include_dashboard=False, log_to_driver=False,
                 runtime_env=runtime_env)
    try:
        trainable = tune.with_resources(_trainable, {"cpu": grid.cpus_per_trial})
        name = experiment_name(grid)
        path = str(out / "ray" / name)
        if tune.Tuner.can_restore(path):
            tuner = tune.Tuner.restore(path, trainable, resume_errored=True)
        else:
            space = {"grid": dc.asdict(grid), "root": str(out), "device": device, "code": code_version(),
                     "trial": tune.grid_search([dc.asdict(t) for t in grid.trials()])}
            tuner = tune.Tuner(trainable, param_space=space, run_config=tune.RunConfig(
                storage_path=str(out / "ray"), name=name, verbose=0,
                failure_config=tune.FailureConfig(max_failures=max_failures)))
        results = tuner.fit()
        errors = [str(r.error) for r in results if r.error is not None]
        if errors:
            raise RuntimeError(f"{len(errors)} trial(s) failed; first: {errors[0]}")
    finally:
        ray.shutdown()
    return out
