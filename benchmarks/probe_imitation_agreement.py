"""Does an imitating learner copy the rollout planner where the planner departs from CN?

    PYTHONPATH=. python benchmarks/probe_imitation_agreement.py CHECKPOINT --expert rollout:horizon_s=300 \
        --seeds 9001 9002 --out benchmarks/results/ptg_imitation_agreement.txt

The planner plays held-out episodes. At every decision the deciding agents' moves of the planner, of CN
(the planner's base policy, on the same state) and of the learner (greedy, on the same observations)
are compared: how often the planner departs from CN, and how often the learner makes the planner's move
where the planner agrees with CN and where it departs. A learner that only copies CN agrees with the
planner where it agrees with CN and rarely where it departs.
"""

from __future__ import annotations

import argparse

import numpy as np

from warehouse.heuristics import make_policy
from warehouse.learn.policy import load_policy
from warehouse.learn.trainer import make_env_from_layout

import record  # benchmarks/, the script's folder, is first on sys.path


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("checkpoint")
    p.add_argument("--expert", default="rollout:horizon_s=300")
    p.add_argument("--seeds", type=int, nargs="+", default=[9001, 9002])
    p.add_argument("--out", default=None)
    args = p.parse_args()
    learner = load_policy(args.checkpoint, greedy=True)
    env = make_env_from_layout(learner.config.layout)
    planner = make_policy(args.expert, paradigm="ptg")
    counts = {k: np.zeros(4, np.int64) for k in env.kinds}   # same-as-CN, learner agrees; departs, learner agrees
    rates = []
    for seed in args.seeds:
        batch = env.reset(seed=seed)
        planner.reset(env, seed)
        learner.reset(env, seed)
        while not batch.done:
            cn = planner.base.act(batch.obs, batch.mask)
            mine = learner.act(batch.obs, batch.mask, batch.deciding)
            moves = planner.act(batch.obs, batch.mask)
            for k in env.kinds:
                who = batch.deciding[k] & (np.asarray(batch.mask[k])[:, 1:] != 0).any(1)
                same = moves[k][who] == cn[k][who]
                agree = mine[k][who] == moves[k][who]
                counts[k] += [same.sum(), (same & agree).sum(), (~same).sum(), (~same & agree).sum()]
            batch = env.step(moves)
        rates.append(env.pick_rate())
    lines = [*record.header(f"{learner.config.layout}, seeds {args.seeds}; the planner played "
                            f"({np.mean(rates):.1f} lines/h); decisions = deciding agents with a location to choose"),
             f"{'kind':8} {'decisions':>9} {'planner = CN':>13} {'learner = planner there':>24} "
             f"{'planner departs':>16} {'learner = planner there':>24}"]
    for k, (same, same_agree, depart, depart_agree) in counts.items():
        n = same + depart
        lines.append(f"{k:8} {n:9d} {same:7d} ({same / n:4.0%}) {same_agree:12d} ({same_agree / max(same, 1):4.0%}) "
                     f"{depart:9d} ({depart / n:4.0%}) {depart_agree:12d} ({depart_agree / max(depart, 1):4.0%})")
    record.emit(lines, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
