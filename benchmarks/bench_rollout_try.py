"""What one rollout try costs in Python, with and without observations, and in C++, side by side in one run.

    PYTHONPATH=. python benchmarks/bench_rollout_try.py --repeats 40 --out benchmarks/results/ptg_rollout_try.txt

A try of the rollout planner copies the env, steps it with a candidate move and plays CN for
``--horizon-s`` simulated seconds. Three kinds take turns (the order rotates) from the same
mid-episode state: the Python copy that builds observations (how the first planner played), the
Python copy that skips them (``PTGEnv.clone(observing=False)``: CN reads the env, not the
observations) and the native try (``warehouse.heuristics.rollout_native``). The native one is
timed twice: with the snapshot of the env's state that it starts from (taken once per decision
by the planner, so this overstates its cost) and alone. Medians and their ratios to the Python
try without observations are printed, and every kind must end with the same lines and clock.

Then ``--draws`` tries of one move against as many draws of the future orders, as the honest planner
makes them at each decision: in one C++ call (``play_many``) on one thread and on every core, against
the same tries one call each; per try, all ending the same.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.heuristics.coordinated_nearest import CoordinatedNearest
from warehouse.heuristics.rollout_native import NativeTries

import record  # benchmarks/, the script's folder, is first on sys.path

KINDS = ("python, observing", "python", "native + snapshot", "native")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layout", default="layouts/ptg/medium.json")
    p.add_argument("--horizon-s", type=float, default=300.0)
    p.add_argument("--steps-in", type=int, default=100, help="env steps of CN before the tries start")
    p.add_argument("--repeats", type=int, default=40)
    p.add_argument("--draws", type=int, default=16, help="draws of the future orders for the play_many part")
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
    native = NativeTries(env, player.weight)
    snapshot = native.snapshot(env)

    def python_try(observing: bool) -> tuple[float, float]:
        twin = env.clone(observing=observing)
        player.follow(twin)
        b = twin.step(move)
        stop = twin.sim.t + args.horizon_s
        while not b.done and twin.sim.t < stop:
            b = twin.step(player.act(b.obs, b.mask))
        return float(twin.sim.lines_done), -float(twin.sim.t)

    tries = {KINDS[0]: lambda: python_try(True), KINDS[1]: lambda: python_try(False),
             KINDS[2]: lambda: native.play(native.snapshot(env), move, None, args.horizon_s),
             KINDS[3]: lambda: native.play(snapshot, move, None, args.horizon_s)}
    times: dict[str, list[float]] = {k: [] for k in KINDS}
    ends: dict[str, set] = {k: set() for k in KINDS}
    for r in range(args.repeats):
        for i in range(len(KINDS)):
            kind = KINDS[(i + r) % len(KINDS)]
            start = time.perf_counter()
            ends[kind].add(tries[kind]())
            times[kind].append(time.perf_counter() - start)
    if len({frozenset(e) for e in ends.values()}) != 1 or len(ends[KINDS[0]]) != 1:
        raise SystemExit(f"the kinds of try ended differently: {ends}")
    med = {k: 1000 * statistics.median(v) for k, v in times.items()}
    lines, neg_t = ends[KINDS[0]].pop()
    text = "\n".join([
        *record.header(f"{args.layout}, a {args.horizon_s:g} s try after {args.steps_in} CN steps, "
                       f"{args.repeats} of each kind in rotation; medians; ratio = python / kind"),
        *(f"{k:<20} {med[k]:9.3f} ms   ratio {med[KINDS[1]] / med[k]:6.2f}" for k in KINDS),
        f"every try picked {lines:g} lines and ended at {-neg_t:.6f} s", "", *many_tries(env, native, move, args)])
    record.emit(text, args.out)
    return 0


def many_tries(env: PTGEnv, native: NativeTries, move: dict, args) -> list[str]:
    """One decision's tries of ``move`` against ``--draws`` draws of the future orders, three ways."""
    rng = np.random.default_rng(3)
    left = env.sim.n_orders - env.sim.next_order
    futures = [env.sampler.sample_given_flat(env.item_weights, left, rng) for _ in range(args.draws)]
    snapshot = native.snapshot(env, future_lines=max(len(f[1]) for f in futures))
    cores = os.cpu_count() or 1
    kinds = {"one call per try": lambda: np.array([native.play(snapshot, move, f, args.horizon_s) for f in futures]),
             "play_many, 1 thread": lambda: native.play_many(snapshot, move, futures, args.horizon_s, 1),
             f"play_many, {cores} threads": lambda: native.play_many(snapshot, move, futures, args.horizon_s, 0)}
    names = list(kinds)
    times: dict[str, list[float]] = {k: [] for k in names}
    ends = set()
    for r in range(args.repeats):
        for i in range(len(names)):
            name = names[(i + r) % len(names)]
            start = time.perf_counter()
            ends.add(kinds[name]().tobytes())
            times[name].append(time.perf_counter() - start)
    if len(ends) != 1:
        raise SystemExit("play_many ended its tries differently from one call per try")
    med = {k: 1000 * statistics.median(v) / args.draws for k, v in times.items()}
    return [f"{args.draws} tries of one move against {args.draws} draws of the {left} future orders; per try, "
            f"medians; ratio = one call per try / kind",
            *(f"{k:<20} {med[k]:9.3f} ms   ratio {med[names[0]] / med[k]:6.2f}" for k in names),
            "every way ended every try the same", ""]


if __name__ == "__main__":
    raise SystemExit(main())
