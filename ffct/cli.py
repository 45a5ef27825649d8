"""The ``ffct`` command.

Each public module of :mod:`ffct.commands` registers its subcommands in
:data:`COMMANDS` through :func:`command` (so adding a command is adding a module);
each gets an ``argparse`` subparser and returns a process exit code. Command modules
import nothing heavy at module level: ``ffct --help`` lists them without importing
Pinocchio, and only the selected command configures its arguments (which may import
the library, e.g. to list the catalog robots).

Every argument is checked before anything is computed; a bad one, and every
:class:`~ffct.errors.FfctError` raised later, is reported as one line on stderr with
exit code 2, never as a traceback (see :data:`EXIT_CODES`).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shlex
import sys
import textwrap
from collections.abc import Callable, Sequence
from typing import NoReturn

from ffct.errors import FfctError

Handler = Callable[[argparse.Namespace], int]
COMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None], Handler]] = {}

#: What the exit codes of ``ffct`` mean (also the epilog of ``ffct --help``).
EXIT_CODES = {
    0: "success",
    1: "the operating system failed a write (disk full, I/O error); the output folder "
       "keeps the previous run",
    2: "invalid arguments or input, reported as one line before anything is computed "
       "(unknown robot or scenario, a value out of range, --out an existing file or not "
       "writable), or an ffct error while running (e.g. a singular configuration)",
    130: "interrupted (Ctrl-C); the output folder keeps the previous run",
}


class UsageError(FfctError, ValueError):
    """Arguments of an ``ffct`` subcommand that do not fit together (exit code 2)."""


def command(name: str, help_text: str,
            configure: Callable[[argparse.ArgumentParser], None]) -> Callable[[Handler], Handler]:
    """Register a subcommand: ``configure`` adds its arguments, the handler runs it."""
    def wrap(handler: Handler) -> Handler:
        COMMANDS[name] = (help_text, configure, handler)
        return handler
    return wrap


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Shows each option's default (unless it is empty or the help already says it)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        empty = action.default is None or action.default is False or action.default == []
        if empty or action.default is argparse.SUPPRESS or "default" in text:
            return text
        return super()._get_help_string(action)


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line: ``ffct CMD: error: ...``."""

    def error(self, message: str) -> NoReturn:
        """Print one line and exit with code 2 (argparse prints usage first)."""
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")

    def _check_value(self, action: argparse.Action, value: object) -> None:
        """Refuse a value outside ``choices`` with the closest ones: "did you mean ...?"."""
        from ffct.errors import suggestion

        choices = action.choices
        if choices is not None and value not in choices:
            names = list(choices)
            raise argparse.ArgumentError(
                action, f"invalid choice: {value!r}; {suggestion(value, names)}choose from "
                        f"{', '.join(repr(c) for c in names)}")


def _epilog() -> str:
    lines = ["exit codes:"]
    for code, text in EXIT_CODES.items():
        lines += textwrap.wrap(text, 78, initial_indent=f"  {code:<5d}",
                               subsequent_indent=" " * 7)
    return "\n".join(lines)


def build_parser(selected: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser of the ``ffct`` command.

    Args:
        selected: Subcommands whose arguments are configured (``None``: all). The
            others are listed with their one-line help only, which keeps
            ``ffct --help`` free of library imports.
    """
    from ffct import __version__

    _load_subcommands()
    parser = Parser(
        prog="ffct", formatter_class=HelpFormatter, epilog=_epilog(),
        description="Computed-torque control of free-flying robots: full-order vs "
                    "simplified.\nRun 'ffct COMMAND --help' for a command's arguments.")
    parser.add_argument("--version", action="version", version=f"ffct {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (help_text, configure, handler) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text,
                           formatter_class=HelpFormatter,
                           epilog="exit codes: 0 success, 1 a write failed, 2 invalid "
                                  "arguments or input, 130 interrupted (see ffct --help)")
        if selected is None or name in selected:
            configure(p)
        p.set_defaults(handler=handler, parser=p)
    return parser


def explicit_command(parser: argparse.ArgumentParser, args: argparse.Namespace) -> str:
    """The command line of a run with every argument spelled out (defaults included)."""
    words = ["ffct", args.command]
    seen = set()  # a dest two actions share (--robot and a positional robot) is spelled once
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction) or not action.dest or action.dest in seen:
            continue
        seen.add(action.dest)
        value = getattr(args, action.dest, None)
        values = value if isinstance(value, list) else [value]
        if not action.option_strings:
            words += [str(v) for v in values if v is not None]
        elif isinstance(action, argparse._StoreTrueAction):
            words += [action.option_strings[-1]] if value else []
        else:
            for v in values:
                if v is not None:
                    words += [action.option_strings[-1], str(v)]
    return shlex.join(words)


def _load_subcommands() -> None:
    """Import every public module of :mod:`ffct.commands`; each registers its commands."""
    import importlib
    import pkgutil

    import ffct.commands

    for info in sorted(pkgutil.iter_modules(ffct.commands.__path__), key=lambda m: m.name):
        if not info.name.startswith("_"):
            importlib.import_module(f"ffct.commands.{info.name}")


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _one_line_warnings(prog: str) -> Callable[..., str]:
    """A ``warnings.formatwarning`` that shows ffct's warnings as ``PROG: warning: ...``.

    Only the format changes (not ``showwarning``), so filters and recorders such as
    ``warnings.catch_warnings(record=True)`` still see every warning.
    """
    import warnings

    from ffct.errors import FfctWarning

    default = warnings.formatwarning

    def format_warning(message: Warning | str, category: type[Warning], filename: str,
                       lineno: int, line: str | None = None) -> str:
        if issubclass(category, FfctWarning):
            return f"{prog}: warning: {_one_line(message)}\n"  # type: ignore[arg-type]
        return default(message, category, filename, lineno, line)
    return format_warning


def _claimed(args: argparse.Namespace) -> contextlib.AbstractContextManager[object]:
    """The lock of the run's output folder, held while the command runs (see _output)."""
    if not getattr(args, "claims_out", False):
        return contextlib.nullcontext()
    from ffct.commands._output import claim

    return claim(args.out, args.command)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``ffct`` command; returns the exit code (see :data:`EXIT_CODES`).

    ffct's own warnings (:class:`~ffct.errors.FfctWarning`, e.g. URDF repairs) are
    printed as one ``ffct CMD: warning: ...`` line each.
    """
    import warnings

    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv[:1])
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or an argument error already printed
        return exc.code if isinstance(exc.code, int) else 2
    args.command_line = shlex.join(["ffct", *argv])
    args.explicit_command = explicit_command(args.parser, args)
    prog = f"ffct {args.command}"
    formatwarning = warnings.formatwarning
    warnings.formatwarning = _one_line_warnings(prog)
    try:
        with _claimed(args):
            return int(args.handler(args))
    except FfctError as exc:
        print(f"{prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # stdout closed early (``ffct info | head``): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as exc:
        print(f"{prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{prog}: interrupted; the output folder keeps the previous run",
              file=sys.stderr)
        return 130
    finally:
        warnings.formatwarning = formatwarning


if __name__ == "__main__":
    # run through the importable module, where ffct.commands register their subcommands
    from ffct.cli import main as _main

    sys.exit(_main())
