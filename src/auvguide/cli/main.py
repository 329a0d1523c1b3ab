"""``auvguide`` entry point. Exit codes: 0 success, 1 runtime failure, 2 bad input or usage."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from typing import Sequence

from auvguide import __version__
from auvguide.core.errors import AuvguideError, ConfigError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="auvguide",
        description="3-D LOS path following for AUVs: guidance laws, REMUS 100 simulation, "
        "paper reproduction, sweeps and an Iver 3 backseat driver.",
    )
    parser.add_argument("--version", action="version", version=f"auvguide {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    import auvguide.cli as cli_pkg

    for mod in sorted(pkgutil.iter_modules(cli_pkg.__path__), key=lambda m: m.name):
        if mod.name.startswith("cmd_"):
            module = importlib.import_module(f"auvguide.cli.{mod.name}")
            module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ConfigError as exc:
        print(f"auvguide: error: {exc}", file=sys.stderr)
        return 2
    except AuvguideError as exc:
        print(f"auvguide: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("auvguide: interrupted", file=sys.stderr)
        return 130
    except ImportError as exc:  # a module of an optional extra that is not installed
        from auvguide.extras import missing_extra

        message = missing_extra(exc, args.command)
        if message is None:
            raise
        print(f"auvguide: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
