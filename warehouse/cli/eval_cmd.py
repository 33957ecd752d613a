"""`warehouse eval`: evaluate a trained checkpoint over seeded episodes."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "eval", help="evaluate a trained checkpoint (pick rate over seeded episodes)",
        description="Run a trained policy (checkpoints/*.pt) for N seeded episodes through the same "
                    "Policy interface as the heuristics; prints a JSON summary.",
    )
    p.add_argument("checkpoint", help="checkpoint file (.pt) written by `warehouse train`")
    p.add_argument("--episodes", type=int, default=100, help="evaluation episodes (default 100)")
    p.add_argument("--seed", type=int, default=0, help="evaluation seed: episode e uses a seed derived from (seed, e)")
    p.add_argument("--layout", default=None, help="layout to evaluate on (default: the one trained on)")
    p.add_argument("--greedy", action="store_true", help="take the most probable action instead of sampling")
    p.add_argument("--threads", type=int, default=2, help="torch threads (default 2)")
    p.add_argument("--out", default=None, help="also write the summary (with per-episode pick rates) to this JSON file")
    p.set_defaults(handler=run)


def evaluate_policy(policy, env, episodes: int, seed: int) -> list[float]:
    from warehouse.learn.trainer import episode_seed

    rates = []
    for e in range(episodes):
        s = episode_seed(seed, e)
        batch = env.reset(seed=s)
        policy.reset(env, seed=s)
        while not batch.done:
            batch = env.step(policy.act(batch.obs, batch.mask))
        rates.append(float(env.pick_rate()))
    return rates


def run(args: argparse.Namespace) -> int:
    from warehouse.errors import WarehouseError
    from warehouse.learn.policy import load_policy
    from warehouse.learn.trainer import make_env_from_layout

    if args.episodes < 1:
        raise WarehouseError("--episodes must be >= 1")
    policy = load_policy(args.checkpoint, greedy=args.greedy, threads=args.threads)
    layout = args.layout or policy.config.layout
    env = make_env_from_layout(layout)
    rates = evaluate_policy(policy, env, args.episodes, args.seed)
    r = np.asarray(rates)
    half = 1.96 * r.std(ddof=1) / math.sqrt(len(r)) if len(r) > 1 else float("nan")
    summary = {"checkpoint": str(args.checkpoint), "algo": policy.config.algo, "layout": layout,
               "episodes": len(rates), "seed": args.seed, "greedy": args.greedy,
               "pick_rate_mean": float(r.mean()), "pick_rate_std": float(r.std(ddof=1)) if len(r) > 1 else 0.0,
               "pick_rate_ci95": [float(r.mean() - half), float(r.mean() + half)]}
    print(json.dumps(summary, indent=2))
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps({**summary, "pick_rates": rates}, indent=2) + "\n")
    return 0
