"""`hacman-drake experiment GRID.yaml --out DIR`: run a grid on Ray Tune and write its tables."""

from __future__ import annotations

import argparse
import shlex
import sys

from hacman_drake.cli_args import out_dir, positive_int


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("experiment", help="run methods x variants x seeds on Ray Tune; write TABLE.md/csv, curves")
    p.add_argument("grid", help="grid YAML (see scripts/grids/)")
    p.add_argument("--out", type=out_dir, required=True, help="experiment folder (trials, Ray state, TABLE.md); rerun to resume")
    p.add_argument("--address", default=None, help="Ray cluster address (default: a local Ray on this machine's CPUs)")
    p.add_argument("--num-cpus", type=positive_int, default=None, help="CPUs of the local Ray (default: all)")
    p.add_argument("--device", choices=["cpu", "cuda"], default=None, help="default: cuda when present")
    p.add_argument("--tables-only", action="store_true", help="rewrite the tables from finished trials; run nothing")
    p.set_defaults(func=run_experiment)


def run_experiment(args: argparse.Namespace) -> int:
    from pathlib import Path

    from hacman_drake.experiments.grid import load_grid
    from hacman_drake.experiments.tables import write_tables

    try:
        grid = load_grid(args.grid)
        out = Path(args.out)
        if out.exists() and not out.is_dir():
            raise ValueError(f"--out {out} is a file, not a folder")
        if args.tables_only and not (out / "trials").is_dir():
            raise ValueError(f"--tables-only: {out} holds no trials (run the grid there first)")
        if not args.tables_only:
            import torch

            from hacman_drake.experiments.runner import run_grid

            device = args.device or ("cuda" if torch.cuda.is_available() else "cpu")
            run_grid(grid, out, address=args.address, num_cpus=args.num_cpus, device=device)
    except (ValueError, RuntimeError) as err:
        print(f"hacman-drake experiment: {err}", file=sys.stderr)
        return 2
    command = "hacman-drake " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:2] == ["experiment"] else ""
    paths = write_tables(grid, out, command)
    print(Path(paths["md"]).read_text())
    print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0
