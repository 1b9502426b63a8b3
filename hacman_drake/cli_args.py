"""Argument types shared by the commands: sizes and output folders are checked where they enter,
so `--steps 0` or `--out some_file` is an argparse error (one line, rc 2), not a run or a traceback."""

from __future__ import annotations

import argparse
from pathlib import Path

RUNS_DIR = Path("runs")  # default home of command outputs; gitignored, relative to the working directory


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def out_dir(text: str) -> Path:
    """A folder to write into: absent (it is created) or a directory, never an existing file."""
    path = Path(text)
    for p in (path, *path.parents):
        if p.exists():
            if not p.is_dir():
                why = "it is a file" if p == path else f"{p} is a file"
                raise argparse.ArgumentTypeError(f"{text!r} cannot be an output folder: {why}")
            break
    return path


def check_out_dir(path: str | Path) -> str | None:
    """The out_dir check for defaults and paths built in code: an error message, or None when fine."""
    try:
        out_dir(str(path))
    except argparse.ArgumentTypeError as err:
        return str(err)
    return None


def env_opts(items: list[str]) -> dict:
    """`--env-opt KEY=VALUE` items as make_env overrides (values read as YAML: 5, true, [0.8, 1.2], 1e9)."""
    from hacman_drake.config_checks import command_line_value

    out = {}
    for item in items:
        if "=" not in item:
            raise SystemExit(f"--env-opt {item!r} must look like key=value")
        k, v = item.split("=", 1)
        out[k] = command_line_value(v)
    return out
