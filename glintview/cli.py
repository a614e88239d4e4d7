"""The command line: ``glintview COMMAND ...``; one module per command in glintview/commands/.

Exit status: 0 done, 1 the work failed, 2 bad input. Errors print as
``glintview: error: ...`` without a traceback unless ``--debug`` is given.
"""

from __future__ import annotations

import argparse
import os
import importlib
import pkgutil
import sys
import warnings

from glintview import __version__, commands
from glintview.errors import BadInput, Notice, WorkFailed


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own usage errors: bad input, status 2
        self.print_usage(sys.stderr)
        self.exit(2, f"glintview: error: {message}\n")


def _command_modules():
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda i: i.name):
        if not info.name.startswith("_"):
            yield importlib.import_module(f"glintview.commands.{info.name}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="glintview", description="Real-time procedural multiscale glints (Zirr & Kaplanyan 2016).")
    parser.add_argument("--version", action="version", version=f"glintview {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in _command_modules():
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.__doc__)
        module.configure(p)
        p.set_defaults(_run=module.run)
    return parser


def _show_notice(message, category, filename, lineno, file=None, line=None, _default=warnings.showwarning):
    if issubclass(category, Notice):
        print(f"glintview: warning: {message}", file=sys.stderr, flush=True)
    else:
        _default(message, category, filename, lineno, file, line)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    if not (argv if argv is not None else sys.argv[1:]):
        parser.print_help(sys.stderr)
        return 2
    with warnings.catch_warnings():
        warnings.simplefilter("default", Notice)  # each notice once per command
        warnings.showwarning = _show_notice
        return _run(parser.parse_args(argv))


def _run(args) -> int:
    try:
        return int(args._run(args) or 0)
    except BadInput as e:
        if args.debug:
            raise
        print(f"glintview: error: {e}", file=sys.stderr)
        return 2
    except WorkFailed as e:
        if args.debug:
            raise
        print(f"glintview: error: {e}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # output piped into head and the like: not an error
        sys.stdout = open(os.devnull, "w")
        return 0
    except KeyboardInterrupt:
        print("glintview: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # a bug of ours: say so briefly; --debug shows where
        if args.debug:
            raise
        print(f"glintview: error: internal error: {type(e).__name__}: {e} (run with --debug for the traceback)",
              file=sys.stderr)
        return 1
