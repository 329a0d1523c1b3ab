"""``auvguide example-config``: print a complete commented scenario file."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("example-config", help="print a complete commented scenario file (TOML)")
    p.set_defaults(func=run)


def run(args) -> int:
    from auvguide.scenarios.schema import example_toml

    print(example_toml())
    return 0
