"""`warehouse train`: train a learner into a run folder (resumable)."""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

from warehouse import folder_lock
from warehouse.cli.options import path_text
from warehouse.errors import WarehouseError
from warehouse.learn.config import (
    ALGOS,
    RESUMABLE_CHANGES,
    TrainConfig,
    add_config_arguments,
    overrides_from_args,
)
from warehouse.run_files import read_json


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "train", help="train IAC/SNAC/SEAC or the hierarchical HIAC/HSNAC/HSEAC on a layout",
        description="Train a learner; OUT receives config.json, progress.csv, tb/ (TensorBoard), "
                    "checkpoints/latest.pt and, when finished, final.json. SIGINT/SIGTERM save a "
                    "checkpoint and exit (status 128+signal); --resume continues exactly.",
    )
    p.add_argument("layout_arg", nargs="?", metavar="LAYOUT", default=None,
                   help="layout file or name (gtp/small, ptg/medium, ...); optional with --resume")
    p.add_argument("--out", required=True, type=path_text, help="run folder (e.g. runs/NAME)")
    p.add_argument("--resume", action="store_true",
                   help="continue the run in OUT from checkpoints/latest.pt (flags given may change "
                        f"{', '.join(name.replace('_', '-') for name in RESUMABLE_CHANGES)}; "
                        "any other that differs is refused)")
    add_config_arguments(p, skip=("layout",))
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from warehouse.learn.checkpoint import load_checkpoint
    from warehouse.learn.trainer import check_resumable, train

    out = Path(args.out)
    # first: a second trainer on a busy folder was told "LAYOUT is required" or "nothing to train" before this
    folder_lock.refuse_if_held(out, folder_lock.TRAINER_LOCK, folder_lock.TRAINER_BUSY)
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
        # before the merged config is checked: a changed field would otherwise be reported through whichever
        # rule it breaks first (--manager-credit joint as "manager_head_obs needs manager_credit=worker")
        check_resumable(saved, overrides)
        config = TrainConfig.from_dict({**saved, **overrides})
    else:
        if args.layout_arg is None:
            raise WarehouseError("LAYOUT is required (no checkpoint to resume in --out)")
        config = TrainConfig(layout=args.layout_arg, **overrides)
        refuse_unused_flags(config, overrides)
        if args.resume:  # a run killed before its first checkpoint resumes by starting over; say so, a typo looks the same
            print(f"--resume: no checkpoint in {out}; starting a new run there", file=sys.stderr)
    finished = read_json(out / "final.json")   # None when missing or damaged (the trainer then writes it anew)
    if args.resume and finished and finished.get("episodes", 0) >= config.episodes:
        print(f"--resume: the run in {out} is finished ({finished['episodes']} episodes); nothing to train "
              f"(extend it with --episodes above {finished['episodes']})", file=sys.stderr)
    result = train(config, out, resume=True)
    print(json.dumps(result, indent=2, sort_keys=True))
    if result.get("status") == "interrupted":
        sig = result.get("signal") or signal.SIGINT
        print(f"interrupted: checkpoint saved in {ckpt}; resume with --resume", file=sys.stderr)
        return 128 + int(sig)
    return 0


# Flags that only some learners read: given to another one they would be recorded in config.json and do nothing.
MANAGER_ONLY = ("manager_credit", "manager_head_obs", "manager_entropy_coef", "manager_hidden", "goal_noop",
                "zone_distance_features", "zone_coordination_features", "zone_slot_actor")
SEAC_ONLY = ("seac_lambda",)
EXPERT_ONLY = ("expert_episodes", "expert_passes")


def refuse_unused_flags(config: TrainConfig, given: dict) -> None:
    """A flag the chosen learner does not read is an error on a new run (typed for another algo, most likely)."""
    groups = ((not config.hierarchical, MANAGER_ONLY, "the zone manager's (hiac, hsnac, hseac)"),
              (config.sharing != "seac", SEAC_ONLY, "shared experience's (seac, hseac)"),
              (not config.expert, EXPERT_ONLY, "the expert's (with --expert NAME)"))
    reasons = []
    for applies, names, whose in groups:
        unused = [n for n in names if applies and n in given]
        if unused:
            reasons.append(f"{', '.join('--' + n.replace('_', '-') for n in unused)} {'is' if len(unused) == 1 else 'are'} "
                           f"{whose}")
    if reasons:
        raise WarehouseError(f"--algo {config.algo} would ignore flags: "
                             f"{'; '.join(reasons)}. Drop them or choose the learner that reads them")
    if config.expert and config.expert_episodes == 0:
        raise WarehouseError(f"--expert {config.expert} plays no episode: give --expert-episodes N (N > 0)")
