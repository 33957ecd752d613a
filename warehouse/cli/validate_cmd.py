"""`warehouse validate FILE...`: check layout (or order profile) files, schema and semantics."""

from __future__ import annotations

import argparse
import json
import sys

from warehouse.errors import Problem, WarehouseError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "validate", help="check layout files (schema + semantic checks) without writing anything",
        description="Validate layout files: JSON syntax, the layout schema, and the semantic checks (overlaps, "
                    "reachability, partitions, counts). An order-profile file (its $schema names "
                    "orders.schema.json) is checked against the order schema and by the checks that need no layout "
                    "(ABC shares, distribution bounds, source notes). Problems print as "
                    "FILE::/json/pointer: message, best match first (--verbose for all). Exit 1 if any file is bad.",
    )
    p.add_argument("files", nargs="+", metavar="FILE",
                   help="layout or order-profile JSON files (a compiled .npz is checked for integrity)")
    p.add_argument("--format", choices=("text", "json"), default="text",
                   help="text (default) or json: one JSON object {file: [problems]} on stdout")
    p.add_argument("--verbose", "-v", action="store_true", default=argparse.SUPPRESS,
                   help="print every problem, not only the best match")
    p.set_defaults(handler=run)


def layout_notes(path: str) -> list[Problem]:
    """Notes on a valid layout's unusual values (``spec.plausibility``): said, never refused."""
    from warehouse.spec import load_spec, where_of
    from warehouse.spec.plausibility import unusual_values
    try:
        spec = load_spec(path)
    except WarehouseError:
        return []
    return unusual_values(spec, where_of(spec))


def check_file(path: str) -> list[Problem]:
    """Problems of one file ([] if valid)."""
    from pathlib import Path

    from warehouse.compile import compile_spec, load_compiled
    from warehouse.compile.cache import is_npz
    from warehouse.spec import load_spec, order_profile_problems
    from warehouse.spec.jsonio import read_json
    try:
        if Path(path).is_file() and is_npz(Path(path)):
            load_compiled(path)
            return []
        doc = read_json(path)
        if isinstance(doc, dict) and "orders.schema" in str(doc.get("$schema", "")):
            return order_profile_problems(path)   # schema and the checks that need no layout (it had the schema only)
        compile_spec(load_spec(path))
    except WarehouseError as err:
        return err.problems
    return []


def run(args: argparse.Namespace) -> int:
    verbose = getattr(args, "verbose", False)
    results = {path: check_file(path) for path in args.files}
    if args.format == "json":
        print(json.dumps({f: [{"file": p.file, "pointer": p.pointer, "message": p.message, "rule": p.rule}
                              for p in probs] for f, probs in results.items()}, indent=2))
    else:
        for path, problems in results.items():
            if not problems:
                print(f"{path}: ok")
                if not path.endswith(".npz"):
                    for note in layout_notes(path):
                        print(f"note: {note}", file=sys.stderr)
                continue
            shown = problems if verbose else problems[:1]
            for problem in shown:
                print(str(problem), file=sys.stderr)
            if len(problems) > len(shown):
                print(f"({len(problems) - len(shown)} more problem(s) in {path}; run with --verbose to see all)",
                      file=sys.stderr)
    return 1 if any(results.values()) else 0
