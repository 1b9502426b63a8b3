"""`objects build`: generate the procedural set, filter it as in Appendix A.1, split it, write it.

Everything is staged first and moved into place only when the whole build succeeded, so an
interrupted build leaves the checked-in set untouched. Deterministic from `seed`: instance
shapes, drop poses and the split all derive from it through numpy SeedSequences.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from tqdm import tqdm

from hacman_drake.objects.assets import (
    PipelineConfig,
    commit_staged,
    remove_object,
    stage_object,
    staging_root,
)
from hacman_drake.objects.dataset import CYLINDRICAL, SINGLE_CUBE, SPLIT_FILE, SPLITS, object_dirs
from hacman_drake.objects.families import FAMILIES, generate
from hacman_drake.objects.mesh_pipeline import MeshError
from hacman_drake.objects.stability import SimulationDiverged
from hacman_drake.objects.stable_poses import OBJECTS_DIR, ObjectMeta, record_drops, repo_relative

REPORT_FILE = OBJECTS_DIR / "filter_report.yaml"
CUBE_SDF = Path(__file__).resolve().parents[2] / "sdf" / "objects" / "cube.sdf"

# Category colours for visuals and the preview (tab20-like, fixed so builds are byte-stable).
PALETTE = [
    (0.12, 0.47, 0.71), (1.00, 0.50, 0.05), (0.17, 0.63, 0.17), (0.84, 0.15, 0.16), (0.58, 0.40, 0.74),
    (0.55, 0.34, 0.29), (0.89, 0.47, 0.76), (0.50, 0.50, 0.50), (0.74, 0.74, 0.13), (0.09, 0.75, 0.81),
    (0.68, 0.78, 0.91), (1.00, 0.73, 0.47), (0.60, 0.87, 0.54), (1.00, 0.60, 0.59), (0.77, 0.69, 0.84),
]


@dataclass(frozen=True)
class BuildConfig:
    seed: int = 0
    instances_per_category: int = 5
    drops: int = 100  # per object (paper: 100); also the number of stable-pose attempts
    max_unstable_fraction: float = 0.10  # paper A.1
    max_flatness: float = 1.5  # paper A.1: second-smallest / smallest extent
    workers: int = 2
    split_sizes: tuple[int, int, int] = (32, 7, 5)  # train, unseen-instance, unseen-category
    unseen_categories: int = 4  # paper: 5 unseen-category objects from 4 categories
    cylindrical_sizes: tuple[int, int, int] = (9, 3, 4)  # paper App. A.1: the cylindrical subset per split
    pipeline: PipelineConfig = field(default_factory=PipelineConfig)


@dataclass
class Job:
    name: str
    category: str
    instance_seed: int
    drop_seed: int
    rgba: tuple[float, float, float, float]


def _seed(*keys: int) -> int:
    return int(np.random.SeedSequence(list(keys)).generate_state(1)[0])


def plan(cfg: BuildConfig) -> list[Job]:
    jobs = []
    for ci, cat in enumerate(FAMILIES):
        for k in range(cfg.instances_per_category):
            jobs.append(Job(f"{cat}_{k:02d}", cat, _seed(cfg.seed, 0, ci, k), _seed(cfg.seed, 1, ci, k),
                            (*PALETTE[ci % len(PALETTE)], 1.0)))
    return jobs


def _run_job(args: tuple[Job, Path, BuildConfig]) -> dict:
    """Worker: one object end to end inside the staging root; returns a report row."""
    job, root, cfg = args
    t0 = time.perf_counter()
    row = {"name": job.name, "category": job.category}
    try:
        raw = generate(job.category, job.instance_seed)
        staged = stage_object(
            raw, job.name, job.category, root, cfg.pipeline,
            cylindrical=FAMILIES[job.category].cylindrical, source="procedural",
            generator={"family": job.category, "seed": job.instance_seed}, rgba=job.rgba,
            drops=cfg.drops, drop_seed=job.drop_seed, skip_drops_if_flat=cfg.max_flatness,
        )
    except SimulationDiverged as err:  # a contact artifact, as A.1's filter means: drop the object
        row.update(status="filtered", reason=f"diverged: {err}")
        return row
    except (MeshError, ValueError, RuntimeError) as err:
        row.update(status="error", reason=str(err))
        return row
    m = staged.meta
    row.update(
        flatness=m.flatness, convex_pieces=m.convex_pieces, volume_error=m.volume_error,
        decomposition=m.decomposition, drops=m.drops.get("n", 0),
        unstable_fraction=None if np.isnan(staged.unstable_fraction) else round(float(staged.unstable_fraction), 4),
        seconds=round(time.perf_counter() - t0, 2),
    )
    if m.flatness > cfg.max_flatness:
        row.update(status="filtered", reason=f"flat: extent ratio {m.flatness:.2f} > {cfg.max_flatness}")
    elif staged.unstable_fraction > cfg.max_unstable_fraction:
        row.update(status="filtered", reason=(
            f"unstable: {m.drops['unstable']}/{m.drops['n']} drops still moving after {m.drops['settle_s']} s "
            f"(> {cfg.max_unstable_fraction:.0%})"))
    else:
        row.update(status="kept", reason="")
    return row


def make_split(kept: dict[str, ObjectMeta], cfg: BuildConfig) -> dict[str, list[str]]:
    """train / unseen-instance (train categories) / unseen-category (absent from train) / reserve,
    plus the cylindrical subset of each (`cylindrical`: split -> objects).

    Redraws (deterministically) until each split holds enough cylindrical objects for the paper's
    9 / 3 / 4 subset.
    """
    n_train, n_ui, n_uc = cfg.split_sizes
    by_cat: dict[str, list[str]] = {}
    for name in sorted(kept):
        by_cat.setdefault(kept[name].category, []).append(name)
    rng = np.random.default_rng(_seed(cfg.seed, 2))
    for _ in range(1000):
        cats = sorted(by_cat)
        uc_cats = list(rng.choice(cats, cfg.unseen_categories, replace=False))
        uc_pool = [n for c in uc_cats for n in by_cat[c]]
        if len(uc_pool) < n_uc:
            continue
        uc = [str(rng.choice(by_cat[c])) for c in uc_cats]  # one per unseen category ...
        rest = [n for n in uc_pool if n not in uc]
        uc += [str(n) for n in rng.choice(rest, n_uc - len(uc), replace=False)] if n_uc > len(uc) else []
        train_cats = [c for c in cats if c not in uc_cats]
        multi = [c for c in train_cats if len(by_cat[c]) >= 2]
        if len(multi) < n_ui:
            continue
        ui_cats = rng.choice(multi, n_ui, replace=False) if n_ui <= len(multi) else multi
        ui = [str(rng.choice(by_cat[c])) for c in ui_cats]
        pool = [n for c in train_cats for n in by_cat[c] if n not in ui]
        if len(pool) < n_train:
            raise RuntimeError(f"only {len(pool)} objects left for train, need {n_train}; build more instances")
        # every train category (and so every unseen-instance category) keeps one object in train
        must = [str(rng.choice([n for n in by_cat[c] if n not in ui])) for c in train_cats]
        if len(must) > n_train:
            raise RuntimeError(f"{len(train_cats)} train categories do not fit in {n_train} train objects")
        others = [n for n in pool if n not in must]
        train = must + [str(n) for n in rng.choice(others, n_train - len(must), replace=False)]
        split = {"train": sorted(train), "unseen-instance": sorted(ui), "unseen-category": sorted(uc)}
        cyl = {s: [n for n in split[s] if kept[n].cylindrical] for s in SPLITS}
        if all(len(cyl[s]) >= k for s, k in zip(SPLITS, cfg.cylindrical_sizes)):
            used = {n for s in split.values() for n in s}
            split["reserve"] = sorted(n for n in kept if n not in used)
            split[CYLINDRICAL] = _cylindrical_subset(cyl, kept, cfg.cylindrical_sizes, rng)
            return split
    raise RuntimeError("no split satisfies the constraints; build more instances")


def _cylindrical_subset(cyl: dict[str, list[str]], kept: dict[str, ObjectMeta], sizes: tuple[int, int, int],
                        rng: np.random.Generator) -> dict[str, list[str]]:
    """The subset's unseen instances are drawn first; its train part then keeps one object of each of
    their categories, so they stay unseen *instances* within the cylindrical variants too."""
    n_train, n_ui, n_uc = sizes
    ui = sorted(str(n) for n in rng.choice(cyl["unseen-instance"], n_ui, replace=False))
    uc = sorted(str(n) for n in rng.choice(cyl["unseen-category"], n_uc, replace=False))
    must: list[str] = []
    for cat in sorted({kept[n].category for n in ui}):
        same = [n for n in cyl["train"] if kept[n].category == cat]
        if same:
            must.append(str(rng.choice(same)))
    rest = [n for n in cyl["train"] if n not in must]
    train = sorted(must + [str(n) for n in rng.choice(rest, n_train - len(must), replace=False)])
    return {"train": train, "unseen-instance": ui, "unseen-category": uc}


def write_split(split: dict[str, list[str]], seed: int, cube: str = SINGLE_CUBE) -> None:
    cylindrical = dict(split)
    subset = cylindrical.pop(CYLINDRICAL)
    SPLIT_FILE.write_text(yaml.safe_dump({
        "seed": seed,
        "note": "generated by `hacman-drake objects build` (or `objects resplit`); cylindrical = the paper's "
                "Cylindrical Objects, a 9 / 3 / 4 subset of train / unseen-instance / unseen-category",
        "splits": cylindrical,
        CYLINDRICAL: subset,
        "single-cube": [cube],
    }, sort_keys=False))


def resplit(cfg: BuildConfig) -> dict[str, list[str]]:
    """Redraw the split of the procedural objects already built (no generation, no drops)."""
    kept = {name: ObjectMeta.load(d) for name, d in object_dirs().items()
            if name != SINGLE_CUBE and ObjectMeta.load(d).source == "procedural"}
    split = make_split(kept, cfg)
    write_split(split, cfg.seed)
    return split


def build_cube(cfg: BuildConfig) -> ObjectMeta:
    """The station's primitive 6 cm cube: stable poses from the same drop procedure."""
    meta = ObjectMeta(name=SINGLE_CUBE, category="cube", cylindrical=False, source="primitive",
                      sdf=repo_relative(CUBE_SDF), mass_kg=0.0, extent_m=[0.0, 0.0, 0.0], convex_pieces=1,
                      decomposition="primitive box")
    record_drops(meta, OBJECTS_DIR / SINGLE_CUBE, CUBE_SDF, cfg.drops, _seed(cfg.seed, 3), cfg.pipeline.drop)
    return meta


