"""`hacman-drake objects {import,build,list,preview}`.

Errors a user can fix (bad mesh, bad name) print one line and return 1, with no traceback.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from pathlib import Path

# Import (not the checked-in build, which keeps its recorded settings): CoACD at 0.1 first.
IMPORT_COARSE_THRESHOLD = 0.1


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("objects", help="object set: import meshes, build the procedural set, list")
    sub = p.add_subparsers(dest="objects_command", required=True)

    imp = sub.add_parser("import", help="turn a mesh (OBJ/STL/PLY/...) into a simulation-ready object")
    imp.add_argument("mesh", type=Path)
    imp.add_argument("--category", required=True)
    imp.add_argument("--name", default=None, help="object name (default: the file name)")
    imp.add_argument("--density", type=float, default=500.0, help="kg/m^3 (default 500)")
    imp.add_argument("--unit-scale", type=float, default=1.0, help="multiply raw coordinates first (mm: 0.001)")
    imp.add_argument("--cylindrical", action="store_true", help="mark as part of the cylindrical subset")
    imp.add_argument("--drops", type=int, default=100, help="drop tests / stable-pose attempts (default 100)")
    imp.add_argument("--seed", type=int, default=0)
    imp.add_argument("--max-pieces", type=int, default=12, help="cap on convex pieces (contact cost)")
    imp.add_argument("--coarse-threshold", type=float, default=IMPORT_COARSE_THRESHOLD,
                     help="CoACD at this threshold first, kept if it fills --max-pieces (0: only the fine 0.04; "
                          "faster on complex shapes, sometimes a larger volume error)")
    imp.add_argument("--hull-vertices", type=int, default=48,
                     help="cap on vertices per convex piece (contact cost; 0: no cap; default 48)")
    imp.add_argument("--workers", default="2",
                     help="processes for the drop tests: a number, or auto (the idle cores, at most 2); default 2")
    imp.add_argument("--progress", choices=["auto", "on", "off"], default="auto",
                     help="progress bar on stderr (auto: when stderr is a terminal)")
    imp.add_argument("--force", action="store_true", help="replace an existing object of that name")
    imp.add_argument("--root", type=Path, default=None,
                     help="repository-like tree to write models/objects and sdf/objects into (default: this repo)")
    imp.set_defaults(func=cmd_import)

    b = sub.add_parser("build", help="generate, filter (A.1), split and write the procedural object set")
    b.add_argument("--seed", type=int, default=0)
    b.add_argument("--drops", type=int, default=100, help="drops per object for filter + stable poses (paper: 100)")
    b.add_argument("--instances", type=int, default=5, help="instances per category")
    b.add_argument("--workers", type=int, default=2)
    b.add_argument("--contact-approximation", default="sap", choices=["sap", "lagged", "similar", "lagrange"],
                   help="discrete contact solver of the drop rig (default sap)")
    b.add_argument("--time-step", type=float, default=0.002, help="drop rig plant step in s (default 0.002)")
    b.add_argument("--no-preview", action="store_true", help="skip the PNG grid")
    b.set_defaults(func=cmd_build)

    rs = sub.add_parser("resplit", help="redraw the train / unseen / cylindrical split of the built objects (no drops)")
    rs.add_argument("--seed", type=int, default=0)
    rs.set_defaults(func=cmd_resplit)

    ls = sub.add_parser("list", help="table of objects: name, category, split, pieces, mass, poses, extent")
    ls.add_argument("set", nargs="?", default=None, help="an object set (all, train, ...); default every object")
    ls.set_defaults(func=cmd_list)

    pv = sub.add_parser("preview", help="render the PNG grid of the object set")
    pv.set_defaults(func=cmd_preview)


def _fail(msg: str) -> int:
    print(f"hacman-drake objects: error: {msg}", file=sys.stderr)
    return 1


def cmd_import(args: argparse.Namespace) -> int:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from dataclasses import replace

    from tqdm import tqdm

    from hacman_drake.objects.assets import (PipelineConfig, commit_staged, remove_stale_staging, stage_object,
                                             staging_root)
    from hacman_drake.objects.dataset import SINGLE_CUBE, object_dirs
    from hacman_drake.objects.decompose import DecomposeConfig
    from hacman_drake.objects.mesh_pipeline import MeshConfig, MeshError, load_mesh
    from hacman_drake.objects.stability import idle_cores
    from hacman_drake import REPO_ROOT

    dest = (args.root or REPO_ROOT).resolve()

    name = args.name or re.sub(r"[^a-z0-9_]+", "_", args.mesh.stem.lower()).strip("_")
    if not re.fullmatch(r"[a-z0-9][a-z0-9_\-]*", name or ""):
        return _fail(f"object name {name!r} must be lower-case letters, digits, '_' or '-'")
    if name == SINGLE_CUBE:
        return _fail(f"{name!r} is reserved for the station's cube")
    if name in object_dirs(dest / "models" / "objects") and not args.force:
        return _fail(f"object {name!r} exists; pass --force to replace it or --name to pick another")
    if not (args.density > 0):
        return _fail(f"--density must be positive, got {args.density}")
    if not (args.unit_scale > 0):
        return _fail(f"--unit-scale must be positive, got {args.unit_scale}")
    if args.drops < 1:
        return _fail(f"--drops must be >= 1 (the drops give the stable goal poses), got {args.drops}")
    if args.max_pieces < 1:
        return _fail(f"--max-pieces must be >= 1, got {args.max_pieces}")
    if not (args.coarse_threshold == 0 or 0.04 < args.coarse_threshold < 1):
        return _fail(f"--coarse-threshold must be 0 (off) or in (0.04, 1), got {args.coarse_threshold}")
    if args.hull_vertices != 0 and args.hull_vertices < 8:
        return _fail(f"--hull-vertices must be 0 (no cap) or >= 8, got {args.hull_vertices}")
    if args.workers == "auto":
        workers = idle_cores()
    elif args.workers.isdigit() and int(args.workers) >= 1:
        workers = int(args.workers)
    else:
        return _fail(f"--workers must be auto or an integer >= 1, got {args.workers!r}")
    cfg = PipelineConfig(mesh=MeshConfig(density_kg_m3=args.density),
                         decompose=DecomposeConfig(max_pieces=args.max_pieces, coarse_threshold=args.coarse_threshold or None,
                                                   max_hull_vertices=args.hull_vertices or None))
    t0 = time.perf_counter()
    for stale in remove_stale_staging(dest):
        print(f"removed {stale} left by an import that did not finish", file=sys.stderr)
    bar = tqdm(total=args.drops, desc="drop tests", unit="drop", file=sys.stderr,
               disable={"auto": None, "on": False, "off": True}[args.progress])

    def progress(k: int) -> None:
        if bar.n == 0 and not getattr(bar, "_started", False):
            bar.reset(total=args.drops)  # time the drops, not the repair and decomposition before them
            bar._started = True
        bar.update(k)

    try:
        raw = load_mesh(args.mesh)
        with staging_root(dest) as root:
            staged = stage_object(raw, name, args.category, root, cfg, cylindrical=args.cylindrical,
                                  source="imported", generator={"file": args.mesh.name},
                                  unit_scale=args.unit_scale, drops=args.drops, drop_seed=args.seed, dest=dest,
                                  drop_workers=workers, progress=progress)
            commit_staged(root, name, dest)
    except MeshError as err:
        return _fail(str(err))
    except Exception as err:  # CoACD / Drake failures: still one line, nothing written (staging removed)
        return _fail(f"{args.mesh.name}: {type(err).__name__}: {err}")
    finally:
        bar.close()
    m = staged.meta
    print(f"imported {name} ({args.category}): {m.convex_pieces} convex pieces ({m.decomposition}, "
          f"volume error {m.volume_error:.1%}), mass {m.mass_kg * 1000:.0f} g, extent "
          f"{' x '.join(f'{e * 100:.1f}' for e in m.extent_m)} cm, {m.drops['n'] - m.drops['unstable']} stable poses "
          f"from {m.drops['n']} drops, {time.perf_counter() - t0:.1f} s "
          f"({', '.join(f'{k} {v:.1f} s' for k, v in staged.seconds.items())}; {workers} drop worker{'s' * (workers > 1)})")
    print(f"  sdf: {m.sdf}")
    if m.flatness > 1.5:
        print(f"  warning: flat (extent ratio {m.flatness:.2f} > 1.5); the paper's filter would drop it")
    if staged.unstable_fraction > 0.10:
        print(f"  warning: {staged.unstable_fraction:.0%} of drops still moving after settling; "
              "the paper's filter would drop it")
    return 0


def cmd_build(args: argparse.Namespace) -> int:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from hacman_drake.objects.build import REPORT_FILE, BuildConfig, build, summary_lines

    if args.drops < 1 or args.instances < 1 or args.workers < 1:
        return _fail("--drops, --instances and --workers must be >= 1")
    from hacman_drake.objects.assets import PipelineConfig
    from hacman_drake.objects.stability import DropConfig

    drop = DropConfig(time_step_s=args.time_step, contact_approximation=args.contact_approximation)
    cfg = BuildConfig(seed=args.seed, drops=args.drops, instances_per_category=args.instances, workers=args.workers,
                      pipeline=PipelineConfig(drop=drop))
    try:
        report = build(cfg)
    except RuntimeError as err:
        return _fail(str(err))
    for line in summary_lines(report):
        print(line)
    print(f"report: {REPORT_FILE}")
    if not args.no_preview:
        return cmd_preview(args)
    return 0


def cmd_resplit(args: argparse.Namespace) -> int:
    from hacman_drake.objects.build import BuildConfig, resplit
    from hacman_drake.objects.dataset import CYLINDRICAL, SPLIT_FILE

    try:
        split = resplit(BuildConfig(seed=args.seed))
    except RuntimeError as err:
        return _fail(str(err))
    sizes = ", ".join(f"{k} {len(v)}" for k, v in split.items() if k != CYLINDRICAL)
    cyl = " / ".join(str(len(v)) for v in split[CYLINDRICAL].values())
    print(f"split: {sizes}; cylindrical subset {cyl}; wrote {SPLIT_FILE}")
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    from hacman_drake.objects.dataset import CYLINDRICAL, load_cylindrical, load_object_set, load_spec, object_dirs

    try:
        specs = load_object_set(args.set) if args.set else [load_spec(n) for n in object_dirs()]
        subset = {n for names in load_cylindrical().values() for n in names}
    except (KeyError, ValueError) as err:
        return _fail(err.args[0])
    # `cyl`: in the paper's cylindrical subset (yes), or cylindrical in shape but outside it (shape)
    print(f"{'name':18s} {'category':14s} {'split':16s} {'cyl':>5s} {'pieces':>6s} {'mass_g':>7s} {'poses':>5s}  extent_cm")
    for s in specs:
        ext = " x ".join(f"{e * 100:4.1f}" for e in s.extent_m)
        cyl = "yes" if s.name in subset else ("shape" if s.cylindrical else "-")
        print(f"{s.name:18s} {s.category:14s} {s.split:16s} {cyl:>5s} {s.convex_pieces:6d} {s.mass_kg * 1000:7.1f} "
              f"{len(s.stable_poses):5d}  {ext}")
    n_cyl = sum(s.name in subset for s in specs)
    print(f"{len(specs)} objects, {n_cyl} in the {CYLINDRICAL} subset")
    return 0


def cmd_preview(args: argparse.Namespace) -> int:
    from hacman_drake.objects.preview import PREVIEW_FILE, render_grid

    render_grid(PREVIEW_FILE)
    print(f"preview: {PREVIEW_FILE}")
    return 0
