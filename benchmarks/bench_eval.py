"""Evaluation speed of a trained policy: deciding agents only (act_batch) against every agent (act).

    PYTHONPATH=. python benchmarks/bench_eval.py CHECKPOINT [--episodes 5] [--out FILE]

Both loops run the same seeded episodes with the greedy policy. A flat learner's mostly
take the same actions (busy agents' actions are ignored by the env), but they may part
where greedy play's all-wait retake counts busy agents as choosers; a hierarchical one's
differ more, since the every-agent loop also has the manager set busy agents' goals. The table prints both, the steps/s of each and their ratio.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from warehouse.envs.registry import make_env
from warehouse.learn.policy import load_policy

import record  # benchmarks/, the script's folder, is first on sys.path


def run(policy, env, seeds, deciding_only: bool) -> tuple[float, list[float]]:
    steps, rates = 0, []
    t0 = time.perf_counter()
    for seed in seeds:
        batch = env.reset(seed=seed)
        policy.reset(env, seed=seed)
        while not batch.done:
            # every agent as deciding, explicitly: act(obs, mask) now takes the env's own flags as act_batch does
            everyone = {k: np.ones(env.n_agents[k], bool) for k in env.kinds}
            actions = policy.act_batch(batch) if deciding_only else policy.act(batch.obs, batch.mask, everyone)
            batch = env.step(actions)
            steps += 1
        rates.append(env.pick_rate())
    return steps / (time.perf_counter() - t0), rates


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("checkpoint", type=Path)
    p.add_argument("--episodes", type=int, default=5)
    p.add_argument("--out", default=None, help="append the table to this file")
    args = p.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.checkpoint, greedy=True)
    env = make_env(policy.config.layout)
    seeds = list(range(args.episodes))
    all_sps, all_rates = run(policy, env, seeds, deciding_only=False)
    dec_sps, dec_rates = run(policy, env, seeds, deciding_only=True)
    lines = [*record.header(f"load taken after the runs; {policy.config.algo} on {policy.config.layout}, "
                            f"greedy, {args.episodes} episodes"),
             f"{'loop':<28} {'steps/s':>9} {'mean pick rate':>15}",
             f"{'act: every agent':<28} {all_sps:9.0f} {np.mean(all_rates):15.2f}",
             f"{'act_batch: deciding agents':<28} {dec_sps:9.0f} {np.mean(dec_rates):15.2f}",
             f"ratio {dec_sps / all_sps:.2f}x; same pick rates: {all_rates == dec_rates}"]
    record.emit(lines, args.out, append=True)
    return 0 if all_rates == dec_rates else 1


if __name__ == "__main__":
    raise SystemExit(main())
