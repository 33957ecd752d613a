"""How far above FM can a PTG policy go? Rollout over CN, against FM and CN on the same episodes.

    PYTHONPATH=. python benchmarks/probe_ptg_rollout.py --layouts medium --episodes 10 --candidates 3 \
        --out benchmarks/results/ptg_rollout_headroom.txt

The rollout planner (``warehouse.heuristics.rollout``) tries each deciding agent's best few moves by
playing CN to the end of the episode in copies of the env. It is far too slow to deploy (minutes per
episode) but it is a policy: what it reaches, a learner could reach. The simple work bounds
(``probe_ptg_bounds.py``) are too loose to say that. Episode i is seed i for every policy, so the
gains are paired. The table is rewritten after every episode, so a stopped run keeps what it made.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.heuristics import make_policy
from warehouse.heuristics.rollout import RolloutCN

import record  # benchmarks/, the script's folder, is first on sys.path


def play(env: PTGEnv, policy, seed: int) -> float:
    batch = env.reset(seed=seed)
    policy.reset(env, seed=seed)
    while not batch.done:
        batch = env.step(policy.act(batch.obs, batch.mask))
    return env.pick_rate()


def gain(rates: np.ndarray, base: np.ndarray) -> str:
    diff = 100.0 * (rates - base) / base.mean()
    half = 1.96 * diff.std(ddof=1) / np.sqrt(len(diff)) if len(diff) > 1 else float("nan")
    return f"{diff.mean():+6.1f}% ± {half:.1f}"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layouts", nargs="+", default=["medium"])
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--candidates", type=int, default=3, help="moves tried per deciding agent, CN's own included")
    p.add_argument("--horizon-s", type=float, default=None, help="simulated seconds per try (default: to the end)")
    p.add_argument("--out", default=None)
    args = p.parse_args()
    head = record.header("episode i = seed i for every policy; lines/h; "
                         "gains: paired mean difference, ± 95% CI (normal approximation)")
    per_episode = [f"{'layout':<8} {'seed':>4} {'FM':>8} {'CN':>8} {'rollout':>8} {'tries':>6} {'seconds':>8}"]
    summary: list[str] = []

    def write() -> None:
        text = "\n".join(head + per_episode + [""] + summary) + "\n"
        if args.out:
            record.emit(text, args.out, echo=False)

    for name in args.layouts:
        env = PTGEnv(load_layout(f"ptg/{name}"))
        rows = []
        for seed in range(args.first_seed, args.first_seed + args.episodes):
            planner = RolloutCN(args.candidates, horizon_s=args.horizon_s)
            fm, cn = play(env, make_policy("fm", paradigm="ptg"), seed), play(env, make_policy("coordinated"), seed)
            t0 = time.perf_counter()
            ro = play(env, planner, seed)
            rows.append((fm, cn, ro))
            per_episode.append(f"{name:<8} {seed:>4} {fm:>8.1f} {cn:>8.1f} {ro:>8.1f} {planner.tries:>6} "
                               f"{time.perf_counter() - t0:>8.0f}")
            print(per_episode[-1], flush=True)
            write()
        a = np.asarray(rows)
        summary.append(f"{name}: {len(a)} episodes; FM {a[:, 0].mean():.1f}, CN {a[:, 1].mean():.1f} "
                       f"({gain(a[:, 1], a[:, 0])} vs FM), rollout {a[:, 2].mean():.1f} "
                       f"({gain(a[:, 2], a[:, 0])} vs FM, {gain(a[:, 2], a[:, 1])} vs CN); "
                       f"rollout >= CN on {int((a[:, 2] >= a[:, 1]).sum())} of {len(a)}")
        print(summary[-1], flush=True)
        write()
    if not args.out:
        print("\n".join(head + per_episode + [""] + summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
