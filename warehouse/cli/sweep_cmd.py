"""`warehouse sweep`: run algorithms x layouts x seeds, one resumable run folder each."""

from __future__ import annotations

import argparse
import sys

from warehouse.cli.options import parse_key_values, path_text, positive_int
from warehouse.errors import WarehouseError
from warehouse.experiments.run_spec import known_algos

EXIT_RUNS_FAILED = 3


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep", help="run a grid of algorithms x layouts x seeds (resumable; local pool or Ray)",
        description="Run every (layout, algo, seed) of the grid into OUT/<layout>/<algo>/seed_<s>/. "
                    "Rerunning the same command skips finished runs and resumes interrupted ones. "
                    f"Exit status {EXIT_RUNS_FAILED} when some run failed (its error.txt holds the traceback).",
    )
    p.add_argument("--algos", nargs="+", required=True, metavar="ALGO",
                   help=f"{' '.join(known_algos())} (space- or comma-separated); a heuristic may carry options, "
                        "e.g. rollout:candidates=2,horizon_s=300")
    p.add_argument("--layouts", nargs="+", required=True, metavar="LAYOUT",
                   help="layout files or names (ptg/small, gtp_large, ...)")
    p.add_argument("--seeds", default="0-4", help="run seeds, e.g. 0-4 or 0,2,5 (default 0-4)")
    p.add_argument("--episodes", type=int, required=True,
                   help="training episodes per learner run; evaluation episodes per heuristic run")
    p.add_argument("--out", required=True, type=path_text, help="results folder (e.g. results/NAME)")
    p.add_argument("--workers", type=positive_int, default=None,
                   help="local worker processes (default: CPU count; 1 = run in this process)")
    p.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="run on a Ray cluster (ADDR = auto, local, or host:port; needs the [distributed] extra)")
    p.add_argument("--runner", default=None,
                   help="force one runner for every run: heuristic, learner, synthetic, or module:function")
    p.add_argument("--set", dest="options", action="append", default=[], metavar="KEY=VALUE",
                   help="runner option (learner: a config field), VALUE parsed as JSON if it parses; repeatable")
    p.add_argument("--dry-run", action="store_true", help="list the runs and their state, run nothing")
    p.set_defaults(handler=run)


def _split(values: list[str]) -> tuple[str, ...]:
    return tuple(v for item in values for v in item.split(",") if v)


def _split_algos(values: list[str]) -> tuple[str, ...]:
    """Like ``_split``, but a comma inside a policy's options continues them: ``fm,rollout:candidates=2,horizon_s=300``
    is fm and ``rollout:candidates=2,horizon_s=300`` (an algo name never holds '='). Names are lower-cased, options
    kept as given."""
    algos: list[str] = []
    for item in values:
        for part in item.split(","):
            if "=" in part and ":" not in part and algos and ":" in algos[-1]:
                algos[-1] += "," + part
            elif part:
                name, colon, options = part.partition(":")
                algos.append(name.lower() + colon + options)
    return tuple(algos)


def run(args: argparse.Namespace) -> int:
    from warehouse.experiments.run_folder import is_finished
    from warehouse.experiments.sweep import Grid, parse_seeds, run_sweep

    if args.workers is not None and args.ray_address:   # it was ignored: Ray schedules by the cluster's CPUs
        raise WarehouseError("--workers sizes the local process pool; with --ray-address the cluster's CPUs set "
                             "how many runs go at once (one CPU each): leave --workers out")

    grid = Grid(algos=_split_algos(args.algos), layouts=_split(args.layouts),
                seeds=parse_seeds(args.seeds), episodes=args.episodes,
                options=parse_key_values(args.options, flag="--set"), runner=args.runner)
    if args.dry_run:
        from pathlib import Path
        for spec in grid.specs():
            folder = Path(args.out) / spec.key
            state = "finished" if is_finished(folder, spec.episodes) else ("partial" if folder.exists() else "new")
            print(f"{state:8s} {folder}")
        return 0
    result = run_sweep(grid, args.out, backend="ray" if args.ray_address else "local", workers=args.workers,
                       ray_address=args.ray_address, command=["warehouse", *sys.argv[1:]])
    return 0 if result.ok else EXIT_RUNS_FAILED
