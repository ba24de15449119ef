"""The `pmeds-ros` command line: dispatches to one module per verb in `pmeds_ros.commands`."""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
from typing import NoReturn

from pmeds_ros.commands import COMMANDS
from pmeds_ros.errors import LINE_CHARACTERS, RigError, error_line, shorten
from pmeds_ros.interface.exit_codes import ExitCode


class Parser(argparse.ArgumentParser):
    """argparse's parser (and its verbs', which take its class) with its error message
    bounded: argparse echoes the offending words, which can be of any length."""

    def error(self, message: str) -> NoReturn:
        super().error(shorten(message, LINE_CHARACTERS))


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every verb, or with `only` of that verb alone: each verb's module is
    imported to build its parser, and some import plotting and scipy (1.7 s), which a
    `pmeds-ros run` need not pay."""
    parser = Parser(
        prog="pmeds-ros",
        description="Virtual test rig for a permanent-magnet electrodynamic suspension (PMEDS) maglev vehicle "
        "with end-field damping plates (the paper: Fu et al., Actuators 2025, 14, 344). SI units throughout.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS if only is None else (only,):
        module = importlib.import_module(f"pmeds_ros.commands.{name}")
        p = sub.add_parser(name, help=module.HELP, description=module.DESCRIPTION)
        module.add_arguments(p)
        p.set_defaults(func=module.execute)
    return parser


def _interrupt(signum: int, _frame: object) -> None:
    raise KeyboardInterrupt(signal.Signals(signum).name)


def parse(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    """The arguments, with KEY=VALUE overrides allowed anywhere on the line (argparse
    alone takes positionals only before the first option; its intermixed parsing does not
    support sub-commands)."""
    args, extra = parser.parse_known_args(argv)
    overrides = [a for a in extra if "=" in a and not a.startswith("-")]
    if overrides and isinstance(getattr(args, "overrides", None), list):
        args.overrides += overrides
        extra = [a for a in extra if a not in overrides]
    if extra:
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    return args


def _silence_stdout() -> None:
    """Send what is still buffered for stdout, and anything printed later, to /dev/null (its
    reader is gone: Python's last flush would fail again, with a traceback)."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)


def main(argv: list[str] | None = None) -> int:
    # A process started in the background by a non-interactive shell inherits SIGINT
    # ignored, and Python then leaves it so: Ctrl-C / SIGINT would not stop a run.
    # SIGTERM (kill) and SIGHUP (a closed terminal) stop a run the same way: every node is
    # stopped and the bag closed.
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, _interrupt)
    words = sys.argv[1:] if argv is None else argv
    if words[:1] == ["run"] and "--attach" in words and "--help" not in words and "-h" not in words:
        from pmeds_ros.attach import attach  # light: the run starts on the serving rig at once

        return attach(words[1:])
    verb = words[0] if words and words[0] in COMMANDS else None  # else: the full parser, for --help and errors
    parser = build_parser(verb)
    args = parse(parser, argv)
    try:
        code: int = args.func(args)
        sys.stdout.flush()  # here, where a closed stdout is caught, not at the interpreter's exit
    except RigError as exc:  # the one place a command's error becomes a message and a status
        print(error_line(exc, "pmeds-ros"), file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("pmeds-ros: interrupted", file=sys.stderr)
        return ExitCode.INTERRUPTED
    except BrokenPipeError:  # stdout's reader went away (`| head`): stopped as by Ctrl-C
        _silence_stdout()
        print("pmeds-ros: stopped: the reader of its output (stdout) went away", file=sys.stderr)
        return ExitCode.INTERRUPTED
    return code


if __name__ == "__main__":
    sys.exit(main())
