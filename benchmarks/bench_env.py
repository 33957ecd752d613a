"""Env throughput, single process: steps/s and agent-steps/s per layout.

    python benchmarks/bench_env.py [--steps N] [--layouts gtp/small gtp/large] [--out FILE]

Two drivers per layout: random valid actions (step + masks + observations, the
learner's view) and CTA (step + the heuristic). One function per paradigm
(``bench_gtp``; add ``bench_ptg`` beside it); ``PARADIGMS`` maps a layout's
paradigm to its function.
"""

from __future__ import annotations

import argparse
import sys
import time

import record  # benchmarks/, the script's folder, is first on sys.path


def _time_driver(env, policy, steps: int, seed: int = 0) -> tuple[float, int]:
    batch = env.reset(seed=seed)
    policy.reset(env, seed=seed)
    done_steps = 0
    t0 = time.perf_counter()
    while done_steps < steps:
        if batch.done:
            batch = env.reset()
        batch = env.step(policy.act(batch.obs, batch.mask))
        done_steps += 1
    return time.perf_counter() - t0, done_steps


def bench_gtp(layout, steps: int, repeats: int = 3, backend: str = "auto") -> list[dict]:
    """Best of ``repeats`` timed runs of ``steps`` steps (the machine is shared: the best run
    is the least disturbed one); a fresh env per run, its path cache warmed first."""
    from warehouse.envs.registry import make_env
    from warehouse.heuristics import make_policy

    rows = []
    for driver in ("random", "cta"):
        best = None
        for rep in range(repeats):
            env = make_env(layout, backend=backend)
            n_agents = sum(env.n_agents.values())
            _time_driver(env, make_policy(driver), min(500, steps), seed=100 + rep)  # warm caches
            secs, n = _time_driver(env, make_policy(driver), steps, seed=rep)
            if best is None or secs < best[0]:
                best = (secs, n)
        secs, n = best
        rows.append({"layout": env.layout.name, "driver": driver, "backend": env.backend, "steps": n,
                     "seconds": secs, "steps_per_s": n / secs, "agent_steps_per_s": n * n_agents / secs,
                     "agents": n_agents})
    return rows


PARADIGMS = {"gtp": bench_gtp}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--layouts", nargs="+", default=["gtp/small", "gtp/large"])
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per cell; the best is reported")
    ap.add_argument("--backend", default="auto", choices=["auto", "cpp", "python"], help="GTP env backend")
    ap.add_argument("--out", default=None, help="also write the table to this file")
    args = ap.parse_args(argv)
    from warehouse.compile import load_layout

    lines = [*record.header(f"best of {args.repeats} runs per row", argv),
             (f"{'layout':12s} {'driver':8s} {'backend':8s} {'agents':>6s} {'steps':>7s} {'steps/s':>9s} "
              f"{'agent-steps/s':>14s}")]
    for name in args.layouts:
        layout = load_layout(name)
        bench = PARADIGMS.get(layout.paradigm)
        if bench is None:
            lines.append(f"{layout.name:12s} (no benchmark for paradigm {layout.paradigm})")
            continue
        for r in bench(layout, args.steps, repeats=args.repeats, backend=args.backend):
            lines.append(f"{r['layout']:12s} {r['driver']:8s} {r['backend']:8s} {r['agents']:6d} {r['steps']:7d} "
                         f"{r['steps_per_s']:9.0f} {r['agent_steps_per_s']:14.0f}")
            print(lines[-1], flush=True)
    record.emit(lines, args.out, echo=not args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
