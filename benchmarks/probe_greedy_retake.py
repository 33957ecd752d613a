"""Greedy play of final policies with and without the all-wait retake, on the same seeded episodes.

    PYTHONPATH=. python benchmarks/probe_greedy_retake.py results/learn_zone/gtp_small_lr1e-3/hiac/seed_0 ... \
        --layout layouts/gtp/small.json --episodes 100 --cache results/probe_greedy_retake \
        --out benchmarks/results/probe_greedy_retake.txt

Since 490aab8, greedy play retakes a step in which every choosing agent waited and nothing changed since the
previous such step, with the no-op masked out (``warehouse.learn.policy``; without it a deterministic policy
can wait until the env's time cap). Greedy figures recorded before that commit were made without the retake.
This plays each run's final checkpoint greedily both ways, so that such a record can be told apart from a
change in the policy or the env: with the retake switched off, the old figures should come back exactly.
The evaluations are cached per mode (``retake_on`` / ``retake_off`` under --cache).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import record  # benchmarks/, the script's folder, is first on sys.path
from eval_final_policies import final_policy_rates


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", type=Path, help="finished run folders (ALGO/seed_S with checkpoints/latest.pt)")
    p.add_argument("--layout", required=True)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--cache", default="results/probe_greedy_retake")
    p.add_argument("--out", default=None)
    args = p.parse_args()
    for run in args.runs:
        if not (run / "checkpoints" / "latest.pt").exists():
            raise SystemExit(f"{run}: no checkpoints/latest.pt; give finished run folders")

    import warehouse.learn.policy as policy

    with_retake = policy.everyone_waits
    lines = record.header(f"greedy play of final checkpoints on episodes with seeds 0-{args.episodes - 1}")
    lines.append(f"{'run':44} {'retake on':>10} {'retake off':>10} {'episodes that differ':>21}")
    for run in args.runs:
        rates = {}
        for mode in ("on", "off"):
            # TrainedPolicy.act looks everyone_waits up in its module on every step: replacing it with a
            # function that never fires plays the policy as it was played before the retake existed.
            policy.everyone_waits = with_retake if mode == "on" else (lambda actions, choosers: False)
            try:
                rates[mode] = final_policy_rates(run, args.layout, args.episodes, True, Path(args.cache) / f"retake_{mode}")
            finally:
                policy.everyone_waits = with_retake
        differ = int(np.sum(rates["on"] != rates["off"]))
        name = "/".join(run.parts[-4:])   # SET/LAYOUT_SET/ALGO/seed_S: the set tells the features apart
        lines.append(f"{name:44} {rates['on'].mean():10.2f} {rates['off'].mean():10.2f} {differ:>14} of {args.episodes}")
    record.emit(lines, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
