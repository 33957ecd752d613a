"""PTG env speed and calibration.

    python benchmarks/bench_ptg.py perf [--episodes 10] [--out benchmarks/results/ptg_perf.txt]
    python benchmarks/bench_ptg.py calibrate [--episodes 30] [--out benchmarks/results/ptg_calibration.txt]

perf: seconds per full episode (wall clock and process CPU time) and decisions
(env steps) per second, per shipped layout, with random valid actions (uniform
over each deciding agent's legal actions, no-op included; drawn only for deciding
agents), the registry's ``random`` policy (draws for every agent), FM and PDM.
calibrate: FM and PDM pick rates (mean and 95% CI over seeded episodes, seeds
0..N-1) against the paper's, and the paper's ordering.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.heuristics import make_policy

import record  # benchmarks/, the script's folder, is first on sys.path

LAYOUTS = ("small", "medium", "large", "disjoint")
PAPER = {"fm": (901.3, 1098.1, 1230.2, 568.4), "pdm": (783.6, 982.2, 1123.9, 677.4)}


class DecidingRandom:
    """Uniform over legal actions, drawn only for the agents that decide (env.last_deciding)."""

    def reset(self, env, seed=None):
        self.env = env
        self.rng = np.random.default_rng(seed)

    def act(self, obs, mask):
        out = {}
        for k, m in mask.items():
            a = np.zeros(m.shape[0], np.int64)
            rows = self.env.last_deciding[k].nonzero()[0].tolist()
            for i in rows:
                idx = m[i].nonzero()[0]
                a[i] = idx[self.rng.integers(idx.size)]
            out[k] = a
        return out


def run_episode(env, policy, seed):
    b = env.reset(seed=seed)
    policy.reset(env, seed)
    n = 0
    while not b.done:
        b = env.step(policy.act(b.obs, b.mask))
        n += 1
    return n, b.info["episode"]


def perf(args) -> str:
    rows = ["| layout | policy | s/episode (wall) | s/episode (CPU) | steps/episode | steps/s (CPU) | pick rate |",
            "|---|---|---|---|---|---|---|"]
    for name in LAYOUTS:
        env = PTGEnv(load_layout(f"layouts/ptg/{name}.json"))
        for pname in ("random-deciding", "random", "fm", "pdm"):
            pol = DecidingRandom() if pname == "random-deciding" else make_policy(pname)
            run_episode(env, pol, 10_000)  # warm-up
            walls, cpus, steps, prs = [], [], [], []
            for ep in range(args.episodes):
                w0, c0 = time.perf_counter(), time.process_time()
                n, info = run_episode(env, pol, ep)
                walls.append(time.perf_counter() - w0)
                cpus.append(time.process_time() - c0)
                steps.append(n)
                prs.append(info["pick_rate"])
            rows.append(f"| {name} | {pname} | {np.mean(walls):.3f} | {np.mean(cpus):.3f} | {np.mean(steps):.0f} "
                        f"| {np.sum(steps) / np.sum(cpus):.0f} | {np.mean(prs):.1f} |")
            print(rows[-1], flush=True)
    return "\n".join(rows)


def ci95(x) -> float:
    x = np.asarray(x, float)
    return float(1.96 * x.std(ddof=1) / np.sqrt(x.size)) if x.size > 1 else 0.0


def calibrate(args) -> str:
    rows = [("| layout | policy | pick rate (ours) | paper | deviation | picker util. | AGV wait s/line | "
            "picker m/episode | AGV m/episode |"), "|---|---|---|---|---|---|---|---|---|"]
    means = {}
    for li, name in enumerate(LAYOUTS):
        env = PTGEnv(load_layout(f"layouts/ptg/{name}.json"))
        for pname in ("fm", "pdm"):
            pol = make_policy(pname)
            eps = [run_episode(env, pol, s)[1] for s in range(args.episodes)]
            assert all(e["orders"] == env.params.episode_orders and not e["truncated"] for e in eps)
            pr = [e["pick_rate"] for e in eps]
            m = float(np.mean(pr))
            means[name, pname] = m
            paper = PAPER[pname][li]
            rows.append(f"| {name} | {pname.upper()} | {m:.1f} ± {ci95(pr):.1f} | {paper:.1f} | {100 * (m / paper - 1):+.1f}% "
                        f"| {np.mean([e['picker_utilisation'] for e in eps]):.2f} "
                        f"| {np.mean([e['agv_wait_s_per_line'] for e in eps]):.1f} "
                        f"| {np.mean([e['picker_distance_m'] for e in eps]):.0f} "
                        f"| {np.mean([e['agv_distance_m'] for e in eps]):.0f} |")
            print(rows[-1], flush=True)
    rows.append("")
    for name in LAYOUTS:
        want = "PDM" if name == "disjoint" else "FM"
        got = "FM" if means[name, "fm"] > means[name, "pdm"] else "PDM"
        rows.append(f"- {name}: paper has {want} ahead; ours has {got} ahead ({'ok' if want == got else 'MISMATCH'})")
    return "\n".join(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=("perf", "calibrate"))
    ap.add_argument("--episodes", type=int, default=None)
    ap.add_argument("--out", default=None, help="also write the table (with the command) to this file")
    args = ap.parse_args(argv)
    if args.episodes is None:
        args.episodes = 10 if args.what == "perf" else 30
    t0 = time.perf_counter()
    table = perf(args) if args.what == "perf" else calibrate(args)
    took = time.perf_counter() - t0
    if args.out:
        record.emit([*record.header(f"took {took:.0f} s", argv), "", table], args.out, echo=False)
    print(f"took {took:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
