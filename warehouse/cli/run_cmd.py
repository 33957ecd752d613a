"""`warehouse run LAYOUT --policy cta --episodes 100 --seed 0`: evaluate a heuristic or a checkpoint.

Prints mean ± 95% CI (t-interval) of pick rate and the paradigm's other metrics (GTP: clashes, stucks; PTG:
picker utilisation, AGV waits, distances, and how many episodes a cap cut short); progress goes
to stderr; ``--out DIR`` writes per-episode results (episodes.csv, episodes.json)
and summary.json atomically; ``--json`` prints one JSON object instead of text.
The env is chosen by the layout's paradigm (warehouse.envs.registry), the policy
by ``cli.options.policy_by_name``: a heuristic by name, or a checkpoint (``--greedy``).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
from pathlib import Path

from warehouse.atomic import atomic_write_text
from warehouse.cli.options import (
    DEFAULT_POLICY,
    parse_key_values,
    path_text,
    policy_by_name,
    positive_int,
    seed_number,
)
from warehouse.heuristics import policy_names


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "run", help="run seeded episodes of a heuristic or trained policy and report pick rate ± 95%% CI",
        description="Run N seeded episodes (episode i uses seed SEED+i) of a policy on a layout.",
    )
    p.add_argument("layout", metavar="LAYOUT", help="layout JSON, compiled .npz, or a shipped layout name")
    p.add_argument("--policy", default=None,
                   help=f"heuristic name (gtp: {', '.join(policy_names('gtp'))}; ptg: {', '.join(policy_names('ptg'))}; "
                        "default: cta on gtp, fm on ptg), with options after a colon (rollout:candidates=2,horizon_s=300), "
                        "or a trained checkpoint (a .pt file from warehouse train)")
    p.add_argument("--greedy", action="store_true",
                   help="for a checkpoint: take the most probable action instead of sampling (as eval --greedy)")
    p.add_argument("--episodes", type=int, default=100, help="number of episodes (default 100)")
    p.add_argument("--seed", type=seed_number, default=0, help="seed of the first episode (default 0)")
    p.add_argument("--max-steps", type=positive_int, default=None, help="override the layout's episode length")
    p.add_argument("--env", metavar="KEY=VALUE", action="append", default=[],
                   help="env constructor option (repeatable), VALUE parsed as JSON when it can be, "
                        "e.g. --env enforce_mask=false --env path_search=optimal")
    p.add_argument("--out", metavar="DIR", default=None, type=path_text, help="write episodes.csv, episodes.json, summary.json")
    p.add_argument("--json", action="store_true", help="print one JSON object (summary) on stdout")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    p.set_defaults(handler=run)


def _episodes_csv(rows: list[dict]) -> str:
    keys: list[str] = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    return buf.getvalue()


def run(args: argparse.Namespace) -> int:
    from warehouse.compile import load_layout
    from warehouse.envs.registry import make_env
    from warehouse.errors import WarehouseError
    from warehouse.experiments.evaluate import evaluate

    if args.episodes < 1:
        raise WarehouseError(f"--episodes must be >= 1, got {args.episodes}")
    layout = load_layout(args.layout)
    if args.policy is None:   # the paradigm's paper baseline: a PTG layout with the old default (cta) was refused
        args.policy = DEFAULT_POLICY[layout.paradigm]
    kw = {} if args.max_steps is None else {"max_steps": args.max_steps}
    kw.update(parse_key_values(args.env, flag="--env"))
    try:
        env = make_env(layout, **kw)
        policy = policy_by_name(args.policy, layout.paradigm, greedy=args.greedy)
        # A policy that cannot play this env says so at reset (rollout:engine=native without the C++ extension):
        # ask once here, so that it is an error message rather than a traceback. Every episode resets both again.
        env.reset(seed=args.seed)
        policy.reset(env, seed=args.seed)
    except (ValueError, TypeError) as exc:
        raise WarehouseError(str(exc)) from None

    if args.out:   # before the episodes: a path that cannot be a folder failed only after all of them had run
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)

    terminal = sys.stderr.isatty()   # into a log file, a line per episode: carriage returns made it one line

    def progress(done: int, total: int, stats: dict) -> None:
        if not args.quiet:
            text = f"[{done}/{total}] pick rate {stats['pick_rate']:.1f}"
            print(f"\r{text}" if terminal else text, end="" if terminal and done < total else "\n",
                  file=sys.stderr, flush=True)

    result = evaluate(env, policy, episodes=args.episodes, seed=args.seed, progress=progress)
    result.policy = args.policy
    summary = result.summary()
    summary["layout_source"] = str(args.layout)
    summary["env_options"] = kw
    if args.out:
        # summary.json is written last: present, it says the files beside it are one run's. An old one goes
        # first, so that a kill between the writes leaves no old summary beside new episodes (a run stopped
        # before its episodes end leaves the old files whole).
        (out / "summary.json").unlink(missing_ok=True)
        atomic_write_text(out / "episodes.csv", _episodes_csv(result.episodes))   # the folder was made up front
        atomic_write_text(out / "episodes.json", json.dumps(result.episodes, indent=1))
        atomic_write_text(out / "summary.json", json.dumps(summary, indent=1))
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"{summary['layout']} / {args.policy}: {summary['episodes']} episodes, seeds {args.seed}.."
          f"{args.seed + args.episodes - 1}, {summary['steps']} steps in {summary['wall_seconds']:.1f} s")
    for m, label in (("pick_rate", "pick rate (lines/h)"), ("clashes", "clashes / episode"),
                     ("stucks", "stucks / episode"), ("picker_utilisation", "picker utilisation"),
                     ("agv_wait_s_per_line", "AGV wait s / line"),
                     # per worker: the mean over the fleet, idle workers included
                     ("picker_distance_m", "m / picker / episode"), ("agv_distance_m", "m / AGV / episode")):
        if m + "_mean" not in summary:
            continue  # the paradigm does not report it
        print(f"  {label:22s} {summary[m + '_mean']:8.2f} ± {summary[m + '_ci95']:.2f}  (sd {summary[m + '_std']:.2f})"
              if args.episodes > 1 else f"  {label:22s} {summary[m + '_mean']:8.2f}")
    if summary.get("truncated_episodes"):   # their pick rates are of partial episodes, averaged in with the rest
        print(f"  truncated: {summary['truncated_episodes']} of {summary['episodes']} episodes stopped at the time or "
              "step cap (--max-steps) before their last order")
    if args.out:
        print(f"  wrote {args.out}/episodes.csv, episodes.json, summary.json")
    return 0
