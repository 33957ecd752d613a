"""How much do simple picker-AGV coordination rules add to NL on PTG? A probe of the headroom above FM.

    PYTHONPATH=. python benchmarks/probe_ptg_coordination.py --episodes 100 \
        --out benchmarks/results/ptg_coordination_probe.txt

NL (warehouse.heuristics.nearest) sends every deciding agent to its nearest allowed location.
Under NL the pickers are the bottleneck on PTG Medium: busy (walking or picking) about 91% of the
time, 8 s picking and about 8 s walking per line. A pick rate 10% above FM's needs about a quarter
less walking per line. Two rules that use what a coordinating learner could see:

* ``nl+agv``: an AGV picks the remaining line that minimises its own travel plus W times the walk of
  the nearest picker to it (from where that picker stands, or is walking to);
* ``nl+agv+picker``: besides, a free picker goes where the pick can start soonest: the later of its
  own arrival and the AGV's, instead of the nearest location.

Both are the shipped ``coordinated`` heuristic (CN, ``warehouse.heuristics.coordinated_nearest``);
the second is its default. Every policy plays the same seeded episodes (seed i for episode i), so
the gains are paired.
"""

from __future__ import annotations

import argparse

import numpy as np

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.heuristics import make_policy
from warehouse.heuristics.coordinated_nearest import CoordinatedNearest
from warehouse.heuristics.nearest import NearestLocation

import record  # benchmarks/, the script's folder, is first on sys.path


def play(env: PTGEnv, policy, episodes: int) -> tuple[np.ndarray, np.ndarray]:
    rates, walks = np.zeros(episodes), np.zeros(episodes)
    for s in range(episodes):
        b = env.reset(seed=s)
        policy.reset(env, seed=s)
        while not b.done:
            b = env.step(policy.act(b.obs, b.mask))
        summary = env.episode_summary()
        rates[s], walks[s] = summary["pick_rate"], summary["picker_distance_m"]
    return rates, walks


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layouts", nargs="+", default=["medium", "large"])
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--weight", type=float, default=2.0, help="W: metres of picker walk per metre of AGV travel")
    p.add_argument("--out", default=None)
    args = p.parse_args()
    lines = [*record.header(f"{args.episodes} seeded episodes per policy (seed i for episode i, the same for "
                            "every policy); gain = paired mean difference against FM, ± 95% CI"),
             f"{'layout':<9} {'policy':<15} {'pick rate':>10} {'gain vs FM':>15} {'picker m/episode':>17}"]
    for name in args.layouts:
        env = PTGEnv(load_layout(f"ptg/{name}"))
        fm = None
        for label, policy in (("fm", make_policy("fm", paradigm="ptg")), ("nl", NearestLocation()),
                              ("nl+agv", CoordinatedNearest(args.weight, soonest_pick=False)),
                              ("nl+agv+picker", CoordinatedNearest(args.weight))):
            rates, walks = play(env, policy, args.episodes)
            fm = rates if fm is None else fm
            diff = 100.0 * (rates - fm) / fm.mean()
            half = 1.96 * diff.std(ddof=1) / np.sqrt(len(diff)) if len(diff) > 1 else 0.0
            lines.append(f"{name:<9} {label:<15} {rates.mean():>10.1f} {diff.mean():>+9.1f}% ±{half:>4.1f} "
                         f"{walks.mean():>17.0f}")
            print(lines[-1], flush=True)
    record.emit(lines, args.out, echo=not args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
