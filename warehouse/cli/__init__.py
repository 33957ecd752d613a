"""`warehouse` command line: a thin shell over library functions.

Each subcommand lives in its own module with ``add_parser(subparsers)`` and
``run(args) -> int``. Exit codes: 0 ok, 1 bad input (printed as
``file::/pointer: message`` lines, or ``path: reason`` for a path that cannot be
created or opened), 2 usage error, 3 a sweep with failed runs, 130 interrupted, 141 stdout closed by the
reader of its pipe.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from warehouse import native_core
from warehouse.errors import WarehouseError

# Packages some commands need that `pip install .` does not bring, and how to get each.
OPTIONAL_PACKAGES = {
    "torch": "pip install torch==2.13.0 (on plain PyPI add --index-url https://download.pytorch.org/whl/cpu for "
             "the CPU build), or the package's [learn] extra",
    "tensorboard": "pip install tensorboard, or the package's [learn] extra",
    "ray": "pip install ray, or the package's [distributed] extra",
    "cma": "pip install cma, or the package's [probes] extra",
}

# Subcommand modules, in the order `--help` lists them.
COMMANDS = (
    "validate", "compile", "render", "run", "train", "eval", "sweep", "report", "bench",
)

# Commands that compile a layout, route or simulate: without the whole C++ core they run in pure Python (the same
# numbers, more slowly; warehouse/native_core.py), so a user timing, sizing or training must hear of it.
NATIVE_CORE_COMMANDS = frozenset({"validate", "compile", "render", "run", "train", "eval", "sweep", "bench"})


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="warehouse",
        description="Warehouse order-picking: compile layouts, simulate, compare heuristics, train MARL.",
    )
    parser.add_argument("--verbose", "-v", action="store_true", help="print every problem, not only the best match")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        # Subcommand modules import their heavy dependencies (torch, ray) inside run(), so
        # building the parser stays cheap and works without the optional extras.
        importlib.import_module(f"warehouse.cli.{name}_cmd").add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command in NATIVE_CORE_COMMANDS:   # inside the try: stderr may be a pipe its reader closed
            _warn_without_native_core(args.command)
        return int(args.handler(args) or 0)
    except WarehouseError as err:
        problems = err.problems if getattr(args, "verbose", False) else err.problems[:1]
        for problem in problems:
            print(str(problem), file=sys.stderr)
        hidden = len(err.problems) - len(problems)
        if hidden > 0:
            print(f"({hidden} more problem(s); run with --verbose to see all)", file=sys.stderr)
        return 1
    except BrokenPipeError:
        closed = [s for s in (sys.stdout, sys.stderr) if _closed_pipe(s)]
        if not closed:   # another pipe (a dead env worker's): a bug's traceback is worth more
            raise
        # stdout or stderr (the progress) piped to head or less, which closed it: stop quietly, as the Unix
        # tools do, and point it at /dev/null, where the flush at exit would raise again
        for stream in closed:
            os.dup2(os.open(os.devnull, os.O_WRONLY), stream.fileno())
        return 141   # 128 + SIGPIPE
    except OSError as err:
        if err.filename is None:   # not about a path the user gave: a bug's traceback is worth more
            raise
        target = f"{err.filename} -> {err.filename2}" if err.filename2 else err.filename
        if isinstance(err, (FileExistsError, NotADirectoryError)) and os.path.isfile(err.filename):
            print(f"{target}: is a file where a folder is needed (give another path)", file=sys.stderr)
        else:
            print(f"{target}: {err.strerror or err} (check the path and its permissions)", file=sys.stderr)
        return 1
    except ModuleNotFoundError as err:
        package = (err.name or "").split(".")[0]
        if package not in OPTIONAL_PACKAGES:   # not an extra a user skipped: a bug's traceback is worth more
            raise
        print(f"warehouse {args.command} needs {package}, which is not installed: {OPTIONAL_PACKAGES[package]}",
              file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


def _warn_without_native_core(command: str) -> None:
    problem = native_core.problem()
    if problem:
        print(f"warning: warehouse {command}: {problem}", file=sys.stderr)


def _closed_pipe(stream) -> bool:
    """Whether ``stream`` is a pipe whose reader has gone (poll reports an error on its write end)."""
    import select
    try:
        poller = select.poll()
        poller.register(stream.fileno(), select.POLLOUT)
        return any(events & (select.POLLERR | select.POLLHUP) for _, events in poller.poll(0))
    except (OSError, ValueError, AttributeError):   # no real stdout (captured, closed): not a closed pipe
        return False
