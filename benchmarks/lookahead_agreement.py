"""How closely a lookahead learner follows the sequential planner whose tries it reads, decision by decision.

    PYTHONPATH=. python benchmarks/lookahead_agreement.py results/.../checkpoints/latest.pt --seeds 9001,9002 \
        [--lookahead 'rollout:...,certain=lines'] [--greedy] --out benchmarks/results/some_record.txt

The policy plays its own episodes (its moves, its states); at every decision its planner's sequential tries
(``gains=sequential``) give both the gains it reads and the move the planner keeps from the same state. Each
deciding worker's move is then counted as the planner's kept move or not, split by whether the planner
departs from CN there and whether the future was certain (every order taken: one copy, the real future).
``--lookahead`` replaces the checkpoint's planner (e.g. ``certain=lines`` for sessions 18-19's gains), ``--prior``
sets its lookahead gates by hand (as the probes of ``train_ptg_lookahead.txt`` did).
"""

from __future__ import annotations

import argparse
import dataclasses
from collections import Counter

import numpy as np

from warehouse.envs.registry import make_env
from warehouse.learn.policy import load_policy

import record  # benchmarks/, the script's folder, is first on sys.path


def episode_agreement(policy, env, seed: int) -> tuple[float, Counter]:
    """(pick rate, counts by (planner departs?, future certain?, learner makes the kept move?))."""
    batch = env.reset(seed=seed)
    policy.reset(env, seed)
    planner = policy._lookahead.planners[0]
    if planner.gains != "sequential":
        raise SystemExit(f"{policy.config.lookahead}: the agreement is with the sequential planner (gains=sequential)")
    counts: Counter = Counter()
    while not batch.done:
        before = planner.last_plan
        actions = policy.act(batch.obs, batch.mask)
        plan = planner.last_plan   # what the planner kept from the state the learner reads
        if plan is not before:
            for k in ("agv", "picker"):
                for i in np.flatnonzero((np.asarray(batch.mask[k])[:, 1:] != 0).any(1)):
                    kept, cn = int(plan.kept[k][i]), int(plan.cn[k][i])
                    counts[(kept != cn, bool(plan.certain), int(actions[k][i]) == kept)] += 1   # nothing tried: uncertain
                    counts["cn waits, learner goes"] += int(cn == 0 and int(actions[k][i]) != 0)
        batch = env.step(actions)
    return float(env.episode_summary()["pick_rate"]), counts


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("checkpoint")
    p.add_argument("--seeds", default="9001", help="comma-separated episode seeds")
    p.add_argument("--lookahead", default=None, help="the planner the policy reads instead of the checkpoint's")
    p.add_argument("--prior", type=float, default=None,
                   help="set the lookahead gates to this by hand first (a probe of a stronger or weaker prior)")
    p.add_argument("--greedy", action="store_true")
    p.add_argument("--out", default=None, help="also append the table to this file (command line first)")
    args = p.parse_args()
    policy = load_policy(args.checkpoint, threads=1, greedy=args.greedy)
    if not policy.config.lookahead:
        raise SystemExit(f"{args.checkpoint}: not a lookahead learner (trained without --lookahead)")
    if args.lookahead:
        policy.config = dataclasses.replace(policy.config, lookahead=args.lookahead)
    if args.prior is not None:   # the linear gates of the lookahead channel, after distance and coordination
        model, cfg = policy.model, policy.config
        model._start_linear_gates(1 + int(cfg.coordination_features), 1 + int(model.zone_coordination), args.prior,
                                  zone_heads=model.zone_lookahead)
    env = make_env(policy.config.layout)
    prior = "" if args.prior is None else f", lookahead gates set to {args.prior:g}"
    lines = [*record.header(), f"# {args.checkpoint} reading {policy.config.lookahead}{prior}, "
             f"{'greedy' if args.greedy else 'sampled'}; per seed: pick rate, then the learner's share of the "
             "planner's kept moves where the planner keeps CN / departs, uncertain and certain futures (n)"]
    lines.append(f"{'seed':>6} {'pick rate':>10} {'keeps CN':>16} {'departs':>16} {'keeps CN, certain':>18} "
                 f"{'departs, certain':>18}")
    total: Counter = Counter()
    for seed in (int(s) for s in args.seeds.split(",")):
        rate, counts = episode_agreement(policy, env, seed)
        total += counts
        lines.append(f"{seed:>6} {rate:10.1f} " + " ".join(_share(counts, departs, certain)
                                                            for certain in (False, True) for departs in (False, True)))
    lines.append(f"{'all':>6} {'':>10} " + " ".join(_share(total, departs, certain)
                                                    for certain in (False, True) for departs in (False, True)))
    lines.append(f"# of the moves not the planner's, where CN waits (move 0) and the learner goes to a location: "
                 f"{total['cn waits, learner goes']}")
    record.emit(lines, args.out, append=True)
    return 0


def _share(counts: Counter, departs: bool, certain: bool) -> str:
    same, n = counts[(departs, certain, True)], counts[(departs, certain, True)] + counts[(departs, certain, False)]
    cell = f"{100.0 * same / n:5.1f}% ({n})" if n else "–"
    return f"{cell:>{18 if certain else 16}}"


if __name__ == "__main__":
    raise SystemExit(main())
