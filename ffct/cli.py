"""The ``ffct`` command.

Each module of :mod:`ffct.commands` registers its subcommands in :data:`COMMANDS`
through :func:`command` (so adding a command is adding a module); each gets an
``argparse`` subparser and returns a process exit code. Every :class:`FfctError` is
reported as one line on stderr with exit code 2, never as a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from ffct import catalog
from ffct.errors import FfctError
from ffct.robot import Robot

Handler = Callable[[argparse.Namespace], int]
COMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None], Handler]] = {}


def command(name: str, help_text: str,
            configure: Callable[[argparse.ArgumentParser], None]) -> Callable[[Handler], Handler]:
    """Register a subcommand: ``configure`` adds its arguments, the handler runs it."""
    def wrap(handler: Handler) -> Handler:
        COMMANDS[name] = (help_text, configure, handler)
        return handler
    return wrap


def add_robot_arguments(p: argparse.ArgumentParser, nargs: str | None = None) -> None:
    """Arguments that select a robot: a catalog name or URDF path, and its base kind."""
    p.add_argument("robot", nargs=nargs, help=f"catalog robot ({', '.join(catalog.names())}) "
                   "or a URDF path")
    p.add_argument("--base", default="free-flyer", choices=["free-flyer", "planar", "fixed"],
                   help="base kind for a URDF path (default: free-flyer)")
    p.add_argument("--endpoint", action="append", default=None, metavar="[ARM=]FRAME",
                   help="endpoint frame of an arm, repeatable (URDF paths only)")
    p.add_argument("--lock", action="append", default=[], metavar="JOINT",
                   help="joint to lock, repeatable (URDF paths only)")


def robot_from_args(name: str, args: argparse.Namespace) -> Robot:
    """Load the robot that :func:`add_robot_arguments` describes."""
    if name in catalog.CATALOG:
        return catalog.load(name)
    endpoints = None
    if args.endpoint:
        pairs = [e.split("=", 1) if "=" in e else (None, e) for e in args.endpoint]
        if all(k is not None for k, _ in pairs):
            endpoints = dict(pairs)
        else:
            endpoints = [f for _, f in pairs]
    return catalog.load(name, base=args.base, endpoints=endpoints, locked_joints=args.lock)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``ffct`` command."""
    _load_subcommands()
    parser = argparse.ArgumentParser(
        prog="ffct",
        description="Computed-torque control of free-flying robots: full-order vs simplified.")
    from ffct import __version__

    parser.add_argument("--version", action="version", version=f"ffct {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (help_text, configure, handler) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        configure(p)
        p.set_defaults(handler=handler)
    return parser


def _load_subcommands() -> None:
    """Import every module of :mod:`ffct.commands`; each registers its subcommands."""
    import importlib
    import pkgutil

    import ffct.commands

    for info in sorted(pkgutil.iter_modules(ffct.commands.__path__), key=lambda m: m.name):
        importlib.import_module(f"ffct.commands.{info.name}")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``ffct`` command; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args))
    except FfctError as exc:
        print(f"ffct {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    # run through the importable module, where ffct.commands register their subcommands
    from ffct.cli import main as _main

    sys.exit(_main())
