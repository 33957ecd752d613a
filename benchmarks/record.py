"""How a benchmark records its figures.

A record opens with two lines: the command that made it (quoted so that it can be pasted
back into a shell from the repository root) and the machine it ran on (date, host, cores,
load, library versions), because figures from a shared 2-core machine mean little without
them. The text is printed, and with ``--out`` written atomically: a run killed halfway
leaves the previous record whole. A script rewrites only its own records: an ``--out`` that
opens with another script's command, or with none (a record written by hand), is refused
unless appended to, so a reused file name never loses another record. Notes added by hand at
the end of a record, from a line that opens ``# Notes (by hand``, are kept below the new figures
when the script rewrites it.

The scripts import it as ``record`` (their folder is first on ``sys.path`` when run as
``python benchmarks/NAME.py``).
"""

from __future__ import annotations

import os
import platform
import re
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from warehouse.atomic import atomic_write_text

# Libraries whose version is named when the script has imported them (never imported here:
# a routing benchmark should not pay for torch).
VERSIONED = ("numpy", "scipy", "torch", "networkx")


def script_name() -> str:
    """``benchmarks/NAME.py`` of the running script, as its command line names it."""
    return f"benchmarks/{Path(sys.argv[0]).name}"


def command_line(argv: Sequence[str] | None = None) -> str:
    """``# [PYTHONPATH=P] python benchmarks/NAME.py ARGS`` for the running script; ``argv``
    replaces ``sys.argv[1:]`` for scripts whose ``main(argv)`` is called directly."""
    script = script_name()
    args = list(sys.argv[1:] if argv is None else argv)
    path = os.environ.get("PYTHONPATH")
    env = f"PYTHONPATH={shlex.quote(path)} " if path else ""
    return f"# {env}python {shlex.join([script, *args])}"


def machine_line(details: str = "") -> str:
    """``# DATE UTC, HOST ARCH, N cpus, load average L, python X, numpy Y ...[; details]``."""
    parts = [time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
             f"{platform.node()} {platform.machine()}".strip(), f"{os.cpu_count()} cpus"]
    if hasattr(os, "getloadavg"):
        parts.append(f"load average {os.getloadavg()[0]:.1f}")
    parts.append(f"python {platform.python_version()}")
    parts += [f"{name} {sys.modules[name].__version__}" for name in VERSIONED
              if name in sys.modules and hasattr(sys.modules[name], "__version__")]
    return "# " + ", ".join(parts) + (f"; {details}" if details else "")


def header(details: str = "", argv: Sequence[str] | None = None) -> list[str]:
    """The two opening lines of a record: the command, then the machine (with ``details``)."""
    return [command_line(argv), machine_line(details)]


def emit(text: str | Sequence[str], out: str | Path | None, *, echo: bool = True, append: bool = False) -> str:
    """Print ``text`` (lines or one string; unless ``echo`` is off, for scripts that printed
    their rows as they came) and write it to ``out`` atomically. ``append`` keeps the file's
    earlier records above this one, a blank line between. Returns the text."""
    text = text if isinstance(text, str) else "\n".join(text)
    text = text if text.endswith("\n") else text + "\n"
    if echo:
        sys.stdout.write(text)
        sys.stdout.flush()
    if out:
        path = Path(out)
        old = path.read_text() if path.exists() else None
        if not append and old is not None:
            refuse_other_record(path)
        whole = old + "\n" + text if append and old is not None else text
        notes = "" if append or old is None else hand_notes(old)
        if notes:
            print(f"{path}: its notes by hand are kept below the new figures; check that they still hold",
                  file=sys.stderr)
        atomic_write_text(path, whole + notes)
    return text


def hand_notes(text: str) -> str:
    """The block of notes written by hand at the end of a record, from its ``NOTES_MARK`` line on ("" if none):
    a script that rewrites the record keeps it, so regenerating the figures does not lose what was said of them."""
    lines = text.splitlines(keepends=True)
    start = next((n for n, line in enumerate(lines) if line.startswith(NOTES_MARK)), None)
    return "" if start is None else "".join(lines[start:])


# Where a record's notes written by hand begin: everything from this line to the end survives a rewrite.
NOTES_MARK = "# Notes (by hand"

# A record's opening line. The records before this module wrote their command as "# benchmarks/NAME.py ..."
# (or "$ python ..."); they are still their script's own, and their command must still rewrite them.
OPENING = re.compile(r"[#$] (?:\S+=\S* )*(?:python )?(benchmarks/[\w.-]+\.py)(?: |$)")


def refuse_other_record(path: Path) -> None:
    """SystemExit unless ``path`` holds one record, opened by this script's command line: a file that other
    records were appended to (by ``--append`` or by hand) is rewritten only by appending, or it would lose them."""
    lines = path.read_text().split("\n")
    opened_by = OPENING.match(lines[0])
    if not opened_by or opened_by.group(1) != script_name():
        whose = f"{opened_by.group(1)}'s record" if opened_by else "a record not written by a script"
        raise SystemExit(f"{path} holds {whose} (it opens: {lines[0][:120]!r}); {script_name()} rewrites only its own "
                         "records: give another --out, or remove the file to replace it")
    later = [n for n, line in enumerate(lines[1:], start=2) if OPENING.match(line)]
    if later:
        raise SystemExit(f"{path} holds {len(later) + 1} records (more open at lines {', '.join(map(str, later[:5]))}"
                         f"{' ...' if len(later) > 5 else ''}); rewriting it would lose them: give another --out "
                         "(and paste the new record in), or remove the file to replace it")
