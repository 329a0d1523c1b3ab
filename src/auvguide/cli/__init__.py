"""Command-line interface. Thin: parses, calls the library, owns exit codes.

Sub-commands live in ``cli/cmd_<name>.py`` modules; each defines ``register(subparsers)`` that adds
its parser and sets ``func(args) -> int``. ``main`` discovers them, so adding a command touches no
other file.
"""
