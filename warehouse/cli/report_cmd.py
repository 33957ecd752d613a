"""`warehouse report`: the paper-style table, learning curves and a markdown summary of results folders."""

from __future__ import annotations

import argparse
import json
import sys

from warehouse.cli.options import path_text, positive_int, seed_number
from warehouse.errors import WarehouseError

FORMATS = ("terminal", "markdown", "csv", "json", "latex")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "report", help="table (mean ± stratified bootstrap CI), learning curves, report.md",
        description="Summarise sweep results folders. Without -o, print the table; with -o, also write "
                    "report.md, table.{md,txt,csv,json,tex}, gains.csv and curves_<paradigm>.{png,svg} there.",
    )
    p.add_argument("results", nargs="+", help="results folder(s) (sweep --out); runs are merged")
    p.add_argument("-o", "--out", default=None, type=path_text, help="report folder to write")
    p.add_argument("--format", choices=FORMATS, default=None,
                   help="what to print on stdout (default: terminal)")
    p.add_argument("--reps", type=positive_int, default=10_000, help="bootstrap resamples (default 10000)")
    p.add_argument("--seed", type=seed_number, default=0, help="bootstrap seed (default 0)")
    p.add_argument("--ci", type=float, default=0.95, help="confidence level (default 0.95)")
    p.add_argument("--last", type=positive_int, default=None,
                   help="score = mean of the last K episodes of progress.csv (default: final.json's value)")
    p.add_argument("--include-partial", action="store_true",
                   help="also score unfinished runs on their progress so far (flagged in report.md)")
    p.add_argument("--smooth", type=positive_int, default=None,
                   help="curve smoothing window in episodes (default 3%% of the longest run)")
    p.add_argument("--no-curves", action="store_true", help="skip the figures")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from warehouse.experiments import report, table

    if not 0 < args.ci < 1:
        raise WarehouseError(f"--ci must be in (0, 1), got {args.ci}")
    kwargs = {"reps": args.reps, "ci": args.ci, "seed": args.seed, "last": args.last,
              "include_partial": args.include_partial}
    try:
        if args.out:
            rep = report.write_report(args.results, args.out, curves=not args.no_curves,
                                      smooth_episodes=args.smooth, **kwargs)
        else:
            rep = report.build_report(args.results, **kwargs)
    except (FileNotFoundError, ValueError) as exc:
        raise WarehouseError(str(exc)) from None
    if not rep.table.cells:
        from pathlib import Path
        summaries = [r for r in args.results if (Path(r) / "summary.json").is_file()]
        raise WarehouseError(f"no finished runs under {', '.join(args.results)}"
                             + ("" if args.include_partial else " (try --include-partial)")
                             + (f"; {', '.join(summaries)} holds a `warehouse run --out` summary, not run folders: "
                                "report reads the folders `warehouse sweep` and `warehouse train` write"
                                if summaries else ""))
    fmt = args.format or "terminal"
    t = rep.table
    print({"terminal": lambda: table.to_terminal(t), "markdown": lambda: table.to_markdown(t),
           "csv": lambda: table.to_csv(t), "latex": lambda: table.to_latex(t),
           "json": lambda: json.dumps(table.to_json(t), indent=2) + "\n"}[fmt](), end="")
    if args.out and fmt == "terminal":
        print(f"wrote {len(rep.files)} files to {args.out} (report.md, tables, curves)")
    missing = report.left_out(rep.records)
    if missing:   # on stderr: --format csv/json output stays machine-readable
        print(f"left out of the table ({len(missing)} run(s)):", *[f"  {line}" for line in missing[:10]],
              *([f"  ... and {len(missing) - 10} more"] if len(missing) > 10 else []), sep="\n", file=sys.stderr)
    return 0
