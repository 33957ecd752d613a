"""TSP solver speed and quality on a PTG layout's distance matrix.

    PYTHONPATH=. python benchmarks/bench_tsp.py [--layout large] [--trials 200] [--out benchmarks/results/ptg_tsp.txt]

For each size: random sets of distinct aisle nodes of the layout, an open path from
the depot ending back at the depot (the AGV route of PDM) and a free-end open
path (FM's group route). Time per solve (process CPU time, median and mean) with
the default settings (Held-Karp up to 8 stops, heuristic beyond), and the
heuristic's gap to the optimum (Held-Karp forced) up to 12 stops.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from warehouse.compile import load_layout
from warehouse.heuristics import tsp

import record  # benchmarks/, the script's folder, is first on sys.path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--layout", default="large")
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    lay = load_layout(f"layouts/ptg/{args.layout}.json")
    D = lay.dist_m
    depot = int(lay.location_dist_index[0])
    nodes = np.unique(lay.location_dist_index[lay.n_delivery:])
    rng = np.random.default_rng(0)
    rows = ["| stops | variant | ms/solve median | ms/solve mean | method | heuristic gap to optimum (mean / max) |",
            "|---|---|---|---|---|---|"]
    for n in (2, 5, 8, 10, 12, 20, 40):
        for variant, end in (("depot->depot", depot), ("open end", None)):
            sets = [rng.choice(nodes, size=n, replace=False) for _ in range(args.trials)]
            times = []
            for s in sets:
                t0 = time.process_time()
                tsp.solve(D, s, start=depot, end=end)
                times.append(time.process_time() - t0)
            gap = "-"
            if n <= 12:
                g = []
                for s in sets[: max(20, args.trials // 4)]:
                    h = tsp.route_length(D, tsp.solve(D, s, depot, end, exact_max=0), depot, end)
                    e = tsp.route_length(D, tsp.solve(D, s, depot, end, exact_max=12), depot, end)
                    g.append(h / e - 1 if e > 0 else 0.0)
                gap = f"{100 * np.mean(g):.3f}% / {100 * np.max(g):.2f}%"
            method = "Held-Karp" if n <= tsp.EXACT_MAX else "NN/insertion + 2-opt + Or-opt"
            rows.append(f"| {n} | {variant} | {1e3 * np.median(times):.3f} | {1e3 * np.mean(times):.3f} | {method} | {gap} |")
            print(rows[-1], flush=True)
    if args.out:
        record.emit([*record.header(f"layout {lay.name} ({D.shape[0]} aisle nodes)", argv), "", *rows], args.out,
                    echo=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
