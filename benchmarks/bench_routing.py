"""Routing benchmark: warehouse._core against scipy.sparse.csgraph and networkx, side by side.

For every shipped layout (layouts/**/*.json that compile) and three synthetic grids
(a PTG-Large-like aisle grid of ~2,000 nodes with 1,277 sources, once with unit lengths and
once in metres, and a ~100,000-cell grid) it times, in one process:

- the full distance matrix among the location nodes (sources x sources);
- batches of 1,000 and 10,000 random paths between location nodes.

For GTP layouts it also times ``grid_paths`` (TA-RWARE's A*) against pyastar2d, the
compiled A* TA-RWARE calls, and checks the paths are identical.

Baselines: scipy ``dijkstra(indices=...)`` for the matrix; scipy per query
(``breadth_first_order`` on unit lengths, ``dijkstra`` otherwise, with predecessors, then
the path walked back) and networkx (``single_source_dijkstra_path_length`` for the matrix,
``shortest_path`` per query). Slow baselines run on a subset and are extrapolated
linearly; such figures are marked ``~`` and the subset size is given.

Usage: python benchmarks/bench_routing.py [--out benchmarks/results/routing.txt] [--quick]
"""

from __future__ import annotations

import argparse
import glob
import time
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, dijkstra

from warehouse import _core

import record  # benchmarks/, the script's folder, is first on sys.path

try:
    import networkx as nx
except ImportError:  # pragma: no cover
    nx = None

BASELINE_BUDGET_S = 4.0  # per slow baseline measurement; beyond that, extrapolate


@dataclass
class Case:
    name: str
    indptr: np.ndarray
    indices: np.ndarray
    lengths: np.ndarray
    sources: np.ndarray  # location nodes (unique)

    @property
    def n(self) -> int:
        return len(self.indptr) - 1

    @property
    def unit(self) -> bool:
        return len(self.lengths) == 0 or bool(np.all(self.lengths == self.lengths[0]))

    def scipy_graph(self) -> csr_matrix:
        return csr_matrix((self.lengths, self.indices, self.indptr), shape=(self.n, self.n))


# ----------------------------------------------------------------------------- cases
def grid_case(name: str, free: np.ndarray, row_pitch: float, col_pitch: float, n_sources: int, seed: int) -> Case:
    """4-connected graph on the free cells; edge length = pitch along the move."""
    rows, cols = free.shape
    node = -np.ones(free.shape, dtype=np.int64)
    node[free] = np.arange(int(free.sum()))
    src, dst, lens = [], [], []
    for dr, dc, length in ((-1, 0, row_pitch), (0, -1, col_pitch), (0, 1, col_pitch), (1, 0, row_pitch)):
        a = free.copy()
        b = np.zeros_like(free)
        rs = slice(max(0, -dr), rows - max(0, dr))
        cs = slice(max(0, -dc), cols - max(0, dc))
        rt = slice(max(0, dr), rows - max(0, -dr) if max(0, -dr) else rows)
        ct = slice(max(0, dc), cols - max(0, -dc) if max(0, -dc) else cols)
        b[rs, cs] = free[rs, cs] & free[rt, ct]
        a = b
        src.append(node[a])
        dst.append(node[rt, ct][a[rs, cs]])
        lens.append(np.full(int(a.sum()), length))
    src, dst, lens = np.concatenate(src), np.concatenate(dst), np.concatenate(lens)
    n = int(free.sum())
    mat = csr_matrix((lens, (src, dst)), shape=(n, n))
    mat.sort_indices()
    rng = np.random.default_rng(seed)
    sources = np.sort(rng.choice(n, size=min(n_sources, n), replace=False)).astype(np.int32)
    return Case(name, mat.indptr.astype(np.int32), mat.indices.astype(np.int32), mat.data.astype(np.float64), sources)


