"""`warehouse train`: train a learner into a run folder (resumable)."""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

from warehouse.errors import WarehouseError
from warehouse.learn.config import ALGOS, TrainConfig, add_config_arguments, overrides_from_args


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "train", help="train IAC/SNAC/SEAC or the hierarchical HIAC/HSNAC/HSEAC on a layout",
        description="Train a learner; OUT receives config.json, progress.csv, tb/ (TensorBoard), "
                    "checkpoints/latest.pt and, when finished, final.json. SIGINT/SIGTERM save a "
                    "checkpoint and exit (status 128+signal); --resume continues exactly.",
    )
    p.add_argument("layout_arg", nargs="?", metavar="LAYOUT", default=None,
                   help="layout file or name (gtp/small, ptg/medium, ...); optional with --resume")
    p.add_argument("--out", required=True, help="run folder (e.g. runs/NAME)")
    p.add_argument("--resume", action="store_true",
                   help="continue the run in OUT from checkpoints/latest.pt (flags given override "
                        "episodes/threads/progress/tensorboard/checkpoint-every only)")
    add_config_arguments(p, skip=("layout",))
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from warehouse.learn.checkpoint import load_checkpoint
    from warehouse.learn.trainer import train

    out = Path(args.out)
    ckpt = out / "checkpoints" / "latest.pt"
    overrides = overrides_from_args(args)
    if args.algo is not None and args.algo not in ALGOS:
        raise WarehouseError(f"unknown algo {args.algo!r}; choose one of {', '.join(ALGOS)}")
    if ckpt.exists():
        if not args.resume:
            raise WarehouseError(f"{out} already holds a run; pass --resume to continue it or choose another --out")
        saved = dict(load_checkpoint(ckpt)["config"])
        if args.layout_arg is not None:
            overrides["layout"] = args.layout_arg
        config = TrainConfig.from_dict({**saved, **overrides})
    else:
        if args.layout_arg is None:
            raise WarehouseError("LAYOUT is required (no checkpoint to resume in --out)")
        config = TrainConfig(layout=args.layout_arg, **overrides)
        if args.resume:  # a run killed before its first checkpoint resumes by starting over; say so, a typo looks the same
            print(f"--resume: no checkpoint in {out}; starting a new run there", file=sys.stderr)
    result = train(config, out, resume=True)
    print(json.dumps(result, indent=2, sort_keys=True))
    if result.get("status") == "interrupted":
        sig = result.get("signal") or signal.SIGINT
        print(f"interrupted: checkpoint saved in {ckpt}; resume with --resume", file=sys.stderr)
        return 128 + int(sig)
    return 0
