"""`warehouse compile FILE [-o OUT]`: layout JSON -> compiled .npz (written atomically)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from warehouse.cli.options import path_text
from warehouse.errors import Problem, WarehouseError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compile", help="compile a layout to a .npz (grid, graph, locations, zones, distances)",
        description="Validate and compile a layout JSON file into a .npz that every environment loads. The "
                    "file is written atomically: a failed compile leaves no partial file and keeps an existing "
                    "OUT as it was. Prints a summary (--json: as one JSON object).",
    )
    p.add_argument("file", metavar="FILE", help="layout JSON file (or a shipped layout name such as gtp/small)")
    p.add_argument("-o", "--output", metavar="OUT", default=None, type=path_text,
                   help="output .npz (default: FILE with the suffix .npz, in the current directory)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--verbose", "-v", action="store_true", default=argparse.SUPPRESS,
                   help="print every problem, not only the best match")
    p.set_defaults(handler=run)


def summary(layout, seconds: float, out: str | None) -> dict:
    from warehouse.compile import summary_counts
    s = {"name": layout.name, "paradigm": layout.paradigm, **summary_counts(layout),
         "source_hash": layout.source_hash, "seconds": round(seconds, 4)}
    if out is not None:
        s["output"] = out
    return s


def format_summary(s: dict) -> str:
    workers = ", ".join(f"{n} {k}" for k, n in s["workers"].items())
    lines = [
        f"{s['name']} ({s['paradigm']}): grid {s['grid'][0]} x {s['grid'][1]}, {s['nodes']} nodes, {s['edges']} edges",
        f"  {s['item_locations']} item locations, {s['delivery_locations']} delivery locations, {s['zones']} zones",
        f"  workers: {workers}",
        f"  compiled in {s['seconds'] * 1000:.0f} ms" + (f" -> {s['output']}" if s.get("output") else ""),
    ]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from warehouse.compile import compile_spec, resolve_layout_path, save_compiled
    from warehouse.spec import load_spec, where_of
    from warehouse.spec.plausibility import unusual_values
    src = resolve_layout_path(args.file)
    out = Path(args.output) if args.output else Path(src.with_suffix(".npz").name)
    # `compile my.json -o my.json` replaced the user's layout with a zip archive; loaders tell a compiled layout
    # by its suffix, so another one could not be read back as one either
    if out.suffix.lower() != ".npz":
        raise WarehouseError([Problem(str(out), "", f"the output must be a .npz file (got {out.name!r}); the "
                                                    "loaders tell a compiled layout by that suffix", "output-suffix")])
    t0 = time.perf_counter()
    spec = load_spec(src)
    layout = compile_spec(spec)
    for note in unusual_values(spec, where_of(spec)):
        print(f"note: {note}", file=sys.stderr)
    seconds = time.perf_counter() - t0
    try:
        save_compiled(layout, out)
    except OSError as exc:
        raise WarehouseError([Problem(str(out), "", f"cannot write the compiled layout: {exc.strerror or exc}",
                                      "output-not-writable")]) from None
    s = summary(layout, seconds, str(out))
    print(json.dumps(s) if args.json else format_summary(s))
    return 0
