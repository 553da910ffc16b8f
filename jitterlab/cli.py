"""The `jitterlab` command: a thin dispatcher over the modules in `jitterlab.commands`.

Each subcommand module defines ``HELP``, ``add_arguments(parser)`` and ``run(args) -> int`` and keeps its heavy
imports inside ``run``, so that ``jitterlab serve`` never loads torch and ``--help`` stays instant.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys
import traceback
from collections.abc import Sequence
from types import ModuleType

from jitterlab import commands


class UserError(Exception):
    """A problem the user can fix; printed as one line, exit code 2."""


def _command_modules() -> list[tuple[str, ModuleType]]:
    found = []
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"jitterlab.commands.{info.name}")
        found.append((info.name.replace("_", "-"), module))
    return found


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="jitterlab",
        description="Noise, smoothing, metrics and perceptual ranking studies for 3D human motion.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module in _command_modules():
        # argparse %-formats help strings; a HELP that speaks of "% of noise" must not break --help
        cmd = sub.add_parser(name, help=module.HELP.replace("%", "%%"), description=module.HELP)
        module.add_arguments(cmd)
        cmd.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except (UserError, ValueError, FileNotFoundError, PermissionError) as exc:
        # A user's mistake is one line, never a traceback.
        print(f"jitterlab {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"jitterlab {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug of ours: still one line, the traceback only on request
        if os.environ.get("JITTERLAB_DEBUG"):
            traceback.print_exc()
        print(
            f"jitterlab {args.command}: internal error: {type(exc).__name__}: {exc} "
            "(set JITTERLAB_DEBUG=1 to see the traceback)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    # Run through the importable module so that `jitterlab.cli.UserError` raised by a command is this class.
    from jitterlab.cli import main as _main

    sys.exit(_main())