def aisle_grid(rack_cols: int, rows: int, cross_every: int) -> np.ndarray:
    """Aisle every third column, 2-wide rack blocks between, cross aisles every `cross_every` rows."""
    cols = 3 * rack_cols + 1
    free = np.zeros((rows, cols), dtype=bool)
    free[:, ::3] = True
    free[::cross_every, :] = True
    free[-1, :] = True
    return free


def synthetic_cases(quick: bool) -> list[Case]:
    ptg_like = aisle_grid(rack_cols=43, rows=41, cross_every=20)  # ~2,060 nodes
    cases = [
        grid_case("synthetic PTG-Large-like, unit", ptg_like, 1.0, 1.0, 1277, seed=1),
        grid_case("synthetic PTG-Large-like, metres", ptg_like, 1.0, 1.5, 1277, seed=1),
    ]
    rng = np.random.default_rng(3)
    big = np.ones((316, 316), dtype=bool)
    big[rng.random(big.shape) < 0.2] = False  # ~100k cells, 20% blocked
    cases.append(grid_case("synthetic grid 316x316 (~100k cells)", big, 1.0, 1.0, 200 if quick else 1000, seed=2))
    return cases


@dataclass
class GridCase:
    name: str
    passable: np.ndarray  # uint8 [R, C]
    cells: np.ndarray     # int32 [k, 2] location cells (row, col)


def layout_cases() -> tuple[list[Case], list[GridCase]]:
    try:
        from warehouse.compile import CellType, compile_file
    except ImportError as exc:
        print(f"# warehouse.compile unavailable ({exc}); synthetic cases only")
        return [], []
    cases, grids = [], []
    for path in sorted(glob.glob("layouts/**/*.json", recursive=True)):
        try:
            layout = compile_file(path)
        except Exception as exc:  # orders profiles and the like are not layouts
            print(f"# skipped {path}: {type(exc).__name__}")
            continue
        sources = np.unique(layout.location_node).astype(np.int32)
        cases.append(Case(f"{path} ({layout.paradigm})", layout.csr_indptr, layout.csr_indices,
                          layout.csr_length_m.astype(np.float64), sources))
        if layout.paradigm == "gtp":
            passable = (layout.cell_type != CellType.BLOCKED).astype(np.uint8)
            grids.append(GridCase(path, passable, np.ascontiguousarray(layout.location_cell, dtype=np.int32)))
    return cases, grids


