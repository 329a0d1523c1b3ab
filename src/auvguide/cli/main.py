"""``auvguide`` entry point.

Exit codes: 0 the command did what was asked; 1 a run failed or did not complete (or the system refused an
operation, e.g. a full disk); 2 bad input or usage, with one line naming the option or key, found before
any work starts; 130 interrupted; 141 the reader of standard output went away (``auvguide list | head -1``),
as a shell reports a process ended by SIGPIPE. Errors are one line on standard error, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import shlex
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


def _broken_pipe() -> int:
    # The reader closed the pipe: stop quietly; point stdout at /dev/null so that the interpreter's
    # final flush does not raise again.
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    return 141


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    args.command_line = "auvguide " + " ".join(shlex.quote(a) for a in argv)
    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        return _broken_pipe()
    except ConfigError as exc:
        print(f"auvguide: error: {exc}", file=sys.stderr)
        return 2
    except AuvguideError as exc:
        print(f"auvguide: error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        print(f"auvguide: error: {exc.strerror or exc}{where}", file=sys.stderr)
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
