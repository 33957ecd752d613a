"""What one rollout try costs with and without observations, side by side in one run.

    PYTHONPATH=. python benchmarks/bench_rollout_try.py --repeats 40 --out benchmarks/results/ptg_rollout_try.txt

A try of the rollout planner copies the env, steps it with a candidate move and plays CN for
``--horizon-s`` simulated seconds. CN reads the env, not the observations, so the planner's copies
skip building them (``PTGEnv.clone(observing=False)``). The two kinds of try take turns (which goes
first alternates) from the same mid-episode state; the medians and their ratio are printed.
"""

from __future__ import annotations

import argparse
import statistics
import time

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.heuristics.coordinated_nearest import CoordinatedNearest

import record  # benchmarks/, the script's folder, is first on sys.path


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layout", default="layouts/ptg/medium.json")
    p.add_argument("--horizon-s", type=float, default=300.0)
    p.add_argument("--steps-in", type=int, default=100, help="env steps of CN before the tries start")
    p.add_argument("--repeats", type=int, default=40)
    p.add_argument("--out", default=None)
    args = p.parse_args()
    env, cn = PTGEnv(load_layout(args.layout)), CoordinatedNearest()
    batch = env.reset(seed=0)
    cn.reset(env, 0)
    for _ in range(args.steps_in):
        batch = env.step(cn.act(batch.obs, batch.mask))
    move = cn.act(batch.obs, batch.mask)
    player = CoordinatedNearest()
    player.reset(env, 0)

    def one_try(observing: bool) -> tuple[float, float]:
        start = time.perf_counter()
        twin = env.clone(observing=observing)
        player.env = twin                     # as the planner does: CN's state is its env
        b = twin.step(move)
        stop = twin.sim.t + args.horizon_s
        while not b.done and twin.sim.t < stop:
            b = twin.step(player.act(b.obs, b.mask))
        return time.perf_counter() - start, float(twin.sim.lines_done)

    times: dict[bool, list[float]] = {True: [], False: []}
    lines: dict[bool, set[float]] = {True: set(), False: set()}
    for r in range(args.repeats):
        for observing in ((True, False) if r % 2 else (False, True)):
            seconds, done = one_try(observing)
            times[observing].append(seconds)
            lines[observing].add(done)
    if lines[True] != lines[False] or len(lines[True]) != 1:
        raise SystemExit(f"the two kinds of try played differently: lines {lines}")
    med = {k: 1000 * statistics.median(v) for k, v in times.items()}
    text = "\n".join([
        *record.header(f"{args.layout}, a {args.horizon_s:g} s try after {args.steps_in} CN steps, "
                       f"{args.repeats} of each kind alternating; medians"),
        f"observing (before)      {med[True]:8.1f} ms",
        f"not observing (now)     {med[False]:8.1f} ms   ratio {med[False] / med[True]:.3f}",
        f"both tries picked {lines[True].pop():g} lines", ""])
    record.emit(text, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
