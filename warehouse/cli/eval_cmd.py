"""`warehouse eval`: evaluate a trained checkpoint over seeded episodes.

The checkpoint becomes a Policy (``warehouse.learn.policy.load_policy``) and runs
through ``warehouse.experiments.evaluate`` exactly like a heuristic under
``warehouse run``: episode i uses seed SEED+i for the env and the policy.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from warehouse.cli.options import path_text, seed_number


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "eval", help="evaluate a trained checkpoint (pick rate ± 95%% CI over seeded episodes)",
        description="Run a trained policy (checkpoints/*.pt) for N seeded episodes through the same "
                    "Policy interface and evaluation loop as the heuristics; prints a JSON summary.",
    )
    p.add_argument("checkpoint", help="checkpoint file (.pt) written by `warehouse train`")
    p.add_argument("--episodes", type=int, default=100, help="evaluation episodes (default 100)")
    p.add_argument("--seed", type=seed_number, default=0, help="episode i uses seed SEED+i (default 0)")
    p.add_argument("--layout", default=None, help="layout to evaluate on (default: the one trained on)")
    p.add_argument("--greedy", action="store_true", help="take the most probable action instead of sampling")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--out", default=None, type=path_text, help="also write the summary and per-episode results to this JSON file")
    p.set_defaults(handler=run)


def _run_config(checkpoint: Path) -> dict | None:
    """config.json of the run folder holding ``checkpoint`` (OUT/checkpoints/latest.pt), if there is one."""
    from warehouse.run_files import read_json
    return read_json(checkpoint.resolve().parent.parent / "config.json")


def trained_layout(checkpoint: Path, recorded: str) -> str:
    """The layout the checkpoint was trained on: as recorded (typed relative to the folder training started in),
    else the absolute path its run folder's config.json keeps; eval from another folder failed on the first."""
    from warehouse.compile.cache import resolve_layout_path
    from warehouse.errors import WarehouseError

    if resolve_layout_path(recorded).exists():
        return recorded
    absolute = (_run_config(checkpoint) or {}).get("layout_path")
    if absolute and Path(absolute).is_file():
        return absolute
    raise WarehouseError(f"{checkpoint}: it was trained on the layout {recorded!r}, which is not found from "
                         f"{Path.cwd()} (the path is as typed where training started); pass --layout PATH")


def warn_if_edited(checkpoint: Path, env) -> None:
    """Say so when the layout file changed since training: the figures are then the edited warehouse's."""
    from warehouse.layout_record import layout_changed, made_on_another_layout

    if made_on_another_layout(_run_config(checkpoint), getattr(env, "layout", None)):
        print(f"warning: {layout_changed(env.layout.meta.get('source_path') or env.layout.name)}; the policy "
              "is evaluated on the layout as it is now", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    from warehouse.atomic import atomic_write_json
    from warehouse.errors import WarehouseError
    from warehouse.experiments.evaluate import evaluate
    from warehouse.learn.policy import load_policy
    from warehouse.learn.trainer import make_env_from_layout

    if args.threads < 1:
        raise WarehouseError(f"--threads must be >= 1, got {args.threads}")
    if args.episodes < 1:
        raise WarehouseError("--episodes must be >= 1")
    policy = load_policy(args.checkpoint, greedy=args.greedy, threads=args.threads)
    layout = args.layout or trained_layout(Path(args.checkpoint), policy.config.layout)
    env = make_env_from_layout(layout)
    if not args.layout:
        warn_if_edited(Path(args.checkpoint), env)
    result = evaluate(env, policy, episodes=args.episodes, seed=args.seed)
    summary = {**result.summary(), "policy": str(args.checkpoint), "algo": policy.config.algo,
               "layout_arg": layout, "greedy": args.greedy}
    print(json.dumps(summary, indent=2, default=str))
    if args.out:
        atomic_write_json(args.out, {**summary, "episodes_detail": result.episodes}, default=str,
                          make_parents=True)
    return 0
