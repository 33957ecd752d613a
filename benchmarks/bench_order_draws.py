"""What the honest rollout planner's draws of future orders cost with numpy's calls and in C++, side by side.

    PYTHONPATH=. python benchmarks/bench_order_draws.py --episodes 2 --out benchmarks/results/ptg_order_draws.txt

Part one times one draw of ``--orders`` orders from the layout's profile three ways, in rotation from
the same generator state: numpy's ``choice`` once per order (``OrderSampler._draw_orders``, how every
draw was made before), ``sample_given`` with the C++ draws (the env's lists), and ``sample_given_flat``
(the arrays the planner's C++ tries take). All three must give the same orders and leave the generator
in the same state. Part two plays whole planner episodes (``--planner``) with numpy's draws and with the
C++ ones, alternating which goes first, and requires the same lines/h and try count from both.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import warehouse.envs.ptg.orders as orders_module
from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.envs.ptg.order_draws import native_draws_agree
from warehouse.experiments.evaluate import run_episode
from warehouse.heuristics import make_policy

import record  # benchmarks/, the script's folder, is first on sys.path

PLANNER = "rollout:candidates=5,horizon_s=150,future_orders=resampled,future_samples=16,depart_z=2"


def numpy_draws(on: bool) -> None:
    """Make OrderSampler draw with numpy's calls alone (on) or with the C++ draws where they apply (off)."""
    orders_module.native_draws_agree = (lambda: False) if on else native_draws_agree


def flat_of(locs: list, units: list) -> tuple:
    return tuple(np.concatenate(x).tobytes() for x in (locs, units)) + (tuple(len(o) for o in locs),)


def time_draws(env: PTGEnv, n_orders: int, repeats: int) -> tuple[dict[str, float], bool]:
    sampler, weights = env.sampler, env.item_weights

    def numpy_loop(rng):
        counts = orders_module.draw_counts(sampler.lines, n_orders, rng, sampler.max_lines)
        return flat_of(*sampler._draw_orders(counts, weights, rng))

    def lists(rng):
        return flat_of(*sampler.sample_given(weights, n_orders, rng))

    def flat(rng):
        offsets, locs, units = sampler.sample_given_flat(weights, n_orders, rng)
        return locs.tobytes(), units.tobytes(), tuple(np.diff(offsets))

    kinds = {"numpy choice per order": numpy_loop, "C++, as lists": lists, "C++, flat": flat}
    names = list(kinds)
    times: dict[str, list[float]] = {k: [] for k in names}
    same = True
    for r in range(repeats):
        ends = {}
        for i in range(len(names)):
            name = names[(i + r) % len(names)]
            rng = np.random.default_rng([r, 7])
            start = time.perf_counter()
            out = kinds[name](rng)
            times[name].append(time.perf_counter() - start)
            ends[name] = (out, str(rng.bit_generator.state))
        same &= len({(o[0], o[1], tuple(o[2]), s) for o, s in ends.values()}) == 1
    return {k: 1000 * statistics.median(v) for k, v in times.items()}, same


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layout", default="layouts/ptg/medium.json")
    p.add_argument("--orders", type=int, default=70, help="orders per draw (PTG Medium: 80 per episode)")
    p.add_argument("--repeats", type=int, default=200)
    p.add_argument("--planner", default=PLANNER)
    p.add_argument("--episodes", type=int, default=2, help="planner episodes each way (seeds 0, 1, ...)")
    p.add_argument("--out", default=None)
    args = p.parse_args()
    if not native_draws_agree():
        raise SystemExit("the C++ order draws are not available or differ from numpy here; nothing to compare")
    env = PTGEnv(load_layout(args.layout))
    env.reset(seed=0)
    med, same = time_draws(env, args.orders, args.repeats)
    if not same:
        raise SystemExit("the three kinds of draw gave different orders or generator states")
    base = med["numpy choice per order"]
    lines = [*record.header(f"{args.layout}: one draw of {args.orders} orders, {args.repeats} of each kind in "
                            f"rotation, medians; ratio = numpy / kind"),
             *(f"{k:<24} {v:8.3f} ms   ratio {base / v:6.1f}" for k, v in med.items()),
             "every kind drew the same orders and left the generator in the same state", "",
             f"whole episodes of {args.planner} (seed, draws, lines/h, tries, wall s):"]
    walls: dict[str, list[float]] = {"numpy": [], "C++": []}
    for seed in range(args.episodes):
        results = {}
        for kind in (("numpy", "C++") if seed % 2 == 0 else ("C++", "numpy")):
            numpy_draws(kind == "numpy")
            policy = make_policy(args.planner, paradigm="ptg")
            stats = run_episode(env, policy, seed)
            results[kind] = (round(float(stats["pick_rate"]), 6), policy.tries)
            walls[kind].append(stats["wall_seconds"])
            lines.append(f"  {seed}  {kind:<6} {stats['pick_rate']:10.2f} {policy.tries:7d} {stats['wall_seconds']:7.1f}")
        numpy_draws(False)
        if results["numpy"] != results["C++"]:
            raise SystemExit(f"seed {seed}: the planner played differently with the C++ draws: {results}")
    total = {k: sum(v) for k, v in walls.items()}
    lines += [f"same lines/h and tries both ways; wall time numpy {total['numpy']:.1f} s, C++ {total['C++']:.1f} s, "
              f"ratio {total['numpy'] / total['C++']:.2f}", ""]
    record.emit("\n".join(lines), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
