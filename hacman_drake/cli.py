"""`hacman-drake <command>`: each command lives in the module that owns it and is imported lazily."""

from __future__ import annotations

import argparse
import importlib
import sys

# command -> module exposing add_parser(subparsers) that sets `func` on its parser
COMMANDS = {
    "demo": "hacman_drake.demo",
    "train": "hacman_drake.learning.commands",
    "eval": "hacman_drake.learning.commands",
    "ship": "hacman_drake.learning.commands",
    "compare": "hacman_drake.learning.commands",
    "objects": "hacman_drake.objects.commands",
    "crosscheck": "hacman_drake.twin.commands",
    "run": "hacman_drake.policy.commands",
    "experiment": "hacman_drake.experiments.commands",
}


def build_parser(argv: list[str]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hacman-drake", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    # Only import the module of the command asked for, so `demo` never imports torch training code.
    wanted = argv[0] if argv and argv[0] in COMMANDS else None
    for module in dict.fromkeys(COMMANDS.values()):
        names = [n for n, m in COMMANDS.items() if m == module]
        if wanted is not None and wanted not in names:
            for name in names:  # listed in --help, never imported
                sub.add_parser(name)
            continue
        try:
            importlib.import_module(module).add_parser(sub)
        except ModuleNotFoundError as err:
            if err.name != module:
                raise
            for name in names:
                sub.add_parser(name, help="(not available in this build)")
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser(argv).parse_args(argv)
    func = getattr(args, "func", None)
    if func is None:
        print(f"hacman-drake: command {args.command!r} is not available in this build", file=sys.stderr)
        return 2
    return int(func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