def build(cfg: BuildConfig, progress: bool = True) -> dict:
    """Generate, filter, split and write the set; returns the report it also writes."""
    t0 = time.perf_counter()
    jobs = plan(cfg)
    with staging_root() as root:
        args = [(j, root, cfg) for j in jobs]
        if cfg.workers > 1:
            with mp.get_context("spawn").Pool(cfg.workers, maxtasksperchild=8) as pool:
                rows = list(tqdm(pool.imap(_run_job, args), total=len(args), desc="objects", disable=not progress))
        else:
            rows = [_run_job(a) for a in tqdm(args, desc="objects", disable=not progress)]
        kept = {r["name"]: ObjectMeta.load(root / "models" / "objects" / r["name"]) for r in rows if r["status"] == "kept"}
        try:
            split = make_split(kept, cfg)
        except RuntimeError as err:
            dropped = "; ".join(f"{r['name']}: {r['reason']}" for r in rows if r["status"] != "kept")
            raise RuntimeError(f"{err} (kept {len(kept)} of {len(rows)}; {dropped})") from None
        # Swap the procedural set: old procedural objects out, new ones in (imported ones stay).
        for name, d in object_dirs().items():
            if ObjectMeta.load(d).source == "procedural":
                remove_object(name)
        for name in kept:
            commit_staged(root, name)
    cube = build_cube(cfg)
    write_split(split, cfg.seed, cube.name)
    seconds = time.perf_counter() - t0
    report = {
        "seed": cfg.seed,
        "drops_per_object": cfg.drops,
        "settle_s": cfg.pipeline.drop.settle_s,
        "time_step_s": cfg.pipeline.drop.time_step_s,
        "contact_approximation": cfg.pipeline.drop.contact_approximation,
        "max_unstable_fraction": cfg.max_unstable_fraction,
        "max_flatness": cfg.max_flatness,
        "generated": len(rows),
        "kept": len(kept),
        "filtered_flat": sum(r.get("reason", "").startswith("flat") for r in rows),
        "filtered_unstable": sum(r.get("reason", "").startswith("unstable") for r in rows),
        "filtered_diverged": sum(r.get("reason", "").startswith("diverged") for r in rows),
        "errors": sum(r["status"] == "error" for r in rows),
        "split_sizes": {k: len(v) for k, v in split.items() if k != CYLINDRICAL},
        "cylindrical_sizes": {k: len(v) for k, v in split[CYLINDRICAL].items()},
        "build_seconds": round(seconds, 1),
        "workers": cfg.workers,
        "objects": rows,
    }
    REPORT_FILE.write_text(yaml.safe_dump(report, sort_keys=False))
    return report


def summary_lines(report: dict) -> list[str]:
    lines = [
        f"generated {report['generated']}, kept {report['kept']}, filtered {report['filtered_flat']} flat + "
        f"{report['filtered_unstable']} unstable + {report.get('filtered_diverged', 0)} diverged, "
        f"{report['errors']} errors; "
        f"{report['drops_per_object']} drops/object; {report['build_seconds']} s",
        "split: " + ", ".join(f"{k} {v}" for k, v in report["split_sizes"].items()),
    ]
    for r in report["objects"]:
        if r["status"] != "kept":
            lines.append(f"  {r['status']:8s} {r['name']:18s} {r['reason']}")
    return lines