# ----------------------------------------------------------------------------- timing
def best_of(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def per_item(fn, items: int, budget_s: float = BASELINE_BUDGET_S) -> tuple[float, int]:
    """Time fn(i) for i in range(items) until the budget is spent; (extrapolated seconds, items run)."""
    t0 = time.perf_counter()
    done = 0
    while done < items:
        fn(done)
        done += 1
        if time.perf_counter() - t0 > budget_s and done >= 10:
            break
    elapsed = time.perf_counter() - t0
    return elapsed * items / done, done


def fmt(seconds: float, extrapolated_from: int | None = None, total: int | None = None) -> str:
    text = f"{seconds * 1e3:10.2f} ms" if seconds < 10 else f"{seconds:10.2f} s "
    if extrapolated_from is not None and total is not None and extrapolated_from < total:
        text = "~" + text.strip() + f" (from {extrapolated_from})"
    return text


# ----------------------------------------------------------------------------- baselines
def scipy_path(graph: csr_matrix, unit: bool, s: int, t: int) -> list[int]:
    if unit:
        _, pred = breadth_first_order(graph, s, directed=True, return_predecessors=True)
    else:
        _, pred = dijkstra(graph, directed=True, indices=s, return_predecessors=True)
    if s != t and pred[t] < 0:
        return []
    path = [t]
    while path[-1] != s:
        path.append(int(pred[path[-1]]))
    return path[::-1]


def nx_graph(case: Case):
    g = nx.DiGraph()
    g.add_nodes_from(range(case.n))
    rows = np.repeat(np.arange(case.n), np.diff(case.indptr))
    g.add_weighted_edges_from(zip(rows.tolist(), case.indices.tolist(), case.lengths.tolist()))
    return g


# ----------------------------------------------------------------------------- benchmark
def bench_case(case: Case, quick: bool, lines: list[str]) -> dict:
    out = lambda s="": (print(s), lines.append(s))  # noqa: E731
    graph = case.scipy_graph()
    k = len(case.sources)
    out(f"## {case.name}")
    out(f"   nodes {case.n}, edges {len(case.indices)}, sources {k}, lengths {'unit (BFS)' if case.unit else 'weighted (Dijkstra)'}")
    repeat = 3 if quick else 5

    # Distance matrix.
    ours = _core.distance_matrix(case.indptr, case.indices, case.lengths, case.sources, case.sources)
    ref = dijkstra(graph, directed=True, indices=case.sources)[:, case.sources]
    ok = np.allclose(ours, ref, rtol=1e-9, atol=1e-9) and np.array_equal(np.isinf(ours), np.isinf(ref))
    t_ours = best_of(lambda: _core.distance_matrix(case.indptr, case.indices, case.lengths, case.sources, case.sources), repeat)
    t_ours1 = best_of(lambda: _core.distance_matrix(case.indptr, case.indices, case.lengths, case.sources, case.sources, 1), repeat)
    t_scipy = best_of(lambda: dijkstra(graph, directed=True, indices=case.sources), 1 if case.n > 20000 else repeat)
    out(f"   matrix {k}x{k}:  ours(threads=0) {fmt(t_ours)}   ours(threads=1) {fmt(t_ours1)}   "
        f"scipy dijkstra {fmt(t_scipy)}   scipy/ours {t_scipy / t_ours:7.1f}x   [{'equal' if ok else 'MISMATCH'}]")
    result = {"matrix_ratio": t_scipy / t_ours}
    if nx is not None:
        g = nx_graph(case)
        t_nx, done = per_item(lambda i: nx.single_source_dijkstra_path_length(g, int(case.sources[i]), weight="weight"),
                              k, 2.0 if quick else BASELINE_BUDGET_S)
        out(f"   matrix networkx:  {fmt(t_nx, done, k)}   networkx/ours {t_nx / t_ours:7.0f}x")

    # Paths.
    rng = np.random.default_rng(17)
    for count in (1000, 10000):
        starts = rng.choice(case.sources, size=count).astype(np.int32)
        goals = rng.choice(case.sources, size=count).astype(np.int32)
        nodes, offsets = _core.shortest_paths(case.indptr, case.indices, case.lengths, starts, goals)
        # Check a sample: our path lengths equal scipy distances.
        sample = rng.choice(count, size=min(count, 50), replace=False)
        dist = dijkstra(graph, directed=True, indices=starts[sample])
        good = True
        for row, q in enumerate(sample):
            p = nodes[offsets[q]:offsets[q + 1]]
            d = dist[row, goals[q]]
            if np.isinf(d):
                good &= len(p) == 0
            else:
                good &= bool(np.isclose(sum(graph[p[i], p[i + 1]] for i in range(len(p) - 1)), d))
        t_paths = best_of(lambda: _core.shortest_paths(case.indptr, case.indices, case.lengths, starts, goals), repeat)
        t_sp, done = per_item(lambda i: scipy_path(graph, case.unit, int(starts[i]), int(goals[i])), count,
                              1.5 if quick else BASELINE_BUDGET_S)
        line = (f"   paths {count:>6}:  ours {fmt(t_paths)}   scipy per query {fmt(t_sp, done, count)}   "
                f"scipy/ours {t_sp / t_paths:7.1f}x")
        if nx is not None:
            t_nxp, done_nx = per_item(lambda i: nx.shortest_path(g, int(starts[i]), int(goals[i]), weight="weight")
                                      if nx.has_path(g, int(starts[i]), int(goals[i])) else None, count,
                                      1.5 if quick else BASELINE_BUDGET_S)
            line += f"   networkx {fmt(t_nxp, done_nx, count)}   networkx/ours {t_nxp / t_paths:7.0f}x"
        out(line + f"   [{'paths ok' if good else 'PATH MISMATCH'}]")
        result[f"paths{count}_ratio"] = t_sp / t_paths
    out()
    return result


def bench_grid(case: GridCase, quick: bool, lines: list[str]) -> None:
    """grid_paths (TA-RWARE's A*) against pyastar2d, the compiled A* TA-RWARE calls."""
    out = lambda s="": (print(s), lines.append(s))  # noqa: E731
    try:
        import pyastar2d
    except ImportError:
        pyastar2d = None
    rows, cols = case.passable.shape
    out(f"## grid_paths on {case.name}: {rows}x{cols} grid, {len(case.cells)} location cells")
    rng = np.random.default_rng(23)
    count = 1000
    starts = case.cells[rng.integers(0, len(case.cells), count)]
    goals = case.cells[rng.integers(0, len(case.cells), count)]
    repeat = 3 if quick else 5
    timings = {}
    for tp, fr in ((False, False), (True, True), (True, False)):
        timings[tp, fr] = best_of(lambda: _core.grid_paths(case.passable, starts, goals, tp, fr), repeat)
    line = (f"   {count} paths:  ours plain A* (TA-RWARE) {fmt(timings[False, False])}   "
            f"turn+first-reached {fmt(timings[True, True])}   turn, optimal {fmt(timings[True, False])}")
    if pyastar2d is not None:
        weights = np.where(case.passable > 0, 1.0, np.inf).astype(np.float32)
        cells, offsets = _core.grid_paths(case.passable, starts, goals, False, False)
        same = True

        def one(i):
            nonlocal same
            w = weights.copy()
            w[tuple(starts[i])] = w[tuple(goals[i])] = 1.0  # TA-RWARE frees start and goal
            ref = pyastar2d.astar_path(w, tuple(starts[i]), tuple(goals[i]), allow_diagonal=False)
            ref = [] if ref is None else [int(r) * cols + int(c) for r, c in ref]
            same &= ref == cells[offsets[i]:offsets[i + 1]].tolist()

        t_py, done = per_item(one, count, 1.5 if quick else BASELINE_BUDGET_S)
        line += (f"   pyastar2d per query {fmt(t_py, done, count)}   pyastar2d/ours {t_py / timings[False, False]:6.1f}x"
                 f"   [{'identical paths' if same else 'PATHS DIFFER'}]")
    else:
        line += "   (pyastar2d not installed)"
    out(line)
    out()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="benchmarks/results/routing.txt", help="where to save the report")
    parser.add_argument("--quick", action="store_true", help="smaller budgets and the 100k grid with 200 sources")
    args = parser.parse_args(argv)
    lines = record.header("" if nx else "networkx not installed", argv)
    lines.append("# times: best of several runs for ours and scipy's matrix; '~' = extrapolated from a subset")
    lines.append("")
    for line in lines:
        print(line)
    summary = []
    graphs, grids = layout_cases()
    for case in graphs + synthetic_cases(args.quick):
        summary.append((case.name, bench_case(case, args.quick, lines)))
    for grid in grids:
        bench_grid(grid, args.quick, lines)
    lines.append("## summary (targets: matrix >= 20x scipy on PTG-Large-like; 10,000 paths >= 10x scipy per query)")
    for name, r in summary:
        lines.append(f"   {name:<45} matrix {r['matrix_ratio']:7.1f}x   paths1000 {r['paths1000_ratio']:7.1f}x   "
                     f"paths10000 {r['paths10000_ratio']:7.1f}x")
    print("\n".join(lines[-len(summary) - 1:]))
    if args.out:
        record.emit(lines, args.out, echo=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
