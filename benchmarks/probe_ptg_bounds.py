"""How high can any policy's PTG pick rate go? Work bounds per episode, against FM and CN.

    PYTHONPATH=. python benchmarks/probe_ptg_bounds.py --layouts medium large --episodes 20 \
        --out benchmarks/results/ptg_pick_rate_bounds.txt

An episode's orders (seeded, the same for every policy) fix work that no policy can avoid. Each
bound below is a valid upper limit on the pick rate, lines x 3600 / T, from a lower limit on the
episode's duration T:

* AGVs: every order needs one AGV for its route (depot -> its lines -> depot, at least the shortest
  such tour, with all delivery locations merged into one node, so any real start and end is
  covered), its picks (the AGV stands by each one) and the depot time. The V AGVs share that work:
  T >= max(sum / V, largest order).
* pickers: every line needs one pick and a walk to it from the picker's previous pick (or start).
  A lower limit on the total walk: each line takes a distinct predecessor (another line, or one of
  the P start slots at the depot) at the least total distance, a linear assignment that allows
  cycles and so can only undercount. T >= (picks + walk / speed) / P.

Neither bound knows that a pick needs both an AGV and a picker at the same place at once, so both
are loose; what a policy can reach lies between the best heuristic and min(AGV, picker) bound.
The pick times are the layouts' base times (the shipped PTG layouts have no pick-time noise). Needs scipy
(in the test extra). A policy that does reach past FM: the rollout planner, ``probe_ptg_rollout.py``.
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.optimize import linear_sum_assignment

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.heuristics import make_policy
from warehouse.heuristics import tsp

from probe_ptg_rollout import play   # benchmarks/, the script's folder, is first on sys.path
import record


def location_distances(env: PTGEnv) -> np.ndarray:
    """Metres between locations [L, L] (the simulator's own travel_m)."""
    lay = env.layout
    di = np.asarray(lay.location_dist_index, dtype=np.int64)
    return np.asarray(lay.dist_m, dtype=np.float64)[np.ix_(di, di)]


def agv_bound_s(env: PTGEnv, dist: np.ndarray) -> float:
    sim, p = env.sim, env.params
    n_del = env.layout.n_delivery
    work = []
    for locs, units in zip(sim.orders_locs, sim.orders_units):
        stops = np.asarray(locs, dtype=np.int64)
        # Merge the delivery locations into node 0 of a small matrix: stop i is node i + 1.
        sub = np.zeros((len(stops) + 1, len(stops) + 1))
        sub[1:, 1:] = dist[np.ix_(stops, stops)]
        sub[0, 1:] = dist[:n_del, stops].min(0)
        sub[1:, 0] = dist[stops, :n_del].min(1)
        order = tsp.solve(sub, np.arange(1, len(stops) + 1), start=0, closed=True, exact_max=len(stops))
        tour_m = tsp.route_length(sub, order, start=0, closed=True)
        picks_s = sum(p.pick_s + p.pick_unit_s * max(int(u) - 1, 0) for u in units)
        work.append(tour_m / p.agv_speed + picks_s + p.depot_s)
    return max(sum(work) / p.n_agvs, max(work))


def picker_bound_s(env: PTGEnv, dist: np.ndarray) -> float:
    sim, p = env.sim, env.params
    lines = np.concatenate([np.asarray(o, dtype=np.int64) for o in sim.orders_locs])
    units = np.concatenate([np.asarray(u, dtype=np.int64) for u in sim.orders_units])
    n = lines.size
    starts = np.asarray(sim.pk_loc, dtype=np.int64)   # where each picker stands at t = 0
    cost = np.empty((n, n + starts.size))
    cost[:, :n] = dist[np.ix_(lines, lines)].T         # row i = line i, column j = its predecessor j
    np.fill_diagonal(cost[:, :n], np.inf)
    cost[:, n:] = dist[np.ix_(starts, lines)].T
    rows, cols = linear_sum_assignment(cost)
    walk_m = float(cost[rows, cols].sum())
    picks_s = float((p.pick_s + p.pick_unit_s * np.maximum(units - 1, 0)).sum())
    return (picks_s + walk_m / p.picker_speed) / p.n_pickers


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layouts", nargs="+", default=["medium", "large"])
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--out", default=None)
    args = p.parse_args()
    out = [*record.header(f"seeds 0..{args.episodes - 1}, the same episodes for every column; pick rates in "
                          "lines/h, mean over episodes (min..max of the per-episode ratio to the bound)"),
           f"{'layout':<8} {'AGV bound':>10} {'picker bound':>13} {'FM':>8} {'CN':>8} {'FM / bound':>16} "
           f"{'CN / bound':>16} {'FM +10%':>8}"]
    for name in args.layouts:
        env = PTGEnv(load_layout(f"layouts/ptg/{name}.json"))
        dist = location_distances(env)
        fm, cn = make_policy("fm"), make_policy("coordinated")
        rows = []
        for s in range(args.episodes):
            env.reset(seed=s)
            lines = env.sim.lines_total
            agv = 3600.0 * lines / agv_bound_s(env, dist)
            pk = 3600.0 * lines / picker_bound_s(env, dist)
            rows.append((agv, pk, play(env, fm, s), play(env, cn, s)))
        a = np.asarray(rows)
        bound = a[:, :2].min(1)
        r_fm, r_cn = a[:, 2] / bound, a[:, 3] / bound
        m = a.mean(0)
        out.append(f"{name:<8} {m[0]:>10.1f} {m[1]:>13.1f} {m[2]:>8.1f} {m[3]:>8.1f} "
                   f"{r_fm.mean():>5.3f} ({r_fm.min():.3f}..{r_fm.max():.3f}) "
                   f"{r_cn.mean():>5.3f} ({r_cn.min():.3f}..{r_cn.max():.3f}) {1.1 * m[2]:>8.1f}")
        print(out[-1], flush=True)
    record.emit(out, args.out, echo=not args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
